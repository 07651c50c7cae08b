"""The ask/tell interface every optimiser implements (described in :mod:`roadevo.optim`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

State = dict[str, np.ndarray]
"""An optimiser's whole memory between calls: arrays only, so a checkpoint holds it as it is."""


@dataclass(frozen=True)
class Optimizer:
    """One optimiser: its pure functions and where its settings live."""

    name: str
    init: Callable[..., State]
    ask: Callable[..., tuple[np.ndarray, State]]
    tell: Callable[..., State]
    params_of: Callable[[Any], Any]
    """Its settings dataclass from an ExperimentConfig."""
    population_size: Callable[[Any], int]
    """Genomes per generation, from its settings."""
    requires: tuple[str, str] | None = None
    """(module, pip requirement) of an optional library it needs."""
    step_size: Callable[[State], float] | None = None
    """The mean step size (σ) its state holds now, for an optimiser that adapts one; None for
    one whose step is a fixed setting (the GA's ``mutation_sigma``)."""
