"""How much of Test I can be driven at all through roadevo's sensor? A hand-written ceiling.

A scene-aware steering rule, given what no evolved agent is given (which channel is the
noise and which way the other two differ between road and ground), looks at the 5x5 grid
as "road-ness" (the road's H channel minus its L channel), finds the road's centroid in each
row (-2 = the left column, +2 = the right one), and turns away from the road's offset:
turn = -(k_near x centroid of rows 3-4 + k_far x centroid of rows 0-1), forward command
1 - slow x |turn|, the wheels (forward - turn, forward + turn). It runs the 225 trials of
Test I (the suite of ``roadevo test1``: 15 road shapes x 3 scenes x 5 start headings, 1000
steps, success = the penultimate tile) through the Gymnasium environment, which shares the
evolution engine's sensor, noise channel and kinematics.

The rule's three numbers are chosen on the suite itself (a small grid), so the best is a
ceiling, not a fair competitor; it is then rerun on a Test I suite of other roads and noise
(``--check-seed``). ``--mix scene-N`` gives the rule scene N's channel weights in every
scene: a fixed-colour driver, which must fail where its H or L channel is the noise.

If the rule completes a road type, that road type is drivable through the grid and the
evolved agents' failures there are the search's (docs/results.md, "Test I ceiling").

    python experiments/hand_steering_test1.py --out docs/results/hand-steering-test1 --scene-contrast 0.2 \\
        --agent docs/results/lab-campaign/dynamic/seed-113/test1/test1.csv:113-1214 \\
        --agent docs/results/lab-campaign/dynamic/seed-115/test1/test1.csv:115-1978
    python experiments/hand_steering_test1.py --steering difference --slow 0 0.5 --scene-contrast 0.2 \\
        --out docs/results/hand-steering-test1/difference
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from roadevo.analysis.tables import read_trials_csv
from roadevo.envs.gymnasium_env import RoadFollowingEnv
from roadevo.evaluation.postevaluation import DEFAULT_SUITE_SEED, POSTEVAL_MAX_STEPS, TEST1_SCENES, test1_suite
from roadevo.scene.texture import DEFAULT_SCENE_CONTRAST, TABLE1


COLUMN_OFFSETS = np.arange(5) - 2.0
"""Each grid column's offset from the centre (-2 = the leftmost)."""


def roadness_weights(scene: int) -> np.ndarray:
    """Per channel: +1 where the road is high (H), -1 where it is low (L), 0 for the noise."""
    return np.array([{"H": 1.0, "L": -1.0, "N": 0.0}[c] for c in TABLE1[scene]])


def wheels_for(turn: float, slow: float) -> list[float]:
    """(M_L, M_R) for a turn command (clipped to [-1, 1]; > 0 turns left), forward 1 - slow x |turn|."""
    turn = float(np.clip(turn, -1.0, 1.0))
    forward = 1.0 - slow * abs(turn)
    return [forward - turn, forward + turn]


@dataclass(frozen=True)
class Rule:
    k_near: float
    """Turn per unit of the road's offset in the two bottom rows (the ground just ahead)."""
    k_far: float
    """Turn per unit of the road's offset in the two top rows (look-ahead)."""
    slow: float
    """Forward command 1 - slow x |turn|: how much the robot slows in bends."""

    def wheels(self, obs: np.ndarray, weights: np.ndarray) -> list[float]:
        road = (obs @ weights).reshape(5, 5)
        road = road - road.min(axis=1, keepdims=True)
        centroid = (road * COLUMN_OFFSETS).sum(axis=1) / np.maximum(road.sum(axis=1), 1e-9)
        return wheels_for(-(self.k_near * centroid[3:5].mean() + self.k_far * centroid[0:2].mean()), self.slow)


@dataclass(frozen=True)
class DifferenceRule:
    """The unnormalised rule of ``hand_steering.py``: turn = gain x (road-ness of the left two
    columns - the right two, rows 1-3), forward 1 - slow x |turn| (kept for the comparison)."""

    gain: float
    slow: float

    def wheels(self, obs: np.ndarray, weights: np.ndarray) -> list[float]:
        road = (obs @ weights).reshape(5, 5)
        return wheels_for(self.gain * (road[1:4, 0:2].mean() - road[1:4, 3:5].mean()), self.slow)


def run_suite(rule: Rule, mix: str = "scene-aware", suite_seed: int = DEFAULT_SUITE_SEED,
              scene_contrast: float = DEFAULT_SCENE_CONTRAST) -> list[dict]:
    """One row per Test I trial of the rule (``mix``: 'scene-aware' or 'scene-N', see above)."""
    return run_trials(rule, mix, test1_suite(suite_seed), scene_contrast)


def run_trials(rule: Rule, mix: str, trials: list, scene_contrast: float = DEFAULT_SCENE_CONTRAST) -> list[dict]:
    """One row per trial (Test I trials of one suite) of the rule driving with ``mix``, in colour
    scenes of H − L = ``scene_contrast``."""
    roads = list({id(t.road): t.road for t in trials}.values())
    env = RoadFollowingEnv(scene=list(TEST1_SCENES), roads=roads, max_steps=POSTEVAL_MAX_STEPS, scene_contrast=scene_contrast)
    out = []
    for trial in trials:
        road_index = next(i for i, r in enumerate(roads) if r is trial.road)
        obs, info = env.reset(seed=0, options={"scene": trial.scene, "road": road_index,
                                               "heading_deg": trial.heading_deg, "noise_seed": trial.noise_seed})
        weights = roadness_weights(trial.scene if mix == "scene-aware" else int(mix.removeprefix("scene-")))
        penultimate, reached, done = trial.road.penultimate_tile, 0, False
        while not done:
            obs, _, terminated, truncated, info = env.step(rule.wheels(obs, weights))
            reached = max(reached, info["tile"])
            done = terminated or truncated or reached >= penultimate
        out.append({**trial.columns(), "success": int(reached >= penultimate), "tiles_reached": reached,
                    "steps": info["steps"], "left_road": int(info["left_road"])})
    return out


