"""The paper's pipeline as the speed baseline: OpenGL draws each frame, it is read back, and
NumPy averages it into the 5×5 grid (:class:`roadevo.camera.opengl.OpenGLRenderer`).

Run as ``python benchmarks/opengl_baseline.py [--frames N]``: prints one JSON object.
:func:`measure_opengl` returns the same dictionary for the benchmark suite; it raises
:class:`roadevo.errors.OptionalDependencyError` when moderngl or an OpenGL context is missing.

Rates are the best of a few repeats: the baseline gets the benefit of the doubt, so that a
speed-up quoted against it is not inflated by a noisy moment on the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from roadevo.camera.render import grid_means, render
from roadevo.scene.road import random_road
from roadevo.scene.scenes import colour_scene

FRAMEBUFFERS = ("float32", "rgba8")


def baseline_poses(road, n: int, seed: int = 0) -> np.ndarray:
    """Poses (n, 3) as robots meet them: near tile centres, up to 30 cm off the centre line
    and ±30° off the tile heading (the paper's start spread)."""
    rng = np.random.default_rng([seed, 5])
    k = rng.integers(0, road.n_tiles, n)
    h = road.headings[k]
    lateral = rng.uniform(-0.3, 0.3, n)
    x = road.centres[k, 0] - np.sin(h) * lateral
    y = road.centres[k, 1] + np.cos(h) * lateral
    return np.column_stack([x, y, h + np.radians(rng.uniform(-30, 30, n))])


def _best_rates(fns, n_frames: int, repeats: int) -> list[float]:
    """Frames/s of each function, best of ``repeats``; interleaved so that a busy spell on the
    machine does not fall on one of them only."""
    best = [np.inf] * len(fns)
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return [n_frames / b for b in best]


def measure_opengl(n_frames: int = 500, n_check: int = 24, repeats: int = 3, scene_number: int = 1, seed: int = 0) -> dict:
    """Frames/s of the OpenGL pipeline and its agreement with the reference renderer.

    ``opengl_frames_per_s`` is draw + read-back + 5×5 means per frame (the paper's pipeline),
    ``opengl_render_readback_frames_per_s`` the same without the means; both are for the
    faster of the float32 and 8-bit framebuffers (named by ``opengl_framebuffer``), with the
    per-framebuffer rates alongside. Differences are measured on ``n_check`` poses with the
    float32 framebuffer (the 8-bit one adds 1/255 rounding, reported separately).
    """
    from roadevo.camera.opengl import OpenGLRenderer

    scene = colour_scene(scene_number)
    road = random_road(np.random.default_rng([seed, 1]), 20)
    poses = baseline_poses(road, n_frames, seed)
    check = poses[:: max(1, n_frames // n_check)][:n_check]
    ref = render(scene, road, check)  # also compiles the reference kernels outside any timing

    out: dict = {"opengl_n_frames": int(n_frames), "opengl_scene": scene.name}
    rates = {}
    for fb in FRAMEBUFFERS:
        t0 = time.perf_counter()
        gl = OpenGLRenderer(scene, road, framebuffer=fb)
        setup_s = time.perf_counter() - t0
        with gl:
            gl.grid(poses[:20])  # first draws compile llvmpipe's shader variants

            def readback_only(gl=gl):
                for _ in gl.iter_frames(poses):
                    pass

            def with_grid(gl=gl):
                gl.grid(poses)

            r_readback, r_grid = _best_rates([readback_only, with_grid], n_frames, repeats)
            image = gl.render(check)
            grid = gl.grid(check)
            out.setdefault("opengl_renderer", gl.info.get("GL_RENDERER", "?"))
            out.setdefault("opengl_version", gl.info.get("GL_VERSION", "?"))
        diff = np.abs(image - ref)
        grid_diff = np.abs(grid - grid_means(ref))
        rates[fb] = (r_grid, r_readback)
        out[f"opengl_{fb}_frames_per_s"] = r_grid
        out[f"opengl_{fb}_render_readback_frames_per_s"] = r_readback
        out[f"opengl_{fb}_setup_s"] = setup_s
        out[f"opengl_{fb}_mean_abs_pixel_diff"] = float(diff.mean())
        out[f"opengl_{fb}_max_abs_pixel_diff"] = float(diff.max())
        out[f"opengl_{fb}_grid_max_abs_diff"] = float(grid_diff.max())

    best = max(rates, key=lambda fb: rates[fb][0])
    out["opengl_framebuffer"] = best
    out["opengl_frames_per_s"] = rates[best][0]
    out["opengl_render_readback_frames_per_s"] = rates[best][1]
    out["opengl_mean_abs_pixel_diff"] = out["opengl_float32_mean_abs_pixel_diff"]
    out["opengl_max_abs_pixel_diff"] = out["opengl_float32_max_abs_pixel_diff"]
    out["opengl_grid_max_abs_diff"] = out["opengl_float32_grid_max_abs_diff"]
    out["opengl_cpu_count"] = os.cpu_count()
    out["opengl_lp_num_threads"] = os.environ.get("LP_NUM_THREADS", "default (one per CPU)")
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=500, help="frames per timing run (default 500)")
    parser.add_argument("--repeats", type=int, default=3, help="timing runs; the best is kept (default 3)")
    args = parser.parse_args(argv)
    from roadevo.errors import OptionalDependencyError

    try:
        result = measure_opengl(args.frames, repeats=args.repeats)
    except OptionalDependencyError as e:
        print(f"opengl baseline unavailable: {e}", file=sys.stderr)
        return 2
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
