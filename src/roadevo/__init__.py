"""roadevo: evolved CTRNN road followers that choose how they see colour.

A re-implementation of "Evolving robust road following with dynamic colour
perception" (ECAL 2013) as research software. See ``docs/architecture.md``; the
public API below is documented, with runnable examples, in ``docs/api.md``.

``import roadevo`` itself loads no Numba and none of roadevo's modules but the Gymnasium
registration (``roadevo.envs``): each public name is imported on first use (module
``__getattr__``). This is so that a process can still choose
Numba's thread count (``NUMBA_NUM_THREADS``, read once when Numba is first imported)
after importing roadevo, as the worker processes of ``roadevo evolve --runs`` do.
"""

from importlib import import_module
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("roadevo")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0+unknown"

_PUBLIC = {
    # configs
    "ExperimentConfig": "roadevo.config",
    "load_config": "roadevo.config",
    "config_from_dict": "roadevo.config",
    "config_to_toml": "roadevo.config",
    "resolve_config": "roadevo.api",
    # environments and evaluation (higher fitness is better: see roadevo.api)
    "draw_environments": "roadevo.evolution.run",
    "Environment": "roadevo.trial.engine",
    "TrialResults": "roadevo.trial.engine",
    "TRACE_COLUMNS": "roadevo.trial.engine",
    "N_GENES": "roadevo.controller.ctrnn",
    "genome_length": "roadevo.controller.ctrnn",
    "evaluate": "roadevo.api",
    "replay_trial": "roadevo.api",
    "replay": "roadevo.evaluation.replay",
    "make_scene": "roadevo.evaluation.replay",
    "make_road": "roadevo.evaluation.replay",
    # post-evaluation
    "evaluate_test1": "roadevo.api",
    "evaluate_test2": "roadevo.api",
    "test1_suite": "roadevo.evaluation.postevaluation",
    "test2_suite": "roadevo.evaluation.postevaluation",
    "Outcomes": "roadevo.evaluation.postevaluation",
    # evolution and optimisers
    "evolve": "roadevo.evolution.run",
    "read_generations": "roadevo.evolution.rundir",
    "load_best_genomes": "roadevo.evolution.rundir",
    "get_optimizer": "roadevo.optim",
    "OPTIMIZER_NAMES": "roadevo.optim",
}

__all__ = ["__version__", *_PUBLIC]


def __getattr__(name: str):
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'roadevo' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted(__all__)


from roadevo.envs import register_envs as _register_envs

_register_envs()  # gymnasium.make("roadevo/RoadFollowing-v0") works after `import roadevo`
