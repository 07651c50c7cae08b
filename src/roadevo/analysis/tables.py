"""Tables from post-evaluation trials: Table 2, and the data behind Figures 4 and 6.

Everything here works on trial rows, dicts with the columns of ``test1.csv`` /
``test2.csv`` (see :mod:`roadevo.evaluation.postevaluation`), either just computed or
read back with :func:`read_trials_csv`; so a table can be rebuilt from the CSV alone.

Definitions (as in docs/postevaluation.md):

- success %: successful trials / all trials of the agent, × 100;
- mean distance and std. dev.: mean and population standard deviation (ddof = 0) of the
  percentage of tiles traversed over the agent's *failed* trials only (a success always
  traverses 100 %). The paper's Table 2 (e.g. 84.89 % success, 14.87 ± 27.27) is only
  consistent with this reading;
- Table 2 order: success % descending, then mean distance descending (the paper's ties,
  2-1972 before 6-1939 and 6-1882 before 2-1808, are in this order), then label.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadevo.errors import OutputError, TrialsFileError
from roadevo.scene.texture import TEXTURE_LABELS, TEXTURE_NAMES

TABLE2_ROWS = 10
"""Agents in Table 2 (paper: the top ten)."""

INT_COLUMNS = ("trial", "scene", "success", "tiles_reached", "steps", "road_index")
FLOAT_COLUMNS = ("bound_or_angle", "heading", "tiles_traversed_pct")
ROAD_KIND_ORDER = ("random", "bend", "straight")


def read_trials_csv(path: str | Path, required: tuple[str, ...] = ("agent", "run", "generation", "success", "tiles_traversed_pct")) -> list[dict]:
    """Rows of a trials CSV, typed like freshly computed rows; errors name the file, line and column."""
    path = Path(path)
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            header = reader.fieldnames or []
            missing = [c for c in required if c not in header]
            if missing:
                raise TrialsFileError(f"{path}: missing column {missing[0]!r} (has: {', '.join(header) or 'nothing'})")
            rows = []
            for line, raw in enumerate(reader, start=2):
                row = {}
                for key, value in raw.items():
                    try:
                        if key in INT_COLUMNS:
                            row[key] = int(value)
                        elif key in FLOAT_COLUMNS:
                            row[key] = float(value)
                        elif key == "generation":
                            row[key] = int(value) if value != "" else None
                        else:
                            row[key] = value
                    except (TypeError, ValueError):
                        raise TrialsFileError(f"{path}: line {line}, column {key!r}: expected a number, got {value!r}") from None
                rows.append(row)
    except FileNotFoundError:
        raise TrialsFileError(f"{path}: not found") from None
    return rows


def write_dicts(path: str | Path, rows: list[dict], columns: tuple[str, ...] | None = None) -> None:
    """A CSV of dicts (columns: ``columns`` or the first row's keys); floats with 6 significant digits."""
    path = Path(path)
    columns = tuple(columns or (rows[0].keys() if rows else ()))
    try:
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=columns, lineterminator="\n")
            w.writeheader()
            for r in rows:
                w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    except OSError as e:
        raise OutputError(f"{path}: cannot write ({e.strerror})") from None


# --- Table 2 ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AgentSummary:
    agent: str
    run: str
    generation: int | None
    trials: int
    successes: int
    success_pct: float
    mean_distance: float
    """Mean % of tiles traversed over the failed trials (NaN when none failed)."""
    std_distance: float
    """Population standard deviation of the same (NaN when none failed)."""


def summarise_agents(rows: list[dict]) -> list[AgentSummary]:
    """One summary per agent, in Table 2 order."""
    by_agent: dict[str, list[dict]] = {}
    for r in rows:
        by_agent.setdefault(r["agent"], []).append(r)
    out = []
    for agent, rs in by_agent.items():
        success = np.array([bool(r["success"]) for r in rs])
        failed = np.array([r["tiles_traversed_pct"] for r in rs if not r["success"]], dtype=float)
        out.append(AgentSummary(
            agent, rs[0]["run"], rs[0]["generation"], len(rs), int(success.sum()), 100.0 * success.mean(),
            float(failed.mean()) if failed.size else math.nan, float(failed.std()) if failed.size else math.nan,
        ))
    # the mean distance is NaN only at 100 % success, where every tied agent has NaN too
    return sorted(out, key=lambda s: (-s.success_pct, -s.mean_distance if math.isfinite(s.mean_distance) else 0.0, s.agent))


