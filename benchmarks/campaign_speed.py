"""Campaign throughput: generations per second over all runs of a small campaign, with 1 and 2
local workers and on a local Ray, and Ray's overhead per run against the run's own time.

Run as ``python benchmarks/campaign_speed.py [--runs 4] [--generations 20] [--skip-ray]``:
prints one JSON object. The campaign is one variant of a reduced config (population 20, one
road in the three scenes, the paper's 180-step trials) with ``--runs`` seeds, so that the
fixed costs a campaign adds (spawning workers, loading the compiled kernels in each, Ray's
start and scheduling) show against runs of a few seconds; a paper run (2000 generations of
population 60, about 8 min) amortises them completely. Each backend runs the same campaign
into a fresh directory; the run directories are then checked identical.

A backend's ``overhead_per_run_s`` is the slot time its runs did not spend in generations:
(wall time × slots − the runs' own generation seconds from generations.csv) / runs, where the
slots are the workers (Ray: the CPUs given to ``ray.init``). It holds process starts and
imports, scheduling and the gaps between runs (loading the compiled kernels falls in a run's
first generation). ``ray_overhead_per_run_s`` is Ray's minus the local 2 workers', and
``ray_overhead_vs_run`` that over a run's own time. Ray's start (``ray.init``) is reported
apart as ``ray_init_s``. On a loaded machine every number moves: the JSON records the load
average before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from roadevo.campaigns.campaign import run_campaign, spec_from_dict
from roadevo.campaigns.multirun import Backend
from roadevo.evolution.rundir import read_generations


def _spec(runs: int, generations: int):
    return spec_from_dict({
        "campaign": {"seeds": list(range(1, runs + 1))},
        "base": {"generations": generations, "ga": {"population": 20, "elites": 2, "parents": 8},
                 "environments": {"roads_per_generation": 1}, "run": {"checkpoint_seconds": 30.0}},
        "variants": {"bench": {}},
    }, "benchmark")


def _timed(spec, out: Path, backend: Backend, slots: int) -> dict:
    t0 = time.perf_counter()
    result = run_campaign(spec, out, backend, quiet=True)
    wall = time.perf_counter() - t0
    runs = result.summaries["bench"]
    generations = sum(s.generations for s in runs)
    run_seconds = [sum(r["seconds"] for r in read_generations(s.out)) for s in runs]
    return {"wall_s": round(wall, 2), "generations": generations, "generations_per_s": round(generations / wall, 2),
            "mean_run_compute_s": round(float(np.mean(run_seconds)), 2),
            "overhead_per_run_s": round((wall * slots - sum(run_seconds)) / len(runs), 2)}


def measure_campaign(runs: int = 4, generations: int = 20, ray: bool = True) -> dict:
    spec = _spec(runs, generations)
    root = Path(tempfile.mkdtemp(prefix="roadevo-campaign-bench-"))
    out = {"runs": runs, "generations_per_run": generations, "cores": os.cpu_count(),
           "load_average_before": round(os.getloadavg()[0], 2)}
    try:
        out["local_1_worker"] = _timed(spec, root / "w1", Backend(workers=1, threads=1), 1)
        out["local_2_workers"] = _timed(spec, root / "w2", Backend(workers=2, threads=1), 2)
        if ray:
            import ray as ray_module

            t0 = time.perf_counter()
            ray_module.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
            out["ray_init_s"] = round(time.perf_counter() - t0, 2)
            try:
                out["ray_local_2_cpus"] = _timed(spec, root / "ray", Backend(ray_address="", threads=1), 2)
            finally:
                ray_module.shutdown()
            extra = out["ray_local_2_cpus"]["overhead_per_run_s"] - out["local_2_workers"]["overhead_per_run_s"]
            out["ray_overhead_per_run_s"] = round(extra, 2)
            out["ray_overhead_vs_run"] = round(extra / out["ray_local_2_cpus"]["mean_run_compute_s"], 3)
        names = [k for k in ("w1", "w2", "ray") if (root / k).exists()]
        best = [np.load(root / k / "bench" / "seed-1" / "best_genomes.npy") for k in names]
        out["load_average_after"] = round(os.getloadavg()[0], 2)
        out["identical_run_dirs"] = all(np.array_equal(best[0], b) for b in best[1:])
    finally:
        shutil.rmtree(root, ignore_errors=True)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=4)
    p.add_argument("--generations", type=int, default=20)
    p.add_argument("--skip-ray", action="store_true")
    args = p.parse_args(argv)
    print(json.dumps(measure_campaign(args.runs, args.generations, not args.skip_ray), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
