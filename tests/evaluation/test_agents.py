import json

import numpy as np
import pytest

from roadevo.errors import GenomeError
from roadevo.evaluation.agents import load_agent, load_genome_file


def test_genome_files_round_trip(tmp_path):
    g = np.random.default_rng(0).random(243)
    np.save(tmp_path / "g.npy", g)
    (tmp_path / "g.json").write_text(json.dumps(g.tolist()))
    assert np.array_equal(load_genome_file(tmp_path / "g.npy"), g)
    assert np.array_equal(load_genome_file(tmp_path / "g.json"), g)
    assert load_agent(tmp_path / "g.json").label == "g"


@pytest.mark.parametrize(
    "name, content, message",
    [
        ("short.json", json.dumps([0.5] * 10), "243"),
        ("range.json", json.dumps([0.5] * 242 + [1.5]), "gene 242"),
        ("text.json", json.dumps(["a"] * 243), "list of 243 numbers"),
        ("broken.json", "[0.5, ", "not valid JSON"),
        ("g.txt", "0.5", "unknown genome file type"),
    ],
)
def test_bad_genome_files(tmp_path, name, content, message):
    p = tmp_path / name
    p.write_text(content)
    with pytest.raises(GenomeError, match=message):
        load_genome_file(p)


def test_missing_and_nan(tmp_path):
    with pytest.raises(GenomeError, match="not found"):
        load_genome_file(tmp_path / "nope.npy")
    g = np.full(243, 0.5)
    g[7] = np.nan
    np.save(tmp_path / "nan.npy", g)
    with pytest.raises(GenomeError, match="non-finite"):
        load_genome_file(tmp_path / "nan.npy")