def best_agent(rows: list[dict]) -> tuple[AgentSummary, dict[int, float]] | None:
    """The best agent of some trial rows (the first in Table 2 order) and its success % per
    scene (keys: the scenes of its rows, ascending); None without rows. A run's "best Test I
    agent" everywhere in roadevo is this one."""
    summaries = summarise_agents(rows)
    if not summaries:
        return None
    top = summaries[0]
    return top, success_by_scene(rows, top.agent)


def success_by_scene(rows: list[dict], agent: str) -> dict[int, float]:
    """One agent's success % per scene over its trial rows (keys: its rows' scenes, ascending)."""
    return success_by_scene_per_agent([r for r in rows if r["agent"] == agent]).get(agent, {})


def success_by_scene_per_agent(rows: list[dict]) -> dict[str, dict[int, float]]:
    """Every agent's :func:`success_by_scene`, in one pass over the rows (agents in first-row order)."""
    counts: dict[str, dict[int, list[int]]] = {}
    for r in rows:
        tally = counts.setdefault(r["agent"], {}).setdefault(int(r["scene"]), [0, 0])
        tally[0] += bool(r["success"])
        tally[1] += 1
    return {agent: {scene: 100.0 * won / n for scene, (won, n) in sorted(by_scene.items())}
            for agent, by_scene in counts.items()}


def best_per_run(summaries: list[AgentSummary]) -> list[AgentSummary]:
    """The first (best) summary of each run, in the order given; agents without a run stand alone."""
    seen, out = set(), []
    for s in summaries:
        key = s.run or s.agent
        if key not in seen:
            seen.add(key)
            out.append(s)
    return out


def _fmt(v: float) -> str:
    return f"{v:.2f}" if math.isfinite(v) else "–"


def table2_markdown(summaries: list[AgentSummary]) -> str:
    lines = ["| Run-Gen. | Success % | Mean distance | Std. dev. |", "|---|---:|---:|---:|"]
    lines += [f"| {s.agent} | {s.success_pct:.2f} | {_fmt(s.mean_distance)} | {_fmt(s.std_distance)} |" for s in summaries]
    return "\n".join(lines) + "\n"


def write_table2(summaries: list[AgentSummary], md_path: str | Path, csv_path: str | Path) -> None:
    """Table 2 as Markdown (with its definitions) and CSV (with the counts behind each value)."""
    note = ("\nSuccess: the robot reached the penultimate tile. Mean distance and Std. dev.: mean and population "
            "standard deviation of the percentage of tiles traversed over the agent's failed trials "
            "('–': no failed trial).\n")
    try:
        Path(md_path).write_text(table2_markdown(summaries) + note)
    except OSError as e:
        raise OutputError(f"{md_path}: cannot write ({e.strerror})") from None
    write_dicts(csv_path, [
        {"rank": k + 1, "run_gen": s.agent, "success_pct": s.success_pct,
         "mean_distance": s.mean_distance if math.isfinite(s.mean_distance) else "",
         "std_dev": s.std_distance if math.isfinite(s.std_distance) else "",
         "trials": s.trials, "failed_trials": s.trials - s.successes}
        for k, s in enumerate(summaries)
    ])


# --- Figure 4 -----------------------------------------------------------------------------------


def road_category(row: dict) -> str:
    kind, value = row["road_kind"], row["bound_or_angle"]
    if kind == "random":
        return f"random ±{value:g}°"
    if kind == "bend":
        return f"bend {value:g}°"
    return kind


