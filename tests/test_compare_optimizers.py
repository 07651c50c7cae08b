"""experiments/compare_optimizers.py on a tiny budget: every optimiser's runs, Test I, the report."""

import json

import pytest
import tomli_w

import roadevo

from helpers import load_experiment


def test_tiny_comparison_writes_the_report_and_resumes(tmp_path, capsys):
    pytest.importorskip("cmaes")
    script = load_experiment("compare_optimizers")
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(tomli_w.dumps({
        "ga": {"population": 6, "elites": 1, "parents": 3},
        "optimizer": {"cma_es": {"population": 6}, "snes": {"population": 4}},
        "environments": {"roads_per_generation": 1, "scenes": [1, 3], "tiles": 8},
        "trial": {"max_steps": 20}, "run": {"checkpoint_seconds": 0.0},
    }))
    argv = ["--out", str(tmp_path / "cmp"), "--config", str(cfg), "--seeds", "2", "--evaluations", "24",
            "--top", "1", "--test1-trials", "15", "--workers", "1", "--quiet"]
    assert script.main(argv) == 0
    report = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    by_name = {s["optimizer"]: s for s in report["summaries"]}
    assert set(by_name) == {"ga", "cma-es", "snes"}
    # the same budget: GA and CMA-ES 6 genomes x 2 trials x 2 generations, SNES 4 x 2 x 3
    assert {s["trial_evaluations_per_run"] for s in by_name.values()} == {24}
    assert [r["generations"] for r in report["runs"]["snes"]] == [3, 3]
    for r in report["runs"]["snes"]:  # flat generations: counted from the run's own records
        stds = [row["std_fitness"] for row in roadevo.read_generations(tmp_path / "cmp" / "snes" / f"seed-{r['seed']}")]
        assert r["flat_generations"] == sum(x < 0.5 for x in stds)
    for s in by_name.values():
        assert s["runs"] == 2 and s["escaped"] == s["followers"] == s["solved_all_three_scenes"] == 0  # 20-step trials: far below the blind driver
    for r in report["runs"]["ga"]:
        assert set(r["scene_pct"]) == {"1", "2", "3"} and r["escape_generation"] is None
    assert "| cma-es | 2 | 24 |" in (tmp_path / "cmp" / "comparison.md").read_text()
    first = (tmp_path / "cmp" / "comparison.md").read_text()
    assert script.main(argv) == 0  # everything done: reruns nothing, reports the same
    assert (tmp_path / "cmp" / "comparison.md").read_text() == first


def test_budget_gives_each_optimizer_its_generations():
    import roadevo

    script = load_experiment("compare_optimizers")
    base = roadevo.resolve_config()
    for name in ("ga", "cma-es", "snes"):
        cfg, evaluations = script.budgeted_config(base, name, 2000 * 60 * 6)
        assert cfg.generations == 2000 and evaluations == 720000
    with pytest.raises(SystemExit, match="less than one generation"):
        script.budgeted_config(base, "ga", 100)
