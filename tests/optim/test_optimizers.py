"""The ask/tell optimisers: the GA is the paper's, every optimiser stays in [0, 1], is a pure
function of its generators, improves a simple objective, and resumes from its saved state."""

import io
import sys
from importlib.util import find_spec
from pathlib import Path

import numpy as np
import pytest

from roadevo.config import ExperimentConfig, config_from_dict, load_config
from roadevo.errors import ConfigError, OptionalDependencyError
from roadevo.optim import OPTIMIZER_NAMES as ALL_NAMES
from roadevo.optim import get_optimizer
from roadevo.optim.ga_operators import GAParams, initial_population, next_generation

# CI installs cmaes (the test extra); without it the CMA-ES cases are skipped, not failed
OPTIMIZER_NAMES = [pytest.param(n, marks=pytest.mark.skipif(n == "cma-es" and find_spec("cmaes") is None, reason="needs cmaes"))
                   for n in ALL_NAMES]
AVAILABLE = [n for n in ALL_NAMES if n != "cma-es" or find_spec("cmaes") is not None]

GENES = 20


def small_config(name: str, population: int = 12):
    return config_from_dict({"optimizer": {"name": name, "cma_es": {"population": population}, "snes": {"population": population}},
                             "ga": {"population": population, "elites": 2, "parents": 6}})


def run_optimizer(name: str, generations: int, objective, seed: int = 0, state=None, start: int = 0):
    """(history of populations, final state) of ``generations`` ask/tell rounds on ``objective``."""
    opt = get_optimizer(name)
    params = opt.params_of(small_config(name))
    if state is None:
        state = opt.init(rng=np.random.default_rng([seed, 0]), params=params, n_genes=GENES)
    history = []
    for g in range(start, start + generations):
        x, state = opt.ask(rng=np.random.default_rng([seed, 3, g]), state=state, params=params)
        history.append(x)
        state = opt.tell(rng=np.random.default_rng([seed, 2, g]), state=state, population=x, fitness=objective(x), params=params)
    return history, state


def sphere(x):
    """Higher is better: the closer to 0.3 in every gene, the fitter."""
    return -((x - 0.3) ** 2).sum(axis=1)


def test_the_ga_through_the_interface_is_the_papers_ga():
    params = GAParams(population=12, elites=2, parents=6)
    opt = get_optimizer("ga")
    state = opt.init(rng=np.random.default_rng(1), params=params, n_genes=GENES)
    x, state = opt.ask(rng=np.random.default_rng(99), state=state, params=params)
    assert np.array_equal(x, initial_population(np.random.default_rng(1), params, GENES))
    f = sphere(x)
    state = opt.tell(rng=np.random.default_rng(2), state=state, population=x, fitness=f, params=params)
    y, _ = opt.ask(rng=np.random.default_rng(98), state=state, params=params)
    assert np.array_equal(y, next_generation(np.random.default_rng(2), x, f, params))


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_bounds_determinism_and_state_of_arrays(name):
    a, state = run_optimizer(name, 15, sphere)
    b, _ = run_optimizer(name, 15, sphere)
    c, _ = run_optimizer(name, 15, sphere, seed=1)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[-1], c[-1])
    for x in a:
        assert x.shape == (12, GENES) and x.min() >= 0.0 and x.max() <= 1.0
    assert all(isinstance(v, np.ndarray) for v in state.values())


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_higher_fitness_is_what_every_optimizer_seeks(name):
    history, _ = run_optimizer(name, 60, sphere)
    first, last = sphere(history[0]).mean(), sphere(history[-1]).mean()
    assert last > first + 0.5 * abs(first), (first, last)
    # the same optimiser on the negated objective goes the other way: the sign is handled once
    history, _ = run_optimizer(name, 60, lambda x: -sphere(x))
    assert sphere(history[-1]).mean() < first


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_state_saved_and_loaded_continues_to_the_bit(name):
    straight, _ = run_optimizer(name, 12, sphere)
    head, state = run_optimizer(name, 5, sphere)
    buf = io.BytesIO()
    np.savez(buf, **state)
    buf.seek(0)
    with np.load(buf) as z:  # as a checkpoint would: no pickles allowed by np.load
        loaded = {k: z[k] for k in z.files}
    tail, _ = run_optimizer(name, 7, sphere, state=loaded, start=5)
    assert all(np.array_equal(x, y) for x, y in zip(straight, head + tail))


@pytest.mark.parametrize("name", OPTIMIZER_NAMES)
def test_step_size_starts_at_the_setting_and_shrinks_near_the_optimum(name):
    opt = get_optimizer(name)
    if name == "ga":
        assert opt.step_size is None  # its mutation sigma is a setting, not state
        return
    params = opt.params_of(small_config(name))
    state = opt.init(rng=np.random.default_rng([0, 0]), params=params, n_genes=GENES)
    assert opt.step_size(state) == pytest.approx(params.sigma)
    _, state = run_optimizer(name, 150, sphere)
    assert opt.step_size(state) < 0.5 * params.sigma


def test_non_finite_fitness_ranks_last():
    for name in AVAILABLE:
        def objective(x):
            f = sphere(x)
            f[::3] = np.nan
            return f
        history, _ = run_optimizer(name, 20, objective)
        assert np.all(np.isfinite(history[-1]))


def test_missing_optional_library_names_the_install_command(monkeypatch):
    monkeypatch.setitem(sys.modules, "cmaes", None)  # import cmaes now raises ImportError
    with pytest.raises(OptionalDependencyError, match=r"pip install 'roadevo\[cmaes\]'"):
        get_optimizer("cma-es")
    get_optimizer("snes")  # NumPy only


def test_unknown_optimizer_and_bad_settings_are_refused_with_the_key():
    with pytest.raises(ConfigError, match="optimizer.name"):
        config_from_dict({"optimizer": {"name": "de"}}, "my.toml")
    with pytest.raises(ConfigError, match="my.toml.*optimizer.snes.population.*even"):
        config_from_dict({"optimizer": {"snes": {"population": 7}}}, "my.toml")
    with pytest.raises(ConfigError, match="optimizer.cma_es.sigma"):
        config_from_dict({"optimizer": {"cma_es": {"sigma": -1.0}}}, "my.toml")
    with pytest.raises(ConfigError, match="unknown optimizer"):
        get_optimizer("de")


def test_saved_configs_without_an_optimizer_table_are_ga_runs():
    saved = sorted((Path(__file__).resolve().parents[2] / "docs" / "results" / "runs").glob("*/config.toml"))
    assert saved
    for path in saved:
        assert "[optimizer" not in path.read_text()
        assert load_config(path).optimizer.name == "ga"
    assert ExperimentConfig().optimizer.name == "ga"


def test_command_line_chooses_the_optimizer(capsys):
    from roadevo.cli.main import main

    assert main(["evolve", "--optimizer", "snes", "--print-config"]) == 0
    assert 'name = "snes"' in capsys.readouterr().out
    assert main(["evolve", "--optimizer", "nelder-mead", "--print-config"]) == 2
    assert "optimizer.name" in capsys.readouterr().err
    assert main(["evolve", "--optimizer", "snes", "--resume", "--out", "x"]) == 2
    assert "drop --optimizer" in capsys.readouterr().err
