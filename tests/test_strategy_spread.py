"""experiments/strategy_spread.py follows a run's own generations: the same fitness as evolve()."""

import numpy as np
import tomli_w

import roadevo

from helpers import load_experiment

TINY = {"environments": {"roads_per_generation": 1, "scenes": [1, 2], "tiles": 8}, "trial": {"max_steps": 30},
        "optimizer": {"snes": {"population": 6}}}


def test_its_generations_are_the_runs(tmp_path, capsys):
    script = load_experiment("strategy_spread")
    config = tmp_path / "tiny.toml"
    config.write_text(tomli_w.dumps(TINY))
    assert script.main(["--config", str(config), "--optimizer", "snes", "--sigma", "0.1", "--start", "centre",
                        "--generations", "3", "--every", "1", "--seed", "7"]) == 0
    out = capsys.readouterr().out
    rows = [line.split("|")[1:-1] for line in out.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert [int(r[0]) for r in rows] == [0, 1, 2]
    cfg = roadevo.resolve_config(config, seed=7, generations=3,
                                 optimizer={"name": "snes", "snes": {"sigma": 0.1, "start": "centre"}})
    roadevo.evolve(cfg, tmp_path / "run")
    recorded = [r["best_fitness"] for r in roadevo.read_generations(tmp_path / "run")]
    assert np.allclose([float(r[1]) for r in rows], recorded, atol=0.05)  # printed to one decimal
    assert "of 3 generations flat" in out
