"""Figures of the post-evaluation (Figures 4 and 6) and of the runs (fitness curves), as PNG.

The inputs are the dicts of :mod:`roadevo.analysis.tables`, which are also written as CSV
beside each figure. Figures are drawn on a bare ``Figure`` with the Agg canvas: no pyplot
state, no display needed, safe to call from any process.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure

from roadevo.analysis.style import CHANNEL_COLOURS
from roadevo.analysis.tables import FIGURE4_FACTORS
from roadevo.camera.colour_space import CAMERA_COLOUR_SPACE, DEFAULT_COLOUR_SPACE
from roadevo.errors import OutputError

FACTOR_TITLES = {"scene": "colour scene", "road": "road shape", "heading": "start heading"}


def _colour(k: int):
    return to_rgb(f"C{k % 10}")


def _lighter(rgb, amount: float = 0.55):
    return tuple(c + (1.0 - c) * amount for c in rgb)


def _save(fig: Figure, path: str | Path) -> None:
    FigureCanvasAgg(fig)
    try:
        fig.savefig(path, dpi=120)
    except OSError as e:
        raise OutputError(f"{path}: cannot write the figure ({e.strerror})") from None


FIGURE4_LEGEND_ROWS = 12
"""Agents per column of Figure 4's legend."""


def figure4(data: list[dict], path: str | Path) -> None:
    """Success % of each agent by colour scene, road shape and start heading (the paper's Fig. 4):
    one panel per factor, one bar per agent in each category."""
    agents = list(dict.fromkeys(d["agent"] for d in data))
    per_factor = {f: [d for d in data if d["factor"] == f] for f in FIGURE4_FACTORS}
    categories = {f: list(dict.fromkeys(d["category"] for d in per_factor[f])) for f in FIGURE4_FACTORS}
    widths = [max(len(categories[f]), 1) for f in FIGURE4_FACTORS]
    fig = Figure(figsize=(4.0 + 0.55 * sum(widths) * max(1, len(agents)) ** 0.5, 4.2))
    axes = fig.subplots(1, len(FIGURE4_FACTORS), sharey=True, gridspec_kw={"width_ratios": widths})
    bar = 0.8 / max(len(agents), 1)
    for ax, factor in zip(axes, FIGURE4_FACTORS):
        x = np.arange(len(categories[factor]))
        for k, agent in enumerate(agents):
            value = {d["category"]: d["success_pct"] for d in per_factor[factor] if d["agent"] == agent}
            ax.bar(x - 0.4 + bar * (k + 0.5), [value.get(c, np.nan) for c in categories[factor]], bar,
                   color=_colour(k), label=f"agent {agent}")
        ax.set_xticks(x, categories[factor], rotation=45, ha="right")
        ax.set_title(FACTOR_TITLES[factor])
        ax.set_ylim(0, 100)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("success %")
    # beside the panels, in columns of FIGURE4_LEGEND_ROWS: inside them a legend of many agents
    # would hide the bars and outgrow the panels' height
    axes[-1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small",
                    ncol=-(-max(len(agents), 1) // FIGURE4_LEGEND_ROWS))
    fig.suptitle("Test I: success of the best agent of each run")
    fig.tight_layout()
    _save(fig, path)


def figure6(data: list[dict], path: str | Path) -> None:
    """One stacked bar per texture pair and agent (the paper's Fig. 6): the dark part is the first
    texture as road on the second as ground, the light part the reverse; the whole bar is the
    mean success over both orderings. Bars are labelled AGENT/A/B and grouped by pair."""
    agents = list(dict.fromkeys(d["agent"] for d in data))
    pairs = list(dict.fromkeys((d["texture_a"], d["texture_b"]) for d in data))
    n = len(agents)
    x, labels, in_legend = [], [], set()
    fig = Figure(figsize=(max(8.0, 0.32 * len(data) + 2.0), 5.0))
    ax = fig.subplots()
    for p, pair in enumerate(pairs):
        for k, agent in enumerate(agents):
            d = next((d for d in data if d["agent"] == agent and (d["texture_a"], d["texture_b"]) == pair), None)
            if d is None:
                continue
            pos = p * (n + 1) + k  # one empty slot between pairs
            new = agent not in in_legend  # each agent's two colours once in the legend
            in_legend.add(agent)
            ax.bar(pos, d["dark_portion"], 0.85, color=_colour(k), label=f"{agent}: A road on B ground" if new else None)
            ax.bar(pos, d["light_portion"], 0.85, bottom=d["dark_portion"], color=_lighter(_colour(k)),
                   label=f"{agent}: B road on A ground" if new else None)
            x.append(pos)
            labels.append(d["label"])
    ax.set_xticks(x, labels, rotation=90, fontsize="small")
    ax.set_ylim(0, 1)
    ax.set_ylabel("mean success over both orderings")
    ax.set_title("Test II: success by texture pair (bars labelled AGENT/A/B)")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize="small", ncol=max(1, n), loc="upper right")
    fig.tight_layout()
    _save(fig, path)


CHANNEL_NAMES = ("α (red)", "β (green)", "γ (blue)")
"""The lines of a mix of R, G, B: α, β, γ are the channels' weights."""
SHARE_NAMES = ("red", "green", "blue")
"""The lines of a mix of another colour space's components: the channels' shares of it."""


def colour_over_time_figure(label: str, strategies: list, path: str | Path, step_s: float = 0.2,
                            colour_space: str = DEFAULT_COLOUR_SPACE) -> None:
    """Each camera channel's weight over time in each colour scene (α, β, γ in RGB; their share
    of the mix in another ``colour_space``), averaged over that scene's trials still running
    (``roadevo.evaluation.perception.SceneStrategy``), with each scene's noise channel marked."""
    rgb = colour_space == CAMERA_COLOUR_SPACE
    names = CHANNEL_NAMES if rgb else SHARE_NAMES
    fig = Figure(figsize=(4.0 * len(strategies), 3.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(strategies), sharey=True))
    for ax, s in zip(axes, strategies):
        w = s.weights_over_time
        last = int(np.flatnonzero(np.isfinite(w[:, 0]))[-1]) + 1 if np.isfinite(w[:, 0]).any() else 1
        t = np.arange(last) * step_s
        for ch in range(3):
            noise = ch == s.noise_channel
            ax.plot(t, w[:last, ch], color=CHANNEL_COLOURS[ch], lw=2.2 if not noise else 1.2, ls=":" if noise else "-",
                    label=names[ch] + (" = noise" if noise else ""))
        ax.set_title(f"scene {s.scene}: noise weight {s.noise_weight:.2f}, success {s.success_pct:.0f} %\n"
                     f"mix settles after {s.settle_step_median:g} steps (median of {s.trials})", fontsize=9)
        ax.set_xlabel("time (s)")
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_ylabel("colour weight (mean over trials)" if rgb else
                       f"share of the {colour_space} mix (mean over trials)")
    fig.suptitle(f"Colour perception of agent {label} over its Test I trials", fontsize=10)
    _save(fig, path)
