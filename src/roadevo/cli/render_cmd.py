"""``roadevo render``: the reference camera image, its 5×5 grid next to the fast sensor's,
a top-down picture, or a gallery of every scene and texture."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from roadevo.camera.render import grid_means, render
from roadevo.camera.sensor import PRESETS, FastSensor, build_sensor_maps
from roadevo.errors import OutputError, UsageError
from roadevo.scene.road import Road, load_road, random_road
from roadevo.scene.scenes import Scene, colour_scene, texture_scene
from roadevo.scene.texture import DEFAULT_SCENE_CONTRAST, TEXTURE_NAMES, named_texture

EPILOG = """\
The road is either a road file (see `roadevo road`) or a random road of 20 tiles, turns
within ±20° and a first turn to the left, as in evolution, made from --road-seed.

--grid-json writes {"reference": [[[r, g, b] x 5] x 5], "fast": ...}: the raw channel
means of each grid cell (rows top to bottom, values in [0, 1], before the colour mixing and
before the scene's noise channel is replaced), from the rendered image and from the fast
sensor, so one can be checked against the other. The fast grid comes from the sensor preset
that roadevo uses for that kind of scene unless --sensor-preset says otherwise: 'standard'
(evolution's) for the colour scenes, 'precise' (Test II's) for texture scenes.

examples:
  roadevo render --scene 2 --road-seed 3 --pose 1.0,0.2,10 --out view.png --grid-json grid.json
  roadevo render --road-texture sand --ground-texture grass --road road.json --out view.png
  roadevo render --scene 1 --road-seed 3 --top-down --annotate --pose=-0.5,0,15 --out map.png
  roadevo render --road-seed 3 --gallery gallery
"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "render",
        help="draw the robot's camera image, its 5x5 grid, or a top-down picture",
        description="Render the reference camera image (250x200, one ray per pixel) of a road in a scene.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    look = p.add_argument_group("scene (default: --scene 1)")
    look.add_argument("--scene", metavar="1|2|3", help="one of the three colour scenes of the paper's Table 1")
    look.add_argument(
        "--road-texture",
        metavar="NAME|FILE",
        help=f"road surface: one of {', '.join(TEXTURE_NAMES)}, or a PNG/JPEG file (1.40 m per image, edges faded); "
        "needs --ground-texture",
    )
    look.add_argument(
        "--ground-texture",
        metavar="NAME|FILE",
        help="ground surface, tiled every 2.56 m: a texture name as for --road-texture, or a PNG/JPEG file; needs --road-texture",
    )
    look.add_argument(
        "--scene-contrast", type=float, metavar="C",
        help=f"with a colour scene: H - L of Table 1, in [0, 1] (the config's environments.scene_contrast; default {DEFAULT_SCENE_CONTRAST})",
    )
    where = p.add_argument_group("road (default: --road-seed 0)").add_mutually_exclusive_group()
    where.add_argument("--road", type=Path, metavar="FILE.json", help="road file, as written by `roadevo road`")
    where.add_argument("--road-seed", type=int, metavar="S", help="seed of a random evolution-style road (20 tiles, ±20°, first turn left)")
    p.add_argument(
        "--pose",
        default="0,0,0",
        metavar="X,Y,HEADING_DEG",
        help="robot position in metres and heading in degrees, counter-clockwise from +x (default 0,0,0: "
        "where generated roads start, facing along their first tile); write --pose=-1,0,0 when X is negative",
    )
    out = p.add_argument_group("outputs (at least one)")
    out.add_argument("--out", type=Path, metavar="IMG.png", help="image to write: the 250x200 camera view, or the top-down picture with --top-down")
    out.add_argument("--grid-json", type=Path, metavar="FILE", help="write the reference and fast-sensor 5x5 grids of raw channel means as JSON")
    out.add_argument("--sensor-preset", choices=tuple(PRESETS),
                     help="fast-sensor preset of the --grid-json 'fast' grid (default: standard for --scene, precise for textures)")
    out.add_argument("--top-down", action="store_true", help="make --out a top-down picture of the road on its ground, in metres")
    out.add_argument("--annotate", action="store_true", help="with --top-down: draw the on-road circles, the start and penultimate tiles and the robot")
    out.add_argument(
        "--gallery",
        type=Path,
        metavar="DIR",
        help="write camera and top-down views of the three colour scenes and of each of the six textures, "
        "as road on a contrasting ground and as ground, plus two contact sheets (the scene options are ignored)",
    )
    p.set_defaults(func=run)


def parse_pose(text: str) -> np.ndarray:
    """``X,Y,HEADING_DEG`` as (x, y, heading in radians)."""
    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise UsageError(f"--pose must be X,Y,HEADING_DEG (three numbers: metres, metres, degrees), got {text!r}")
    return np.array([values[0], values[1], math.radians(values[2])])


def choose_scene(args) -> Scene:
    textures = (args.road_texture, args.ground_texture)
    if args.scene is not None and any(textures):
        raise UsageError("give either --scene or --road-texture/--ground-texture, not both")
    if any(textures):
        if args.scene_contrast is not None:
            raise UsageError("--scene-contrast applies to the colour scenes, not to --road-texture/--ground-texture")
        if not all(textures):
            missing = "--ground-texture" if args.road_texture else "--road-texture"
            raise UsageError(f"{missing} is missing: a texture scene needs both --road-texture and --ground-texture")
        return texture_scene(args.road_texture, args.ground_texture)
    number = "1" if args.scene is None else args.scene.strip()
    if number not in ("1", "2", "3"):
        raise UsageError(f"unknown scene {args.scene!r}: --scene must be 1, 2 or 3")
    contrast = DEFAULT_SCENE_CONTRAST if args.scene_contrast is None else args.scene_contrast
    return colour_scene(int(number), 0, contrast)


def choose_road(args) -> Road:
    if args.road is not None:
        return load_road(args.road)
    seed = 0 if args.road_seed is None else args.road_seed
    return random_road(np.random.default_rng(seed), 20, 20.0, "left")


IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")


def run(args) -> int:
    if args.top_down and not args.out:
        raise UsageError("--top-down draws into --out IMG.png, which is missing")
    if not (args.out or args.grid_json or args.gallery):
        raise UsageError("nothing to write: give --out IMG.png, --grid-json FILE or --gallery DIR")
    if args.annotate and not args.top_down:
        raise UsageError("--annotate only applies to --top-down pictures")
    if args.out and args.out.suffix.lower() not in IMAGE_SUFFIXES:
        raise UsageError(f"--out {args.out}: the image must be {', '.join(IMAGE_SUFFIXES)}")
    pose = parse_pose(args.pose)
    road = choose_road(args)
    if args.out or args.grid_json:
        scene = choose_scene(args)
        image = render(scene, road, pose[None])[0] if args.grid_json or not args.top_down else None
        if args.top_down:
            from roadevo.analysis.topdown import save_topdown

            _write(args.out, lambda p: save_topdown(p, scene, road, annotate=args.annotate, pose=pose if args.annotate else None))
        elif args.out:
            _write(args.out, lambda p: save_png(image, p))
        if args.grid_json:
            preset = args.sensor_preset or ("precise" if args.road_texture else "standard")
            grids = reference_and_fast(scene, road, pose, image, preset)
            _write(args.grid_json, lambda p: p.write_text(json.dumps(grids, indent=1) + "\n"))
            print(f"max |reference - fast| = {grids['max_abs_difference']:.5f}")
    if args.gallery:
        write_gallery(args.gallery, road, pose, DEFAULT_SCENE_CONTRAST if args.scene_contrast is None else args.scene_contrast)
    return 0


def save_png(image: np.ndarray, path: Path) -> None:
    """A float image in [0, 1], row 0 at the top, as 8-bit RGB."""
    from PIL import Image

    Image.fromarray(np.round(np.clip(image, 0.0, 1.0) * 255).astype(np.uint8), "RGB").save(path)


def reference_and_fast(scene: Scene, road: Road, pose: np.ndarray, image: np.ndarray, preset: str = "standard") -> dict:
    """Both 5×5×3 grids of raw channel means for one pose, as JSON-ready lists."""
    reference = grid_means(image[None])[0]
    sensor = FastSensor(build_sensor_maps([(scene, road)], preset=preset), [scene.sky], preset=preset)
    fast = sensor.read(np.zeros(1, np.int64), pose[None])[0].reshape(reference.shape)
    return {
        "scene": scene.name,
        "pose": {"x": float(pose[0]), "y": float(pose[1]), "heading_deg": math.degrees(pose[2])},
        "sensor_preset": preset,
        "reference": reference.tolist(),
        "fast": fast.tolist(),
        "max_abs_difference": float(np.max(np.abs(reference - fast))),
    }


def _write(path: Path, write) -> None:
    """Run ``write(path)`` after creating the parent folders; file-system errors become OutputError."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write(path)
    except OSError as e:
        raise OutputError(f"{path}: cannot write ({e.strerror or e})") from None
    print(f"wrote {path}")


def contrasting_partner(name: str) -> str:
    """The named texture whose mean colour is farthest from ``name``'s."""
    means = {n: named_texture(n, "ground").rgb_mean for n in TEXTURE_NAMES}
    return max((n for n in TEXTURE_NAMES if n != name), key=lambda n: float(np.linalg.norm(means[n] - means[name])))


def gallery_scenes(scene_contrast: float = DEFAULT_SCENE_CONTRAST) -> list[tuple[str, str, Scene]]:
    """(file stem, title, scene): the three colour scenes (H − L = ``scene_contrast``), then every
    texture as road on its contrasting partner and as ground under it (pairs that come up twice
    are kept once)."""
    out = [(f"scene{k}", f"colour scene {k}", colour_scene(k, 0, scene_contrast)) for k in (1, 2, 3)]
    pairs = {}
    for name in TEXTURE_NAMES:
        partner = contrasting_partner(name)
        pairs.setdefault((name, partner), None)
        pairs.setdefault((partner, name), None)
    for road, ground in pairs:
        out.append((f"{road}-on-{ground}", f"{road} road on {ground}", texture_scene(road, ground)))
    return out


def write_gallery(folder: Path, road: Road, pose: np.ndarray, scene_contrast: float = DEFAULT_SCENE_CONTRAST) -> list[Path]:
    """Camera views (``camera-*.png``), top-down views (``topdown-*.png``) and one contact sheet
    of each (``camera-sheet.png``, ``topdown-sheet.png``), the colour scenes at H − L =
    ``scene_contrast``; returns the paths written."""
    from matplotlib.figure import Figure

    from roadevo.analysis.topdown import draw_topdown, save_topdown, topdown_extent_m

    entries = gallery_scenes(scene_contrast)
    views = [render(scene, road, pose[None])[0] for _, _, scene in entries]
    written = []

    def emit(path: Path, write) -> None:
        _write(path, write)
        written.append(path)

    for (stem, title, scene), view in zip(entries, views):
        emit(folder / f"camera-{stem}.png", lambda p, v=view: save_png(v, p))
        emit(folder / f"topdown-{stem}.png", lambda p, s=scene, t=title: save_topdown(p, s, road, title=t))
    cols = 3
    rows = math.ceil(len(entries) / cols)
    sheet = Figure(figsize=(3.0 * cols, 2.6 * rows), dpi=110, layout="constrained")
    axes = sheet.subplots(rows, cols).ravel()
    for ax in axes:
        ax.set_axis_off()
    for ax, (_, title, _), view in zip(axes, entries, views):
        ax.imshow(view)
        ax.set_title(title, fontsize=8)
    emit(folder / "camera-sheet.png", sheet.savefig)
    width, height = topdown_extent_m(road)
    sheet = Figure(figsize=(3.2 * cols, rows * (3.2 * height / width + 0.5)), dpi=110, layout="constrained")
    axes = sheet.subplots(rows, cols).ravel()
    for ax in axes[len(entries) :]:
        ax.set_axis_off()
    for ax, (_, title, scene) in zip(axes, entries):
        draw_topdown(ax, scene, road, title=title)
        ax.tick_params(labelsize=6)
        ax.xaxis.label.set_size(7)
        ax.yaxis.label.set_size(7)
    emit(folder / "topdown-sheet.png", sheet.savefig)
    return written