def _category_key(factor: str, row: dict):
    if factor == "scene":
        return row["scene"]
    if factor == "road":
        kind = row["road_kind"]
        return (ROAD_KIND_ORDER.index(kind) if kind in ROAD_KIND_ORDER else len(ROAD_KIND_ORDER), kind, row["bound_or_angle"])
    return row["heading"]


def _category_label(factor: str, row: dict) -> str:
    if factor == "scene":
        return f"scene {row['scene']}"
    if factor == "road":
        return road_category(row)
    return f"{row['heading']:g}°"


FIGURE4_FACTORS = ("scene", "road", "heading")


def success_by(rows: list[dict], agent: str, factor: str) -> list[dict]:
    """Success of ``agent`` per category of ``factor`` ('scene', 'road' or 'heading'), in plot order."""
    cells: dict = {}
    for r in rows:
        if r["agent"] != agent:
            continue
        key = _category_key(factor, r)
        cell = cells.setdefault(key, {"label": _category_label(factor, r), "trials": 0, "successes": 0})
        cell["trials"] += 1
        cell["successes"] += int(bool(r["success"]))
    return [{"agent": agent, "factor": factor, "category": c["label"], "trials": c["trials"], "successes": c["successes"],
             "success_pct": 100.0 * c["successes"] / c["trials"]} for _, c in sorted(cells.items())]


def figure4_data(rows: list[dict], agents: list[str]) -> list[dict]:
    """Figure 4: success of each named agent by colour scene, road kind and start heading."""
    return [cell for agent in agents for factor in FIGURE4_FACTORS for cell in success_by(rows, agent, factor)]


# --- Figure 6 -----------------------------------------------------------------------------------


def texture_label(name: str) -> str:
    """The paper's short name (G, S, B, T1, T2, T3); other textures (image files) keep their name."""
    return TEXTURE_LABELS.get(name, name)


def figure6_data(rows: list[dict]) -> list[dict]:
    """Figure 6: for each agent and unordered texture pair {A, B} (A first in the paper's order),
    the success with A road on B ground and with B road on A ground. The bar's two portions are
    each ordering's successes over the pair's trials, so the bar's height is the pair's mean success."""
    agents = list(dict.fromkeys(r["agent"] for r in rows))
    counts: dict = {}
    for r in rows:
        c = counts.setdefault((r["agent"], r["road_texture"], r["ground_texture"]), [0, 0])
        c[0] += 1
        c[1] += int(bool(r["success"]))
    order = {name: k for k, name in enumerate(TEXTURE_NAMES)}
    names = sorted({t for _, a, b in counts for t in (a, b)}, key=lambda n: (order.get(n, len(order)), n))
    out = []
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            for agent in agents:
                ab, ba = counts.get((agent, a, b)), counts.get((agent, b, a))
                if ab is None and ba is None:
                    continue
                ab, ba = ab or [0, 0], ba or [0, 0]
                total = ab[0] + ba[0]
                out.append({
                    "agent": agent, "texture_a": a, "texture_b": b,
                    "label": f"{agent}/{texture_label(a)}/{texture_label(b)}",
                    "a_on_b_trials": ab[0], "a_on_b_success_pct": 100.0 * ab[1] / ab[0] if ab[0] else math.nan,
                    "b_on_a_trials": ba[0], "b_on_a_success_pct": 100.0 * ba[1] / ba[0] if ba[0] else math.nan,
                    "dark_portion": ab[1] / total, "light_portion": ba[1] / total,
                    "mean_success": (ab[1] + ba[1]) / total,
                })
    return out


def test2_success_pct(figure6_rows: list[dict]) -> dict[str, float]:
    """Each agent's Test II success % from its Figure 6 rows (:func:`figure6_data`, or the rows
    of a figure6.csv): every ordered pair has the same trials, so the mean over the pairs of
    their mean success is the success over all the agent's trials."""
    by_agent: dict[str, list[float]] = {}
    for r in figure6_rows:
        by_agent.setdefault(r["agent"], []).append(float(r["mean_success"]))
    return {agent: 100.0 * sum(v) / len(v) for agent, v in by_agent.items()}
