"""The table of runs: each run's records and its best agent on the Test I trials, per colour scene.

Whether a run "solves all three scenes" is decided by behaviour, not by fitness: its best
agent (the fittest individual of its fittest generation) is run on the Test I trials of each
colour scene (75 per scene: 15 road shapes × 5 start headings) and must succeed in at least
``outcomes.SOLVED_PCT`` % of them in every scene.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadevo.errors import RunDirError
from roadevo.evaluation.agents import load_agent, run_config, run_label
from roadevo.evaluation.outcomes import solves_all_scenes
from roadevo.evaluation.postevaluation import (TEST1_SCENES, Test1Trial, check_unique_labels, evaluate_agents, suite_tile_angles,
                                               test1_suite)
from roadevo.evolution.rundir import read_generations



@dataclass(frozen=True)
class RunRow:
    run: str
    run_dir: Path
    perception: str
    generations: int
    configured_generations: int
    final_best: float
    best_ever: float
    best_generation: int
    agent: str
    scene_success_pct: dict[int, float]

    @property
    def solves_all_scenes(self) -> bool:
        return solves_all_scenes(self.scene_success_pct)


def run_rows(run_dirs: list[str | Path], quiet: bool = True) -> tuple[list[RunRow], dict[str, list[dict]], list[Test1Trial]]:
    """The table of runs (best agents evaluated on Test I, drawn for the runs' reading of road
    tile angles), each run's generation records (for the curves), and the Test I trials."""
    run_dirs = [Path(d) for d in run_dirs]
    records, agents = {}, []
    for d in run_dirs:
        rows = read_generations(d)
        if not rows:
            raise RunDirError(f"{d}/generations.csv: no generation recorded yet")
        records[run_label(d)] = rows
        agents.append(load_agent(d))
    check_unique_labels(agents)
    trials = test1_suite(tile_angles=suite_tile_angles(agents))
    outcomes = evaluate_agents(agents, trials, progress=None if quiet else "scenes (Test I)")
    scene_of = np.array([t.scene for t in trials])
    out = []
    for i, (d, agent) in enumerate(zip(run_dirs, agents)):
        rows = records[run_label(d)]
        cfg = run_config(agent)
        best = np.array([r["best_fitness"] for r in rows])
        by_scene = {s: 100.0 * float(outcomes.success[i, scene_of == s].mean()) for s in TEST1_SCENES}
        out.append(RunRow(run_label(d), d, cfg.trial.perception, len(rows), cfg.generations, float(best[-1]),
                          float(np.nanmax(best)), agent.generation, agent.label, by_scene))
    return out, records, trials
