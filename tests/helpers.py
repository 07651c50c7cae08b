"""Hand-made genomes and run-directory checks shared by the tests."""

import csv
import importlib.util
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from roadevo.controller import ctrnn


EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"

# the header of a Test II figure6.csv (roadevo.analysis.tables), for hand-made ones
FIGURE6_HEADER = ("agent,texture_a,texture_b,label,a_on_b_trials,a_on_b_success_pct,b_on_a_trials,b_on_a_success_pct,"
                  "dark_portion,light_portion,mean_success\n")


def write_runs_csv(path: Path, rows: list[dict]) -> Path:
    """A hand-made runs.csv (``roadevo.campaigns.runs_csv``) of ``rows``, dicts of its columns:
    a row without a variant is of variant ``v``, a row with a test1_success_pct and no
    test1_agent gets the agent SEED-1, and a column every reader needs that no row has is
    written empty."""
    from roadevo.campaigns.runs_csv import REQUIRED_COLUMNS

    rows = [{"variant": "v"} | ({"test1_agent": f"{r['seed']}-1"} if r.get("test1_success_pct", "") != "" else {}) | r for r in rows]
    columns = list(dict.fromkeys([*REQUIRED_COLUMNS, *(k for r in rows for k in r)]))
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, restval="", lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return path


def load_experiment(name: str):
    """The script ``experiments/NAME.py`` as a module, registered under its name (a dataclass
    defined in it looks its module up there)."""
    spec = importlib.util.spec_from_file_location(name, EXPERIMENTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def straight_driver_genome(speed_sign: float = 1.0) -> np.ndarray:
    """A genome that ignores its eyes and drives straight at (almost) full speed.

    Input and recurrent weights are zero (genes 0.5), hidden biases +4 so every hidden
    neuron fires at σ(4) ≈ 0.98, and the hidden→output weights push outputs 33 and 35
    (left and right forward) up and 32 and 34 down.
    """
    g = np.full(ctrnn.N_GENES, 0.5)
    g[ctrnn.BIAS_HIDDEN] = 1.0
    w_out = np.full((6, 7), 0.5)
    hi, lo = (1.0, 0.0) if speed_sign > 0 else (0.0, 1.0)
    w_out[:, [1, 3]] = hi
    w_out[:, [0, 2]] = lo
    g[ctrnn.W_OUT] = w_out.ravel()
    return g


# --- run directories --------------------------------------------------------------------------


SMALL_RUN = {
    "seed": 4,
    "generations": 6,
    "ga": {"population": 8, "elites": 2, "parents": 4},
    "environments": {"roads_per_generation": 1, "scenes": [1, 2], "tiles": 8},
    "trial": {"max_steps": 40},
    "run": {"checkpoint_seconds": 0.0},
}
"""A run of a few seconds with every part of a real one (two scenes, elites, a checkpoint each generation)."""


RECORDS_CPU_VENDOR = "GenuineIntel"
"""docs/results was made on an Intel Xeon (docs/performance.md). Numba compiles for the host CPU
and the C maths library picks its code by CPU features, so on another CPU a few results differ
in the last bit (seen on an AMD EPYC: one recorded best fitness 3e-15 apart, one failed Test I
trial of 225 one step longer). There the recorded-run tests check agreement to rounding; the
bit-for-bit contracts on one machine (resume, workers, threads) are tested everywhere."""


def on_records_cpu() -> bool:
    """Whether this machine's CPU is of the vendor that made docs/results."""
    try:
        info = Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    return f"vendor_id\t: {RECORDS_CPU_VENDOR}" in info


def reproduces(actual, recorded) -> bool:
    """Numbers (or arrays) equal to the bit on the records' CPU, to 1e-9 relative elsewhere."""
    actual, recorded = np.asarray(actual, dtype=float), np.asarray(recorded, dtype=float)
    if on_records_cpu():
        return actual.shape == recorded.shape and np.array_equal(actual, recorded)
    return actual.shape == recorded.shape and np.allclose(actual, recorded, rtol=1e-9, atol=1e-9)


def assert_same_records(run_rows: list[dict], recorded_rows: list[dict]) -> None:
    """Generations' records that :func:`reproduces` the recorded ones, column by column."""
    assert [r.keys() for r in run_rows] == [r.keys() for r in recorded_rows]
    for key in recorded_rows[0] if recorded_rows else ():
        assert reproduces([r[key] for r in run_rows], [r[key] for r in recorded_rows]), key


def deterministic_columns(run_dir: Path) -> list[dict]:
    """The rows of a run's generations.csv without the wall-clock seconds."""
    with open(run_dir / "generations.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k != "seconds"} for r in csv.DictReader(f)]


def assert_same_run(a: Path, b: Path) -> None:
    """Two run directories hold the same run: every file, bit for bit, except the wall-clock seconds."""
    files = lambda d: sorted(p.name for p in d.iterdir() if p.is_file())  # noqa: E731
    assert files(a) == files(b)
    assert (a / "config.toml").read_text() == (b / "config.toml").read_text()
    assert deterministic_columns(a) == deterministic_columns(b)
    assert np.array_equal(np.load(a / "best_genomes.npy"), np.load(b / "best_genomes.npy"))
    with np.load(a / "checkpoint.npz") as x, np.load(b / "checkpoint.npz") as y:
        assert np.array_equal(x["population"], y["population"])
        assert int(x["next_generation"]) == int(y["next_generation"])


def roadevo_command(*args: str) -> list[str]:
    """``roadevo ARGS…`` as a subprocess command line (this interpreter, this source tree)."""
    return [sys.executable, "-m", "roadevo", *args]


def kill_9_mid_run(cmd: list[str], run_dir: Path, generations: int, after: int) -> int:
    """Start ``cmd``, a command that evolves a run of ``generations`` generations into ``run_dir``;
    SIGKILL it once the run's generations.csv records more than ``after`` generations. Returns how
    many it had recorded, after checking that the kill landed mid-run."""
    records = run_dir / "generations.csv"
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 240
    while time.time() < deadline and not (records.exists() and records.read_text().count("\n") - 1 > after):
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = records.read_text().count("\n") - 1
    assert 0 < done < generations, "the kill should land mid-run"
    return done
