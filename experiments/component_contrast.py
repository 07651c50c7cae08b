"""What each colour component sees of the road in the three colour scenes of Table 1: the mean
road-minus-ground value of the component (components c = M·rgb + offset,
roadevo.camera.colour_space), and the noise channel's share of it (the perception analysis's
camera_channel_shares of the component alone: |M[k, noise]| / Σ_j |M[k, j]|).

In each scene of Table 1 the two informative channels have opposite road contrasts (H on the
road in one, L in the other), so a mix with non-negative weights adds one contrast to the
other's negation: R, G or B alone, or two of them weighted equally, shows none in one scene,
equal weights none in any, and no fixed non-negative mix keeps more than (H − L)/3 in its worst
scene (weights 2/3, 1/3, 0; the script finds it on a grid over the weights). A component with
weights of opposite signs (a chroma or opponent axis) subtracts instead, and can see the road
better in every scene through a fixed mix, while the noise channel keeps its share of the
component in the scenes where it is noise.

The same for the 15 texture pairs of Test II (the textures' mean palettes, road minus ground;
the sign flips with the ordering), where nothing is noise: how far apart each component sees
the two textures.

    python experiments/component_contrast.py --contrast 0.6 --out docs/results/colour-spaces/component-contrast

Writes OUT/component-contrast.md and .csv, and OUT/test2-pairs.csv. Exit status 0.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from roadevo.camera.colour_space import COLOUR_SPACES, COMPONENT_NAMES, colour_space_map
from roadevo.evaluation.perception import camera_channel_shares
from roadevo.scene.scenes import colour_scene
from roadevo.scene.texture import DEFAULT_SCENE_CONTRAST, PALETTES, TABLE1, TEXTURE_NAMES, scene_channel_values

SCENES = tuple(sorted(TABLE1))
BLIND_BELOW = 1e-9
"""A component whose mean road/ground contrast is below this in a scene sees no road there."""


def component_contrasts(colour_space: str, contrast: float) -> list[dict]:
    """Per component of ``colour_space``: its road-minus-ground mean in each scene, and the
    noise channel's share of it in each scene."""
    matrix, _ = colour_space_map(colour_space)
    rows = []
    for k, name in enumerate(COMPONENT_NAMES[colour_space]):
        row = {"colour_space": colour_space, "component": name}
        for scene in SCENES:
            delta = (np.array(scene_channel_values(scene, "road", contrast))
                     - np.array(scene_channel_values(scene, "ground", contrast)))
            noise = colour_scene(scene, contrast=contrast).noise_channel
            row[f"scene{scene}_contrast"] = float(matrix[k] @ delta)
            row[f"scene{scene}_noise_share"] = float(camera_channel_shares(np.eye(3)[k], colour_space)[noise])
        row["sees_every_scene"] = all(abs(row[f"scene{s}_contrast"]) > BLIND_BELOW for s in SCENES)
        rows.append(row)
    return rows


def test2_pair_contrasts() -> list[dict]:
    """Per unordered pair of Test II textures (in TEXTURE_NAMES order): the difference of their
    mean palettes in each component of every space, first texture minus second."""
    rows = []
    for i, first in enumerate(TEXTURE_NAMES):
        for second in TEXTURE_NAMES[i + 1:]:
            delta = np.array(PALETTES[first][0]) - np.array(PALETTES[second][0])
            row = {"pair": f"{first}/{second}"}
            for space in COLOUR_SPACES:
                matrix, _ = colour_space_map(space)
                for name, value in zip(COMPONENT_NAMES[space], matrix @ delta):
                    row[f"{space}_{name}"] = float(value)
            rows.append(row)
    return rows


def best_fixed_rgb_mix(contrast: float, steps: int = 60) -> tuple[tuple[float, float, float], float]:
    """The non-negative R, G, B weights (summing to 1, on a grid of ``steps`` per unit) whose
    smallest |road − ground| over the three scenes is largest, and that contrast."""
    deltas = [np.array(scene_channel_values(s, "road", contrast)) - np.array(scene_channel_values(s, "ground", contrast))
              for s in SCENES]
    best, best_mix = -1.0, (0.0, 0.0, 0.0)
    for i in range(steps + 1):
        for j in range(steps + 1 - i):
            mix = np.array([i, j, steps - i - j], dtype=np.float64) / steps
            worst = min(abs(float(mix @ d)) for d in deltas)
            if worst > best + 1e-12:
                best, best_mix = worst, tuple(float(w) for w in mix)
    return best_mix, best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--contrast", type=float, default=DEFAULT_SCENE_CONTRAST,
                    help=f"the scenes' H - L (default {DEFAULT_SCENE_CONTRAST}, roadevo's)")
    ap.add_argument("--out", type=Path, required=True, help="folder for component-contrast.md and .csv")
    args = ap.parse_args(argv)
    if not 0.0 <= args.contrast <= 1.0:
        raise SystemExit(f"--contrast {args.contrast}: expected H - L in [0, 1]")
    rows = [row for space in COLOUR_SPACES for row in component_contrasts(space, args.contrast)]
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "component-contrast.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    lines = [f"Mean road − ground value of each component, H − L = {args.contrast:g} "
             "(noise channel's share of the component in brackets)", "",
             "| space | component | " + " | ".join(f"scene {s}" for s in SCENES) + " | sees the road in every scene |",
             "|---|---|" + "---:|" * len(SCENES) + "---|"]
    for row in rows:
        cells = " | ".join(f"{row[f'scene{s}_contrast']:+.3f} ({row[f'scene{s}_noise_share']:.2f})" for s in SCENES)
        lines.append(f"| {row['colour_space']} | {row['component']} | {cells} | {'yes' if row['sees_every_scene'] else 'no'} |")
    pairs = test2_pair_contrasts()
    with open(args.out / "test2-pairs.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(pairs[0]))
        writer.writeheader()
        writer.writerows(pairs)
    columns = [c for c in pairs[0] if c != "pair"]
    lines += ["", "Test II's 15 texture pairs, the difference of their mean palettes in each component "
              "(first minus second)", "",
              "| pair | " + " | ".join(c.replace("_", " ") for c in columns) + " |",
              "|---|" + "---:|" * len(columns)]
    lines += [f"| {row['pair']} | " + " | ".join(f"{row[c]:+.3f}" for c in columns) + " |" for row in pairs]
    medians = {c: float(np.median([abs(row[c]) for row in pairs])) for c in columns}
    lines += ["", "median |difference| over the pairs: " + ", ".join(f"{c.replace('_', ' ')} {v:.3f}" for c, v in medians.items())]
    mix, worst = best_fixed_rgb_mix(args.contrast)
    lines += ["", f"The best fixed non-negative R, G, B mix in its worst scene: {worst:.3f} "
              f"(weights {', '.join(f'{w:.2f}' for w in mix)})"]
    text = "\n".join(lines) + "\n"
    (args.out / "component-contrast.md").write_text(text)
    print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
