"""The public API: docs/api.md's examples run as written; ``import roadevo`` stays light."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "api.md"


def test_api_doc_examples_run(tmp_path, monkeypatch):
    pytest.importorskip("cmaes")
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    assert len(blocks) >= 5
    monkeypatch.chdir(tmp_path)  # the examples write a run directory under runs/
    namespace = {}
    for i, block in enumerate(blocks):
        exec(compile(block, f"{DOC.name} block {i + 1}", "exec"), namespace)


def test_import_roadevo_loads_no_numba_and_no_engine():
    code = ("import sys, roadevo; print('numba' in sys.modules, 'roadevo.config' in sys.modules, 'roadevo.trial' in sys.modules, "
            "'roadevo.evolution' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False", "False", "False"]


def test_every_public_name_resolves_and_is_documented():
    import roadevo

    text = DOC.read_text()
    for name in roadevo.__all__:
        assert getattr(roadevo, name) is not None
        if name != "__version__":
            assert f"`{name}" in text or f" {name}" in text, f"{name} is not in docs/api.md"
    assert set(roadevo.__all__) <= set(dir(roadevo))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        roadevo.nope


def test_evaluate_refuses_genes_outside_the_unit_interval():
    import numpy as np

    import roadevo
    from roadevo.errors import GenomeError

    cfg = roadevo.resolve_config(environments={"roads_per_generation": 1, "scenes": [1], "tiles": 6}, trial={"max_steps": 5})
    genomes = np.full((2, roadevo.N_GENES), 0.5)
    genomes[1, 7] = 1.5
    with pytest.raises(GenomeError, match="genome 1, gene 7 = 1.5"):
        roadevo.evaluate(genomes, roadevo.draw_environments(cfg, 0), config=cfg)
