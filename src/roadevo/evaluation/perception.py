"""Dynamic colour perception, measured: which channels an agent weights in each scene, and how
fast its mix settles.

Every channel is the noise channel in one colour scene (Table 1). An agent with a fixed mix
therefore gives the same weight to a channel that is noise in one scene and informative in
another; an agent that gives the noise channel at most NOISE_WEIGHT_LIMIT in every scene
cannot be using a fixed mix (the three noise weights of a fixed mix sum to 1). The trials are
Test I's (``roadevo.evaluation.postevaluation.test1_suite``): 75 per scene, with the run's own
trial settings made into post-evaluation trials.

A camera channel's weight is its share of the mix: with α, β, γ weighting the components
c = M·rgb + offset of the run's colour space (``roadevo.camera.colour_space``), the sensor value
is (Mᵀ·(α, β, γ))·rgb plus a constant, and channel j's share is |e_j| / Σ|e| of e = Mᵀ·(α, β, γ).
In RGB that is α, β, γ themselves (non-negative, summing to 1); in every space the three shares
sum to 1 at each step, so the fixed-mix argument above holds there too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadevo.camera.colour_space import colour_space_map
from roadevo.evaluation.agents import Agent, run_config
from roadevo.evaluation.postevaluation import ENV_CHUNK, Test1Trial, postevaluation_settings, test1_suite, traced_trials
from roadevo.scene.scenes import colour_scene
from roadevo.trial.engine import TRACE_COLUMNS

NOISE_WEIGHT_LIMIT = 0.2
"""Largest mean noise-channel weight, in every scene, of an agent counted as perceiving dynamically."""
SETTLE_TOLERANCE = 0.05
"""A mix has settled once every weight stays within this distance of its mean over the trial's second half."""
WEIGHT_COLUMNS = [TRACE_COLUMNS.index(name) for name in ("alpha", "beta", "gamma")]
REVERSED_COLUMN = TRACE_COLUMNS.index("reversed")


@dataclass(frozen=True)
class SceneStrategy:
    """An agent's colour weights in one scene, over that scene's Test I trials."""

    scene: int
    noise_channel: int
    trials: int
    mean_weights: tuple[float, float, float]
    """α, β, γ (the weights of the colour space's components) averaged over every step of every
    trial (longer trials count more)."""
    channel_weights: tuple[float, float, float]
    """The camera channels' R, G, B shares of the mix (camera_channel_shares), averaged the same
    way; in RGB these are ``mean_weights``."""
    noise_weight: float
    """Mean share of the scene's noise channel."""
    settle_step_median: float
    """Median over trials of the step from which the mix stays within SETTLE_TOLERANCE of its
    late mean (0: settled from the start)."""
    success_pct: float
    """Test I success in this scene, from the same trials."""
    weights_over_time: np.ndarray
    """(steps, 3): the mean R, G, B shares at each step over the trials still running (NaN when
    none is); in RGB, α, β, γ."""
    reversed_share: float | None = None
    """Share of the steps (of every trial) in which the reversal neuron reversed the sensor values;
    None for a network without one."""


def settle_step(weights: np.ndarray, tolerance: float = SETTLE_TOLERANCE) -> int:
    """First step from which every weight stays within ``tolerance`` of its mean over the second
    half of the trial; ``weights``: (steps, 3)."""
    n = weights.shape[0]
    if n == 0:
        return 0
    late = weights[n // 2 :].mean(axis=0)
    off = np.flatnonzero(np.max(np.abs(weights - late), axis=1) > tolerance)
    return int(off[-1] + 1) if off.size else 0


def camera_channel_shares(weights: np.ndarray, colour_space: str) -> np.ndarray:
    """Each camera channel's share |e_j| / Σ|e| of the mix, e = Mᵀ·w, for component weights
    ``weights`` (..., 3) in the space ``colour_space`` (NaN rows stay NaN). A mix of non-negative
    weights summing to 1 never has e = 0 in the spaces there are (each has one component whose
    row sums to 1 and two whose rows sum to 0)."""
    matrix, _ = colour_space_map(colour_space)
    effective = np.abs(np.asarray(weights, dtype=np.float64) @ matrix)
    return effective / effective.sum(axis=-1, keepdims=True)


def colour_strategy(agent: Agent, trials: list[Test1Trial] | None = None, chunk: int = ENV_CHUNK) -> list[SceneStrategy]:
    """The agent's strategy in each scene of ``trials`` (default: Test I's 225)."""
    cfg = run_config(agent)
    settings = postevaluation_settings(cfg)
    trials = test1_suite(tile_angles=cfg.environments.tile_angles) if trials is None else trials
    kept, steps, success = traced_trials(agent.genome, trials, settings, cfg.camera, cfg.environments.texture_seed,
                                         [*WEIGHT_COLUMNS, REVERSED_COLUMN], chunk, scene_contrast=cfg.environments.scene_contrast)
    traces, reversed_flags = kept[:, :, :3], kept[:, :, 3]
    out = []
    for scene in sorted({t.scene for t in trials}):
        idx = [i for i, t in enumerate(trials) if t.scene == scene]
        runs = [traces[i][: steps[i]] for i in idx]
        every_step = np.concatenate(runs)
        shares = camera_channel_shares(every_step, cfg.trial.colour_space)
        noise = colour_scene(scene, cfg.environments.texture_seed, cfg.environments.scene_contrast).noise_channel
        stacked = camera_channel_shares(np.stack([traces[i] for i in idx]), cfg.trial.colour_space)  # NaN past a trial's end
        running = np.isfinite(stacked).sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            over_time = np.where(running > 0, np.nansum(stacked, axis=0) / running, np.nan)
        mean, channel_mean = every_step.mean(axis=0), shares.mean(axis=0)
        reversed_share = (float(np.concatenate([reversed_flags[i][: steps[i]] for i in idx]).mean())
                          if settings.reversal_neuron else None)
        out.append(SceneStrategy(
            scene=scene, noise_channel=noise, trials=len(idx), mean_weights=tuple(float(v) for v in mean),
            channel_weights=tuple(float(v) for v in channel_mean), noise_weight=float(channel_mean[noise]),
            settle_step_median=float(np.median([settle_step(r) for r in runs])),
            success_pct=100.0 * float(np.mean([success[i] for i in idx])), weights_over_time=over_time,
            reversed_share=reversed_share,
        ))
    return out


def perceives_dynamically(strategies: list[SceneStrategy], limit: float = NOISE_WEIGHT_LIMIT) -> bool:
    """True when the noise channel gets at most ``limit`` in every scene (impossible for a fixed mix
    when ``limit`` < 1/3)."""
    return all(s.noise_weight <= limit for s in strategies)
