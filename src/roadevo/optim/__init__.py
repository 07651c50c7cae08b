"""Optimisers behind one ask/tell interface: the paper's GA (its operators in ``ga_operators``), CMA-ES and SNES.

Each optimiser is three small pure functions over (population, genes) arrays, called
with keywords (evosax style):

- ``init(rng=, params=, n_genes=) -> state``
- ``ask(rng=, state=, params=) -> (population, state)``: the genomes (n, genes), in [0, 1],
  that the next generation evaluates;
- ``tell(rng=, state=, population=, fitness=, params=) -> state``: learn from their
  fitness (one value per genome, as :mod:`roadevo.api` defines it).

``state`` is a dict of NumPy arrays and nothing else: it is all an optimiser knows between
calls, so a run checkpoints it as it is and resumes to the bit. Randomness is always an
argument (a ``numpy.random.Generator``), never a hidden global: an evolution hands every
call a generator seeded by (seed, stream, generation) (see :mod:`roadevo.evolution.run`).
``params`` is the optimiser's settings dataclass; :meth:`Optimizer.params_of` picks it from
an :class:`~roadevo.config.ExperimentConfig` (``[ga]`` for the GA, ``[optimizer.NAME]``
for the others).

Adding one: a module with its settings dataclass (a docstring per field), ``init``, ``ask``,
``tell`` and ``OPTIMIZER``; its name in :data:`OPTIMIZER_MODULES` (the config's choices come
from there) and its settings as a field of :class:`OptimizerConfig`.

Optimisers that need an optional library name it in ``requires``; :func:`get_optimizer`
imports it and fails with the install command when it is missing. Config files can name
an optimiser whose library is not installed: only running it needs the library.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field

from roadevo.errors import ConfigError, OptionalDependencyError
from roadevo.optim.cma_es import CMAESParams
from roadevo.optim.interface import Optimizer, State
from roadevo.optim.restarts import RestartParams
from roadevo.optim.snes import SNESParams

OPTIMIZER_MODULES: dict[str, str] = {
    "ga": "roadevo.optim.ga",
    "cma-es": "roadevo.optim.cma_es",
    "snes": "roadevo.optim.snes",
}
"""The optimisers by config name, and the module whose ``OPTIMIZER`` implements each."""
OPTIMIZER_NAMES = tuple(OPTIMIZER_MODULES)


@dataclass(frozen=True)
class OptimizerConfig:
    """Which optimiser evolves the genomes, and the settings of the optimisers other than the GA."""

    name: str = "ga"
    """'ga': the paper's genetic algorithm (settings in [ga]); 'cma-es': CMA-ES from the cmaes
    library ([optimizer.cma_es]; pip install 'roadevo[cmaes]'); 'snes': separable natural
    evolution strategy, NumPy only ([optimizer.snes])."""
    cma_es: CMAESParams = field(default_factory=CMAESParams)
    snes: SNESParams = field(default_factory=SNESParams)
    restart: RestartParams = field(default_factory=RestartParams)
    """When the optimiser, whichever it is, starts again after its population went flat
    (:mod:`roadevo.optim.restarts`)."""


def get_optimizer(name: str) -> Optimizer:
    """The optimiser called ``name`` in configs; raises if its optional library is missing."""
    if name not in OPTIMIZER_MODULES:
        raise ConfigError(f"unknown optimizer {name!r}: expected one of {', '.join(map(repr, OPTIMIZER_NAMES))}")
    opt = importlib.import_module(OPTIMIZER_MODULES[name]).OPTIMIZER
    if opt.requires is not None:
        module, requirement = opt.requires
        try:
            importlib.import_module(module)
        except ImportError:
            raise OptionalDependencyError(
                f"the {name!r} optimizer needs the {module} package: pip install {requirement}") from None
    return opt


__all__ = ["OPTIMIZER_NAMES", "Optimizer", "OptimizerConfig", "RestartParams", "State", "get_optimizer"]
