"""The public API: what ``import roadevo`` offers (see docs/api.md for runnable examples).

**Fitness: higher is better** — everywhere in roadevo: the engine's trial fitness (the
paper's equations 4-6), a genome's mean over environments, what optimisers are told
(those that minimise, such as CMA-ES, are handed −fitness inside :mod:`roadevo.optim`).

These functions are thin: each names the existing piece that does the work (the trial
engine, the generation's environment draw, replay, the post-evaluation suites), so a
result obtained here is the one an evolution or a ``roadevo`` command would get.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from roadevo.config import ExperimentConfig, config_from_dict, config_to_dict, load_config
from roadevo.errors import GenomeError
from roadevo.evaluation.postevaluation import (TEST2_ROADS, TEST2_SENSOR_PRESET, Outcomes, evaluate_genomes,
                                               postevaluation_settings, test1_suite, test2_suite)
from roadevo.evaluation.replay import replay_environment
from roadevo.evolution.run import trial_settings
from roadevo.scene.world_map import MapBuffer
from roadevo.trial.engine import Environment, TrialEngine, TrialResults


def resolve_config(config: ExperimentConfig | str | Path | dict | None = None, **overrides) -> ExperimentConfig:
    """A validated config from ``config`` (None: the paper's experiment; a TOML path; a nested
    dict; a config) with ``overrides`` on top: top-level keys, a table given as a dict changes
    only the keys it names (``resolve_config(ga={"population": 8}, generations=5)``)."""
    if config is None:
        cfg = ExperimentConfig()
    elif isinstance(config, ExperimentConfig):
        cfg = config
    elif isinstance(config, dict):
        cfg = config_from_dict(config, "<dict>")
    else:
        cfg = load_config(config)
    if not overrides:
        return cfg
    data = config_to_dict(cfg)

    def merge(into: dict, changes: dict) -> None:
        for key, value in changes.items():
            if isinstance(value, dict) and isinstance(into.get(key), dict):
                merge(into[key], value)
            else:
                into[key] = copy.deepcopy(value)

    merge(data, overrides)
    return config_from_dict(data, "<overrides>")


def evaluate(genomes: np.ndarray, environments: list[Environment], *, config: ExperimentConfig | None = None,
             trace: bool = False, map_buffer: MapBuffer | None = None) -> TrialResults:
    """Every genome (n, 243), genes in [0, 1], on every environment, with common random
    numbers: all genomes face the same roads, start headings and sensor noise draws.

    Returns arrays of shape (genomes, environments): ``fitness`` per trial (and
    ``individual_fitness()``, the mean per genome of equation 4; evolution ranks by
    :func:`roadevo.trial.fitness.genome_fitness`, which is that mean unless
    ``config.fitness.worst_scene_weight`` is set for the generation), ``steps``,
    ``left_road``, ``tiles_reached``, ... and with ``trace`` every step's state. ``config``
    gives the trial, robot, fitness, gene ranges and camera (default: the paper's).
    ``map_buffer``: reuse one buffer's memory for the world maps across calls (the results
    of an earlier call stay valid; its engine does not).
    """
    cfg = config or ExperimentConfig()
    genomes = np.atleast_2d(np.asarray(genomes, dtype=np.float64))
    bad = ~(np.isfinite(genomes) & (genomes >= 0.0) & (genomes <= 1.0))
    if bad.any():
        i, j = map(int, np.argwhere(bad)[0])
        raise GenomeError(f"genome {i}, gene {j} = {float(genomes[i, j])!r}: genes must be finite and lie in [0, 1] "
                          "(an optimiser of unbounded vectors needs its bounds, or a clip, before evaluate)")
    return TrialEngine(environments, trial_settings(cfg), cfg.camera, map_buffer).run(genomes, trace=trace)


def replay_trial(genome: np.ndarray, environment: Environment, *, config: ExperimentConfig | None = None):
    """One genome on one environment with its trace, as ``roadevo replay`` reports it:
    (summary dict, trace (steps, len(TRACE_COLUMNS)))."""
    cfg = config or ExperimentConfig()
    return replay_environment(genome, environment, trial_settings(cfg), cfg.camera)


def evaluate_test1(genomes: np.ndarray, *, config: ExperimentConfig | None = None, trials: list | None = None) -> Outcomes:
    """Test I (225 trials: 15 road shapes × 3 colour scenes × 5 start headings) of genomes
    evolved under ``config``; ``trials``: a subset of :func:`test1_suite` instead."""
    cfg = config or ExperimentConfig()
    suite = test1_suite(tile_angles=cfg.environments.tile_angles) if trials is None else trials
    return evaluate_genomes(genomes, suite, postevaluation_settings(cfg),
                            cfg.camera, cfg.environments.texture_seed, scene_contrast=cfg.environments.scene_contrast)


def evaluate_test2(genomes: np.ndarray, *, config: ExperimentConfig | None = None, trials: list | None = None,
                   n_roads: int = TEST2_ROADS, sensor_preset: str | None = TEST2_SENSOR_PRESET) -> Outcomes:
    """Test II (30 texture pairs × ``n_roads`` roads) of genomes evolved under ``config``;
    ``trials``: a subset of :func:`test2_suite` instead. ``sensor_preset`` None: the run's own."""
    cfg = config or ExperimentConfig()
    suite = test2_suite(n_roads, tile_angles=cfg.environments.tile_angles) if trials is None else trials
    return evaluate_genomes(genomes, suite,
                            postevaluation_settings(cfg, sensor_preset), cfg.camera, cfg.environments.texture_seed)
