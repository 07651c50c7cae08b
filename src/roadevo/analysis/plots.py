"""Figures of evolutionary runs, as PNG: fitness curves, the colour strategy, Test I trajectories.

* :func:`fitness_curves_figure`: best and mean ± std fitness per generation, runs overlaid.
* :func:`colour_weights_figure`: α, β, γ over one trial in each colour scene for one agent:
  the dynamic colour strategy made visible (a good agent turns the noise channel down in
  each scene, and which channels it keeps differs between scenes).
* :func:`trajectories_figure`: one agent's paths over the 15 road shapes of post-evaluation
  Test I (each shape in the 3 colour scenes from the 5 start headings), on one sheet.

The "best agent" of a set of runs is the fittest individual of the fittest generation of the
run with the highest best fitness (:func:`best_agent`); ``roadevo plot --each-run`` draws the
agent figures for every run's own best agent.

The trials behind the agent figures are run by :mod:`roadevo.evaluation.traces`. Figures are
drawn on a bare ``Figure`` with the Agg canvas (no pyplot state, no display).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from roadevo.analysis.style import CHANNEL_COLOURS, SCENE_COLOURS
from roadevo.analysis.topdown import tile_outline
from roadevo.camera.colour_space import CAMERA_COLOUR_SPACE, COMPONENT_NAMES
from roadevo.errors import OutputError, RunDirError
from roadevo.evaluation import postevaluation as pe
from roadevo.evaluation.agents import Agent, load_agent, run_label
from roadevo.evaluation.traces import colour_weight_trials, test1_traces
from roadevo.evolution.rundir import read_generations
from roadevo.scene.scenes import CHANNELS
from roadevo.trial.engine import TRACE_COLUMNS

COL = {name: i for i, name in enumerate(TRACE_COLUMNS)}
PLOT_KINDS = ("fitness", "colour", "trajectories")


def _save(fig, path: str | Path, dpi: int = 120) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    path = Path(path)
    try:
        fig.savefig(path, dpi=dpi)
    except OSError as e:
        raise OutputError(f"{path}: cannot write the figure ({e.strerror})") from None
    return path


# --- fitness curves ---------------------------------------------------------------------------


def fitness_curves_figure(run_dirs: list[str | Path], path: str | Path) -> Path:
    """Best (solid) and mean (dashed) fitness per generation with a ± std band, one colour per run."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig = Figure(figsize=(9.0, 5.0), layout="constrained")
    ax = fig.subplots()
    handles = []
    for k, d in enumerate(run_dirs):
        rows = read_generations(d)
        if not rows:
            raise RunDirError(f"{d}/generations.csv: no generation recorded yet")
        g = np.array([r["generation"] for r in rows])
        best = np.array([r["best_fitness"] for r in rows])
        mean = np.array([r["mean_fitness"] for r in rows])
        std = np.array([r["std_fitness"] for r in rows])
        colour = f"C{k % 10}"
        ax.fill_between(g, mean - std, mean + std, color=colour, alpha=0.15, lw=0)
        ax.plot(g, mean, color=colour, lw=1.0, ls="--")
        ax.plot(g, best, color=colour, lw=1.4)
        handles.append(Line2D([], [], color=colour, lw=2, label=f"{run_label(Path(d))} (best {np.nanmax(best):.0f})"))
    styles = [Line2D([], [], color="black", lw=1.4, label="best"), Line2D([], [], color="black", lw=1.0, ls="--", label="mean"),
              Patch(fc="black", alpha=0.15, label="mean ± std")]
    first = ax.legend(handles=handles, loc="upper left", fontsize="small", title="run", ncol=1 + len(handles) // 8)
    ax.add_artist(first)
    ax.legend(handles=styles, loc="lower right", fontsize="small")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness F (equation 4: mean over the generation's trials)")
    ax.set_title("Fitness per generation: best individual, population mean ± std")
    ax.grid(alpha=0.3)
    return _save(fig, path)


# --- agents ----------------------------------------------------------------------------------


def best_agent(run_dirs: list[str | Path]) -> Agent:
    """The fittest generation's best individual of the run with the highest best fitness."""
    best, best_fit = None, -math.inf
    for d in run_dirs:
        rows = read_generations(d)
        fit = np.array([r["best_fitness"] for r in rows])
        if fit.size and np.isfinite(fit).any() and np.nanmax(fit) > best_fit:
            best, best_fit = Path(d), float(np.nanmax(fit))
    if best is None:
        raise RunDirError(f"no generation with a finite best fitness in {', '.join(str(d) for d in run_dirs)}")
    return load_agent(best)


def colour_weights_figure(agent: Agent, path: str | Path, road_seed: int = 0, heading_deg: float = 0.0, steps: int = 180,
                          noise_seed: int = 0, scenes: tuple[int, ...] = (1, 2, 3)) -> Path:
    """α, β, γ over the trial ``roadevo replay AGENT --scene S --road-seed R --heading H`` runs, for
    each scene, and their means per scene: which channels the agent looks at where."""
    from matplotlib.figure import Figure

    road, settings, trials = colour_weight_trials(agent, road_seed, heading_deg, steps, noise_seed, scenes)
    rgb = settings.colour_space == CAMERA_COLOUR_SPACE  # else α, β, γ weight another space's components, not the channels
    fig = Figure(figsize=(4.2 * len(scenes) + 3.2, 3.8), layout="constrained")
    axes = fig.subplots(1, len(scenes) + 1, gridspec_kw={"width_ratios": [4.2] * len(scenes) + [3.2]})
    means = []
    for ax, (scene, summary, trace) in zip(axes, trials):
        t = trace[:, COL["t"]]
        weights = trace[:, COL["alpha"] : COL["alpha"] + 3]
        means.append(np.nanmean(weights, axis=0))
        for ch, name in enumerate(("α", "β", "γ")):
            component = CHANNELS[ch] if rgb else COMPONENT_NAMES[settings.colour_space][ch]
            ax.plot(np.arange(len(t)), weights[:, ch], color=CHANNEL_COLOURS[ch], lw=1.5, label=f"{name} ({component})")
        noise = scene.noise_channel
        if summary["left_road"]:
            ax.axvline(summary["steps"] - 1, color="black", ls="--", lw=0.8)
            ax.text(summary["steps"] - 1, 0.97, " left the road", fontsize=7, va="top", ha="right" if summary["steps"] > 0.6 * steps else "left")
        outcome = "left the road" if summary["left_road"] else "stayed on"
        ax.set_title(f"{scene.name}: noise in {CHANNELS[noise]}\n{outcome} after {summary['steps']} steps, "
                     f"tile {summary['tiles_reached']}/{road.n_tiles - 1}", fontsize=9)
        ax.set_xlim(0, steps)
        ax.set_ylim(0, 1)
        ax.set_xlabel("step (0.2 s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("colour weight")
    axes[0].legend(fontsize=7, loc="center right")
    ax = axes[-1]
    means = np.array(means)
    x = np.arange(len(scenes))
    for ch in range(3):
        ax.bar(x + (ch - 1) * 0.27, means[:, ch], width=0.27, color=CHANNEL_COLOURS[ch], label="αβγ"[ch])
    for i, (scene, _, _) in enumerate(trials):  # mark the noise channel's bar, where a bar is a channel
        noise = scene.noise_channel
        if rgb:
            ax.text(i + (noise - 1) * 0.27, means[i, noise] + 0.02, "N", ha="center", fontsize=8, weight="bold")
    ax.set_xticks(x, [f"scene {s}" for s in scenes])
    ax.set_ylim(0, 1)
    ax.set_title("mean weight over the trial\n" + ("(N: the scene's noise channel)" if rgb else
                 f"(of the {settings.colour_space} components {', '.join(COMPONENT_NAMES[settings.colour_space])})"), fontsize=9)
    ax.legend(fontsize=7)
    fig.suptitle(f"Colour weights of agent {agent.label} (road seed {road_seed}, heading {heading_deg:+g}°, "
                 f"noise seed {noise_seed}, {settings.perception} perception)", fontsize=10)
    return _save(fig, path)


# --- Test I trajectories -----------------------------------------------------------------------


def trajectories_figure(agent: Agent, path: str | Path, progress: bool = False) -> Path:
    """The agent's paths over the 15 Test I road shapes, one panel each: colour = scene,
    ● = reached the penultimate tile (success), × = left the road."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Polygon

    shapes, traces, outcomes = test1_traces(agent, progress)
    cols = 5
    rows = math.ceil(len(shapes) / cols)
    fig = Figure(figsize=(4.0 * cols, 3.6 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    total = 0
    for ax, shape, tr_list, outs in zip(axes, shapes, traces, outcomes):
        road = shape.road
        for k in range(road.n_tiles):
            ax.add_patch(Polygon(tile_outline(road, k), closed=True, fc="#d9d2c5", ec="#b8ad99", lw=0.4, zorder=1))
        for k, colour in ((0, "#00c853"), (road.penultimate_tile, "#ff1744")):
            ax.add_patch(Polygon(tile_outline(road, k), closed=True, fill=False, ec=colour, lw=1.2, zorder=2))
        ax.add_patch(Circle(road.centres[0], 0.1, color="black", zorder=5))
        for (scene, heading, _), tr, out in zip(shape.environments, tr_list, outs):
            colour = SCENE_COLOURS.get(scene, "black")
            xy = np.vstack([road.centres[:1], tr[:, 1:3]])
            xy = xy[np.all(np.isfinite(xy), axis=1)]
            ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=0.9, alpha=0.8, zorder=3)
            if out["success"]:
                ax.plot(*xy[-1], "o", color=colour, ms=4, zorder=4)
            elif out["left_road"]:
                ax.plot(*xy[-1], "x", color=colour, ms=6, mew=1.5, zorder=4)
        wins = sum(o["success"] for o in outs)
        total += wins
        ax.set_title(f"{shape.name}: {wins}/{len(outs)} succeed", fontsize=9)
        ax.margins(0.03)
        ax.set_aspect("equal", adjustable="datalim")  # limits from the tiles and paths, widened to the panel's shape
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.2)
    for ax in axes[len(shapes) :]:
        ax.set_axis_off()
    n_trials = sum(len(o) for o in outcomes)
    handles = [Line2D([], [], color=SCENE_COLOURS[s], lw=1.5, label=f"scene {s}") for s in (1, 2, 3)]
    handles += [Line2D([], [], color="black", marker="o", ls="none", ms=4, label="reached the penultimate tile"),
                Line2D([], [], color="black", marker="x", ls="none", ms=6, mew=1.5, label="left the road"),
                Line2D([], [], color="#00c853", lw=1.2, label="start tile"), Line2D([], [], color="#ff1744", lw=1.2, label="penultimate tile")]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle(f"Test I trajectories of agent {agent.label}: {total}/{n_trials} trials succeed "
                 f"(3 colour scenes × start headings {', '.join(f'{h:g}°' for h in pe.TEST1_HEADINGS)} per road)", fontsize=11)
    return _save(fig, path, dpi=100)


# --- all of them -------------------------------------------------------------------------------


def make_plots(run_dirs: list[str | Path], out: str | Path = "plots", kinds: tuple[str, ...] = PLOT_KINDS,
               each_run: bool = False, road_seed: int = 0, heading_deg: float = 0.0, steps: int = 180,
               noise_seed: int = 0, progress: bool = False) -> list[Path]:
    """Write the chosen figures into ``out``: fitness-curves.png; colour-weights.png and
    test1-trajectories.png for the best agent (with ``each_run``: colour-weights-LABEL.png and
    test1-trajectories-LABEL.png for each run's best agent). Returns the paths written."""
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{out}: cannot create the output directory ({e.strerror})") from None
    written = []
    if "fitness" in kinds:
        written.append(fitness_curves_figure(run_dirs, out / "fitness-curves.png"))
    if "colour" in kinds or "trajectories" in kinds:
        agents = [(f"-{load_agent(d).label}", load_agent(d)) for d in run_dirs] if each_run else [("", best_agent(run_dirs))]
        for suffix, agent in agents:
            if "colour" in kinds:
                written.append(colour_weights_figure(agent, out / f"colour-weights{suffix}.png", road_seed, heading_deg, steps, noise_seed))
            if "trajectories" in kinds:
                written.append(trajectories_figure(agent, out / f"test1-trajectories{suffix}.png", progress))
    return written