def road_type(row: dict) -> str:
    return "straight" if row["road_kind"] == "straight" else f"{row['road_kind']} {row['bound_or_angle']:g}"


def summary(rows: list[dict]) -> dict:
    """Success percentages over all trials, by scene and by road type."""
    groups: dict[str, list[int]] = {}
    for r in rows:
        for key in ("all", f"scene{r['scene']}", road_type(r)):
            groups.setdefault(key, []).append(r["success"])
    return {key: round(100.0 * sum(v) / len(v), 1) for key, v in groups.items()}


ROAD_TYPES = ("straight", "random 20", "random 30", "random 40", "random 50", "bend 20", "bend 30", "bend 40")


def agent_rows(spec: str) -> tuple[str, list[dict]]:
    """'TEST1_CSV:AGENT' -> (AGENT, its rows of that Test I trials file), for the figure."""
    path, _, agent = spec.rpartition(":")
    if not path or not agent:
        raise SystemExit(f"--agent {spec!r}: expected TEST1_CSV:AGENT, e.g. docs/results/lab-campaign/dynamic/seed-113/test1/test1.csv:113-1214")
    rows = [r for r in read_trials_csv(path) if r["agent"] == agent]
    if not rows:
        raise SystemExit(f"{path}: no trials of agent {agent!r}")
    return agent, rows


def figure(drivers: dict[str, list[dict]], path: Path) -> None:
    """Success by road type, one bar per driver."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(12, 3.8))
    width = 0.8 / len(drivers)
    for k, (label, rows) in enumerate(drivers.items()):
        s = summary(rows)
        ax.bar(np.arange(len(ROAD_TYPES)) + (k - (len(drivers) - 1) / 2) * width, [s.get(t, 0.0) for t in ROAD_TYPES],
               width, label=f"{label} ({s['all']:.1f} %)")
    ax.set_xticks(np.arange(len(ROAD_TYPES)), ROAD_TYPES)
    ax.set_ylabel("Test I success, %")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("Test I by road type: the hand-written ceiling and evolved agents (all scenes and headings)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_csv(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True,
                   help="folder for grid.csv, trials.csv, check-trials.csv, summary.json, figure.png")
    p.add_argument("--k-near", type=float, nargs="+", default=[0.5, 0.8, 1.5])
    p.add_argument("--k-far", type=float, nargs="+", default=[0.0, 0.2])
    p.add_argument("--slow", type=float, nargs="+", default=[0.5, 0.8])
    p.add_argument("--steering", default="centroid", choices=["centroid", "difference"],
                   help="centroid: the Rule above (grid over --k-near, --k-far, --slow); "
                        "difference: the DifferenceRule (grid over --gain, --slow)")
    p.add_argument("--gain", type=float, nargs="+", default=[1.0, 2.0, 4.0, 8.0])
    p.add_argument("--mix", default="scene-aware", choices=["scene-aware", "scene-1", "scene-2", "scene-3"])
    p.add_argument("--agent", action="append", default=[], metavar="TEST1_CSV:AGENT",
                   help="an evolved agent's Test I trials to draw beside the rule in figure.png (repeatable)")
    p.add_argument("--scene-contrast", type=float, default=DEFAULT_SCENE_CONTRAST, metavar="C",
                   help=f"H - L of the colour scenes, in [0, 1] (default {DEFAULT_SCENE_CONTRAST}, evolution's; "
                        "docs/results.md's ceiling was measured at 0.2)")
    p.add_argument("--check-seed", type=int, default=DEFAULT_SUITE_SEED + 1,
                   help="suite seed of the rerun of the best rule on other Test I roads and noise")
    a = p.parse_args(argv)
    if not 0.0 <= a.scene_contrast <= 1.0:
        p.error(f"--scene-contrast {a.scene_contrast}: expected H - L in [0, 1]")
    a.out.mkdir(parents=True, exist_ok=True)
    grid, best = [], None
    if a.steering == "centroid":
        rules = [Rule(*values) for values in itertools.product(a.k_near, a.k_far, a.slow)]
    else:
        rules = [DifferenceRule(*values) for values in itertools.product(a.gain, a.slow)]
    for rule in rules:
        rows = run_suite(rule, a.mix, scene_contrast=a.scene_contrast)
        grid.append({**asdict(rule), **summary(rows)})
        print(json.dumps(grid[-1]), flush=True)
        if best is None or grid[-1]["all"] > best[0]["all"]:
            best = (grid[-1], rows, rule)
    write_csv(a.out / "grid.csv", grid)
    write_csv(a.out / "trials.csv", best[1])
    check = run_suite(best[2], a.mix, a.check_seed, a.scene_contrast)
    write_csv(a.out / "check-trials.csv", check)
    result = {"mix": a.mix, "steering": a.steering, "scene_contrast": a.scene_contrast, "rule": asdict(best[2]),
              "suite_seed": DEFAULT_SUITE_SEED, "test1": best[0],
              "check_seed": a.check_seed, "check": summary(check)}
    (a.out / "summary.json").write_text(json.dumps(result, indent=2) + "\n")
    figure({f"rule, {a.mix}": best[1], **dict(agent_rows(spec) for spec in a.agent)}, a.out / "figure.png")
    print(f"best rule {asdict(best[2])}: Test I {best[0]['all']} % (suite {DEFAULT_SUITE_SEED}), "
          f"{result['check']['all']} % on suite {a.check_seed}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
