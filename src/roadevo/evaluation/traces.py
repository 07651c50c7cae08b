"""Traced trials behind the agent figures: the computations, returning data, that
:mod:`roadevo.analysis.plots` draws.

* :func:`colour_weight_trials`: one agent's trial in each colour scene (the trial
  ``roadevo replay AGENT --scene S`` runs), with its trace: the α, β, γ it chose per step.
* :func:`test1_traces`: one agent on every Test I trial (the post-evaluation suite) with
  traces, grouped by road shape (:func:`test1_shapes`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roadevo.evaluation import postevaluation as pe
from roadevo.evaluation.agents import Agent, run_config
from roadevo.evaluation.replay import make_road, make_scene, replay
from roadevo.evolution.run import trial_settings
from roadevo.scene.road import DEFAULT_TILE_ANGLES, Road
from roadevo.scene.scenes import Scene, colour_scene
from roadevo.trial.engine import Environment, TrialEngine, TrialSettings

# --- one trial per colour scene ------------------------------------------------------------------


def colour_weight_trials(agent: Agent, road_seed: int = 0, heading_deg: float = 0.0, steps: int = 180, noise_seed: int = 0,
                         scenes: tuple[int, ...] = (1, 2, 3)) -> tuple[Road, TrialSettings, list[tuple[Scene, dict, np.ndarray]]]:
    """The trial ``roadevo replay AGENT --scene S --road-seed R --heading H`` runs, for each scene
    S of ``scenes``: (the road, the run's trial settings, (scene, summary, trace) per scene)."""
    cfg = run_config(agent)
    settings = trial_settings(cfg)
    road = make_road(None, road_seed, cfg.environments.tiles, cfg.environments.bound_deg,
                     tile_angles=cfg.environments.tile_angles)
    trials = []
    for s in scenes:
        scene = make_scene(s, None, None, cfg.environments.texture_seed, cfg.environments.scene_contrast)
        summary, trace = replay(agent.genome, scene, road, heading_deg, steps, noise_seed, settings, cfg.camera)
        trials.append((scene, summary, trace))
    return road, settings, trials


# --- Test I with traces ----------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Shape:
    """One Test I road shape and its trials (3 scenes × 5 headings)."""

    name: str
    road: Road
    environments: list[tuple[int, float, int]]
    """(scene, start heading in degrees, noise seed) per trial."""


def test1_shapes(tile_angles: str = DEFAULT_TILE_ANGLES) -> tuple[list[Shape], int]:
    """The 15 road shapes of Test I with their trials, and the steps per trial: the
    post-evaluation suite (same roads and noise seeds as ``roadevo test1``) for runs whose
    ``environments.tile_angles`` is ``tile_angles``."""
    shapes: dict[int, Shape] = {}
    for tr in pe.test1_suite(tile_angles=tile_angles):
        key = id(tr.road)
        if key not in shapes:
            side = tr.first[:1].upper()
            name = {"random": f"random ±{tr.bound_or_angle:g}° {side}", "bend": f"bend {tr.bound_or_angle:g}° {side}"}.get(tr.road_kind, "straight")
            shapes[key] = Shape(name, tr.road, [])
        shapes[key].environments.append((tr.scene, tr.heading_deg, tr.noise_seed))
    return list(shapes.values()), pe.POSTEVAL_MAX_STEPS


def test1_traces(agent: Agent, progress: bool = False) -> tuple[list[Shape], list[list[np.ndarray]], list[dict]]:
    """Run the agent on every Test I trial with traces (one trial engine per road shape):
    (shapes, traces per shape and trial, outcome dicts per shape and trial)."""
    from tqdm import tqdm

    cfg = run_config(agent)
    shapes, _ = test1_shapes(cfg.environments.tile_angles)
    settings = pe.postevaluation_settings(cfg)
    traces, outcomes = [], []
    for shape in tqdm(shapes, desc="Test I trajectories", unit="road", disable=not progress, leave=False):
        envs = [Environment(colour_scene(s, cfg.environments.texture_seed, cfg.environments.scene_contrast), shape.road,
                            float(shape.road.headings[0] + math.radians(h)), seed) for s, h, seed in shape.environments]
        engine = TrialEngine(envs, settings, cfg.camera)
        res = engine.run(agent.genome[None, :], trace=True)
        n = res.steps[0]
        traces.append([res.trace[0, e, : n[e]] for e in range(len(envs))])
        outcomes.append([{"steps": int(n[e]), "left_road": bool(res.left_road[0, e]),
                          "success": bool(res.tiles_reached[0, e] >= shape.road.penultimate_tile),
                          "tiles_reached": int(res.tiles_reached[0, e])} for e in range(len(envs))])
        del engine, res
    return shapes, traces, outcomes
