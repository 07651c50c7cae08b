"""Restarts of an optimiser whose population has gone flat.

A generation is *flat* when every genome scores alike (fitness standard deviation below
``flat_std``): the ranks that selection or the strategy's update read are then noise. In our
runs this is the population of identical saturated drivers, both wheels at top speed every
step (``experiments/flat_generation_anatomy.py``; docs/results.md), and no run that went flat
for long ever escaped it. The remedy evolution strategies use (as in IPOP-CMA-ES, here without
the growing population, so that every generation costs the same trials) is to start again:
after ``after_flat_generations`` flat generations in a row, the optimiser's ``init`` is called
afresh with a generator of its own, and the run goes on from the new start. Whether a run
restarts is a pure function of its records, so a resumed run restarts exactly where an
uninterrupted one would.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

FLAT_STD = 0.5
"""A generation whose fitness standard deviation is below this is flat: every individual scores
alike, as a population of identical saturated blind drivers does, and ranks carry no
information (experiments/flat_generation_anatomy.py shows what such agents do)."""


@dataclass(frozen=True)
class RestartParams:
    """When an optimiser starts again (any optimiser: the GA, CMA-ES, SNES)."""

    after_flat_generations: int = 0
    """Start the optimiser afresh (the GA: a new random population; CMA-ES and SNES: a new mean,
    step size and covariance) after this many consecutive flat generations; 0: never, as in the
    paper."""
    flat_std: float = FLAT_STD
    """A generation is flat when the standard deviation of its fitness is below this."""


def restart_generations(std_history: Sequence[float], params: RestartParams) -> list[int]:
    """The generations after which the optimiser restarted, given every generation's fitness
    standard deviation so far (in order): each ends ``after_flat_generations`` flat generations
    in a row counted since the last restart. A non-finite std is not flat."""
    if params.after_flat_generations <= 0:
        return []
    restarts, run = [], 0
    for generation, std in enumerate(std_history):
        run = run + 1 if std < params.flat_std else 0
        if run == params.after_flat_generations:
            restarts.append(generation)
            run = 0
    return restarts


def restart_due(std_history: Sequence[float], params: RestartParams) -> bool:
    """Whether the optimiser restarts after the last generation of ``std_history``."""
    restarts = restart_generations(std_history, params)
    return bool(restarts) and restarts[-1] == len(std_history) - 1
