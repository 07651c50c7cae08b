"""The benchmark suite: one JSON object and a readable table.

    python -m benchmarks [--quick] [--out results.json] [--skip-opengl] [--skip-postevaluation] [--skip-gym]

Every number that docs/performance.md quotes comes from this command. Times are
best-of-N wall clock on the machine it runs on; the JSON records that machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time


def machine() -> dict:
    import numba
    import numpy

    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), cpu)
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "numba_threads": numba.config.NUMBA_NUM_THREADS,
            "python": platform.python_version(), "numpy": numpy.__version__, "numba": numba.__version__}


COLOUR_SCENES = ("scene1", "scene2", "scene3")


def fidelity_as_used(poses: int) -> dict:
    """Fidelity of each preset where roadevo uses it: 'standard' (evolution, Test I) in the three
    colour scenes, 'precise' (Test II) in all nine. ``fidelity_mean_abs`` is the largest mean of
    any one scene and ``fidelity_max_abs`` the largest single error, over both; standard's
    texture-scene numbers, which no default uses, are reported beside them."""
    from benchmarks.fidelity import CONTRACT, measure_fidelity

    out: dict = {}
    worst_mean, worst_max = 0.0, 0.0
    for preset, used_in in (("standard", COLOUR_SCENES), ("precise", None)):
        fid = measure_fidelity(poses, preset)
        out["fidelity_poses_per_scene"] = fid["poses"] // len(fid["by_scene"])
        for row in fid["by_scene"]:
            key = row["scene"].replace("/", "_on_").replace("-", "_")
            out[f"fidelity_{preset}_{key}_mean_abs"] = row["mean_abs_error"]
            out[f"fidelity_{preset}_{key}_max_abs"] = row["max_abs_error"]
            if used_in is None or row["scene"] in used_in:
                worst_mean = max(worst_mean, row["mean_abs_error"])
                worst_max = max(worst_max, row["max_abs_error"])
        out[f"fidelity_{preset}_all_scenes_mean_abs"] = fid["mean_abs_error"]
        out[f"fidelity_{preset}_all_scenes_max_abs"] = fid["max_abs_error"]
    out["fidelity_mean_abs"] = worst_mean
    out["fidelity_max_abs"] = worst_max
    out["fidelity_meets_contract"] = worst_mean <= CONTRACT["mean_abs_error"] and worst_max <= CONTRACT["max_abs_error"]
    out["fidelity_scene_contrast"] = fid["scene_contrast"]  # the contract was set at 0.2
    return out


def run_suite(quick: bool, opengl: bool, postevaluation: bool, gym: bool = True) -> dict:
    from benchmarks.engine_speed import measure_engine
    from benchmarks.sensor_speed import measure_render_speed, measure_sensor_speed

    t0 = time.time()
    out: dict = {"machine": machine(), "quick": quick}
    sensor = measure_sensor_speed("standard", repeats=2 if quick else 3)
    out["sensor_frames_per_s"] = sensor["frames_per_second"]
    out["sensor_strata"] = sensor["strata"]
    for preset in ("fast", "precise"):
        out[f"sensor_frames_per_s_{preset}"] = measure_sensor_speed(preset, repeats=2)["frames_per_second"]
    out["reference_frames_per_s"] = measure_render_speed(60 if quick else 120, repeats=2 if quick else 3)["frames_per_second"]
    out.update(measure_engine(quick))
    out.update(fidelity_as_used(120 if quick else 500))
    if opengl:
        try:
            from benchmarks.opengl_baseline import measure_opengl

            gl = measure_opengl(200 if quick else 500)
            out["opengl_frames_per_s"] = gl["opengl_frames_per_s"]
            out["opengl_ratio"] = out["sensor_frames_per_s"] / gl["opengl_frames_per_s"]
            out["opengl_mean_abs_pixel_diff"] = gl.get("opengl_mean_abs_pixel_diff")
            out["opengl_grid_max_abs_diff"] = gl.get("opengl_grid_max_abs_diff")
        except Exception as e:  # the baseline is optional: report why it is missing
            out["opengl_frames_per_s"] = None
            out["opengl_ratio"] = None
            out["opengl_error"] = str(e)
    if postevaluation:
        from benchmarks.postevaluation_speed import measure_postevaluation

        out.update(measure_postevaluation())
    if gym:
        from benchmarks.vector_env_speed import measure_vector_env

        out.update(measure_vector_env(quick))
    from benchmarks.video_speed import measure_video

    out.update(measure_video(200, repeats=1 if quick else 2))
    from benchmarks.optimizer_overhead import measure_optimizers

    out.update(measure_optimizers(generations=1 if quick else 3, repeats=5 if quick else 20))
    out["suite_seconds"] = time.time() - t0
    return out


TARGETS = [
    ("sensor_frames_per_s", ">=", 100_000, "fast sensor frames/s (360 robots, 6 roads)"),
    ("reference_frames_per_s", ">=", 300, "reference renderer frames/s"),
    ("engine_robot_steps_per_s", ">=", 150_000, "engine robot-steps/s, full-length trials"),
    ("generation_seconds_median", "<=", 0.5, "seconds per generation (full-length bound)"),
    ("opengl_ratio", ">=", 150, "fast sensor / OpenGL pipeline"),
    ("peak_rss_mib", "<=", 1024, "peak RSS of a run, MiB"),
    ("vector_env_vs_carracing_1024", ">=", 1000, "vector env (N = 1024) / CarRacing-v3 steps/s"),
    ("fidelity_mean_abs", "<=", 0.001, "fidelity as used: worst scene's mean abs error"),
    ("fidelity_max_abs", "<=", 0.015, "fidelity as used: max abs error"),
]


def table(res: dict) -> str:
    from benchmarks.vector_env_speed import VECTOR_SIZES

    lines = [f"{'measure':52s} {'value':>14s} {'target':>12s}  met"]
    for key, op, target, label in TARGETS:
        v = res.get(key)
        if v is None:
            lines.append(f"{label:52s} {'n/a':>14s} {op + ' ' + str(target):>12s}  -")
            continue
        ok = v >= target if op == ">=" else v <= target
        lines.append(f"{label:52s} {v:14.6g} {op + ' ' + str(target):>12s}  {'yes' if ok else 'NO'}")
    if res.get("carracing_error"):
        lines.append(f"CarRacing-v3 baseline missing: {res['carracing_error']}")
    optimizer_keys = tuple(f"optimizer_{n}_{m}" for n in ("ga", "cma_es", "snes") for m in ("ask_tell_ms", "overhead_pct"))
    for key in ("opengl_frames_per_s", "engine_robot_steps_per_s_1_thread", "engine_robot_steps_per_s_as_run_random_population",
                "generation_seconds_median_random_population", "projected_2000_generations_minutes", "sensor_frames_per_s_fast",
                "sensor_frames_per_s_precise", "fidelity_standard_all_scenes_mean_abs", "fidelity_standard_all_scenes_max_abs",
                "fidelity_precise_all_scenes_mean_abs", "fidelity_precise_all_scenes_max_abs", "test1_seconds_one_agent", "test2_seconds_one_agent", "video_seconds",
                "single_env_steps_per_s", "carracing_steps_per_s") + tuple(f"vector_env_steps_per_s_{n}" for n in VECTOR_SIZES) + (
                "dynamic_steps_per_s_1024", "reversal_steps_per_s_1024", "reversal_vs_dynamic_1024") + optimizer_keys:
        if res.get(key) is not None:
            lines.append(f"{key:52s} {res[key]:14.6g}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repeats and poses (a smoke run, not for reporting)")
    ap.add_argument("--out", help="also write the JSON here")
    ap.add_argument("--skip-opengl", action="store_true", help="do not run the OpenGL baseline")
    ap.add_argument("--skip-postevaluation", action="store_true", help="do not time Test I / Test II")
    ap.add_argument("--skip-gym", action="store_true", help="do not time the Gymnasium environments (nor CarRacing-v3)")
    args = ap.parse_args(argv)
    res = run_suite(args.quick, not args.skip_opengl, not args.skip_postevaluation, not args.skip_gym)
    text = json.dumps(res, indent=1)
    print(text)
    print(table(res), file=sys.stderr)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
