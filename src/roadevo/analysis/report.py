"""One Markdown report over runs: fitness curves, the table of runs, links to the test figures.

The table of runs, and whether each "solves all three scenes", is computed by
:mod:`roadevo.evaluation.run_table`. The per-scene columns make the paper's fixed-colour
control readable: a 'grey' or 'fixed' perception run is expected to fail at least one scene.
"""

from __future__ import annotations

import os
from pathlib import Path

from roadevo.analysis.plots import fitness_curves_figure
from roadevo.analysis.postevaluation_files import (FIGURE4_CSV, FIGURE4_PNG, FIGURE6_CSV, FIGURE6_PNG, TABLE2_CSV, TABLE2_MD,
                                                  TEST1_CSV, TEST2_CSV)
from roadevo.errors import OutputError
from roadevo.evaluation.postevaluation import TEST1_SCENES
from roadevo.evaluation.outcomes import SOLVED_PCT
from roadevo.evaluation.run_table import RunRow, run_rows


def _rel(target: Path, start: Path) -> str:
    return Path(os.path.relpath(target.resolve(), start.resolve())).as_posix()


def runs_markdown(rows: list[RunRow], report_dir: Path) -> str:
    head = ("| Run | Perception | Generations | Final best fitness | Best-ever fitness (gen.) | Best agent | "
            + " | ".join(f"Scene {s} success %" for s in TEST1_SCENES) + " | Solves all three scenes |")
    lines = [head, "|---|---|---:|---:|---:|---|" + "---:|" * len(TEST1_SCENES) + "---|"]
    for r in rows:
        gens = f"{r.generations}" + (f" of {r.configured_generations}" if r.generations < r.configured_generations else "")
        scenes = " | ".join(f"{r.scene_success_pct[s]:.1f}" for s in TEST1_SCENES)
        lines.append(f"| [{r.run}]({_rel(r.run_dir, report_dir)}) | {r.perception} | {gens} | {r.final_best:.2f} | "
                     f"{r.best_ever:.2f} ({r.best_generation}) | {r.agent} | {scenes} | {'yes' if r.solves_all_scenes else 'no'} |")
    by_perception: dict[str, list[RunRow]] = {}
    for r in rows:
        by_perception.setdefault(r.perception, []).append(r)
    tally = "; ".join(f"{p}: {sum(r.solves_all_scenes for r in rs)} of {len(rs)}" for p, rs in by_perception.items())
    return "\n".join(lines) + f"\n\nRuns that solve all three scenes, by perception — {tally}.\n"


def _section(title: str, directory: Path, report_dir: Path, items: list[tuple[str, str]], made_by: str) -> str:
    """A section linking the files of ``directory`` that exist; embeds PNGs and Markdown tables."""
    present = [(name, caption) for name, caption in items if (directory / name).exists()]
    if not present:
        return f"## {title}\n\nNo results in `{directory}`: run `{made_by}` to make them.\n"
    parts = [f"## {title}\n"]
    for name, caption in present:
        path = directory / name
        link = _rel(path, report_dir)
        if name.endswith(".png"):
            parts.append(f"![{caption}]({link})\n")
        elif name.endswith(".md"):
            parts.append(f"{caption} ([{name}]({link})):\n\n{path.read_text().strip()}\n")
        else:
            parts.append(f"- {caption}: [{name}]({link})\n")
    return "\n".join(parts)


def build_report(run_dirs: list[str | Path], out: str | Path = "report.md", test1_dir: str | Path = "test1",
                 test2_dir: str | Path = "test2", quiet: bool = False) -> Path:
    """Write the report and its fitness-curve PNG (``<name>-fitness.png`` beside it); return the report's path."""
    out = Path(out)
    report_dir = out.parent
    try:
        report_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{report_dir}: cannot create the report's directory ({e.strerror})") from None
    rows, records, trials = run_rows(run_dirs, quiet)
    curves_png = report_dir / f"{out.stem}-fitness.png"
    fitness_curves_figure(run_dirs, curves_png)
    test1_dir, test2_dir = Path(test1_dir), Path(test2_dir)
    text = "\n".join([
        "# roadevo report\n",
        "## Fitness\n",
        f"Best fitness and the population's mean ± std per generation (as `roadevo plot` draws them).\n\n![Fitness curves]({_rel(curves_png, report_dir)})\n",
        "## Runs\n",
        f"A run solves all three scenes when its best agent (the fittest individual of its fittest generation) "
        f"succeeds in at least {SOLVED_PCT:g} % of the {len(trials) // len(TEST1_SCENES)} Test I trials of every "
        f"colour scene (15 road shapes × 5 start headings). Success: it reaches the penultimate tile.\n",
        runs_markdown(rows, report_dir),
        _section("Test I", test1_dir, report_dir, [
            (TABLE2_MD, "Table 2, the top ten agents"), (FIGURE4_PNG, "Figure 4"),
            (TEST1_CSV, "all trials"), (TABLE2_CSV, "Table 2 as CSV"), (FIGURE4_CSV, "Figure 4 data"),
        ], "roadevo test1 RUN_DIR…"),
        _section("Test II", test2_dir, report_dir, [
            (FIGURE6_PNG, "Figure 6"), (TEST2_CSV, "all trials"), (FIGURE6_CSV, "Figure 6 data"),
        ], "roadevo test2 AGENT…"),
    ])
    try:
        out.write_text(text)
    except OSError as e:
        raise OutputError(f"{out}: cannot write the report ({e.strerror})") from None
    return out
