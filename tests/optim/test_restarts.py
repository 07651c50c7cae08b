"""Restarts after flat generations: the rule on hand-made histories, and runs that restart."""

import numpy as np
import pytest

from helpers import deterministic_columns
from roadevo.config import config_from_dict
from roadevo.controller.ctrnn import N_GENES
from roadevo.errors import ConfigError
from roadevo.evolution.run import STREAM_RESTART, evolve, rng_for
from roadevo.evolution.rundir import read_generations
from roadevo.optim import get_optimizer
from roadevo.optim.restarts import RestartParams, restart_due, restart_generations

FLAT, VARIED = 0.1, 3.0


def test_restarts_end_each_stretch_of_flat_generations_counted_since_the_last():
    history = [VARIED, FLAT, FLAT, FLAT, VARIED, FLAT, FLAT, FLAT, FLAT, FLAT, FLAT, float("nan"), FLAT]
    params = RestartParams(after_flat_generations=3, flat_std=0.5)
    assert restart_generations(history, params) == [3, 7, 10]
    assert restart_due(history[:8], params) and not restart_due(history[:9], params)
    assert not restart_due(history, params)  # a non-finite std breaks the stretch
    assert restart_generations(history, RestartParams()) == []  # 0: never, the paper's runs
    assert restart_generations([0.4, 0.6, 0.4, 0.4], RestartParams(after_flat_generations=2, flat_std=0.5)) == [3]


def config(generations: int = 6, optimizer: str = "ga", after: int = 2, flat_std: float = 1e9) -> dict:
    """flat_std above any std: every generation is flat, so the optimiser restarts every ``after``."""
    return {
        "seed": 4, "generations": generations,
        "ga": {"population": 6, "elites": 1, "parents": 3},
        "optimizer": {"name": optimizer, "snes": {"population": 6}, "restart": {"after_flat_generations": after, "flat_std": flat_std}},
        "environments": {"roads_per_generation": 1, "scenes": [1, 2], "tiles": 8},
        "trial": {"max_steps": 30}, "run": {"checkpoint_seconds": 0.0},
    }


def test_a_restarted_ga_evaluates_a_fresh_random_population(tmp_path):
    cfg = config_from_dict(config())
    evolve(cfg, tmp_path / "restarting")
    plain = config_from_dict({**config(), "optimizer": {"name": "ga"}})
    evolve(plain, tmp_path / "plain")
    a, b = read_generations(tmp_path / "restarting"), read_generations(tmp_path / "plain")
    # generations 0 and 1 are the same run; after generation 1 the GA starts again
    assert [r["best_fitness"] for r in a[:2]] == [r["best_fitness"] for r in b[:2]]
    assert a[2]["best_fitness"] != b[2]["best_fitness"]
    opt = get_optimizer("ga")
    fresh = opt.init(rng=rng_for(cfg, STREAM_RESTART, 2), params=cfg.ga, n_genes=N_GENES)["population"]
    best_of_2 = np.load(tmp_path / "restarting" / "best_genomes.npy")[2]
    assert any(np.array_equal(best_of_2, row) for row in fresh)
    # with flat_std 0 no generation is flat: the run is the plain one
    evolve(config_from_dict(config(flat_std=0.0)), tmp_path / "never")
    assert deterministic_columns(tmp_path / "never") == deterministic_columns(tmp_path / "plain")


@pytest.mark.parametrize("optimizer", ["ga", "snes"])
def test_a_run_that_restarts_resumes_like_an_uninterrupted_one(tmp_path, optimizer):
    evolve(config_from_dict(config(3, optimizer, after=3)), tmp_path / "short")  # its restart due after generation 2 ...
    evolve(None, tmp_path / "short", resume=True, generations=7)  # ... happens on resuming
    evolve(config_from_dict(config(7, optimizer, after=3)), tmp_path / "long")
    assert deterministic_columns(tmp_path / "short") == deterministic_columns(tmp_path / "long")
    assert np.array_equal(np.load(tmp_path / "short" / "best_genomes.npy"), np.load(tmp_path / "long" / "best_genomes.npy"))


def test_bad_restart_settings_are_refused():
    with pytest.raises(ConfigError, match="optimizer.restart.after_flat_generations"):
        config_from_dict({"optimizer": {"restart": {"after_flat_generations": -1}}})
    with pytest.raises(ConfigError, match="unknown key 'optimizer.restart.after'"):
        config_from_dict({"optimizer": {"restart": {"after": 5}}})
