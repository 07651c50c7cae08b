"""What machine and software made a result, recorded beside it.

A run is a pure function of its config on one machine (same seed, same bits: resume, workers
and threads are tested to change nothing). Across machines it is not quite: Numba compiles for
the host CPU and the C maths library picks its code by CPU features, so another CPU may give
a fitness a few last bits apart, and a closed sensor-motor loop can grow that into a different
trajectory for some individuals. Run directories and post-evaluations therefore say which
machine made them (:func:`machine_record`), so that a reader who reruns a result knows whether
to expect it to the bit or to rounding.
"""

from __future__ import annotations

import platform
import subprocess
from pathlib import Path

CPUINFO = Path("/proc/cpuinfo")
PACKAGE_DIR = Path(__file__).resolve().parent


def _cpuinfo_field(name: str) -> str | None:
    """A field of the first processor in /proc/cpuinfo (Linux), or None where there is none."""
    try:
        text = CPUINFO.read_text()
    except OSError:
        return None
    for line in text.splitlines():
        key, _, value = line.partition(":")
        if key.strip() == name:
            return value.strip()
    return None


def source_commit(directory: Path = PACKAGE_DIR) -> str | None:
    """The git commit of the roadevo source in ``directory`` (the package's own), with "+dirty"
    when its files there have uncommitted changes; None where they are not files of a git
    checkout (an installed wheel) or git is missing. The version alone names no commit."""
    def git(*args: str) -> subprocess.CompletedProcess | None:
        try:
            return subprocess.run(["git", "-C", str(directory), *args], capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.SubprocessError):
            return None

    tracked = git("ls-files", "--error-unmatch", Path(__file__).name)
    head = git("rev-parse", "HEAD") if tracked is not None and tracked.returncode == 0 else None
    if head is None or head.returncode != 0:
        return None
    status = git("status", "--porcelain", "--untracked-files=no", "--", ".")
    dirty = status is None or status.returncode != 0 or bool(status.stdout.strip())
    return head.stdout.strip() + ("+dirty" if dirty else "")


def machine_record() -> dict:
    """The CPU, the libraries whose code decides the last bits, and the roadevo version:
    ``roadevo``, ``python``, ``numpy``, ``numba``, ``llvmlite``, ``cpu_vendor`` and ``cpu_model``
    (from /proc/cpuinfo; ``platform.processor()`` elsewhere), ``llvm_cpu`` (the CPU Numba
    compiles for), ``numba_threads``, ``platform`` and ``source_commit`` (:func:`source_commit`)."""
    import llvmlite
    import llvmlite.binding
    import numba
    import numpy

    from roadevo import __version__

    return {
        "roadevo": __version__,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "llvmlite": llvmlite.__version__,
        "cpu_vendor": _cpuinfo_field("vendor_id") or platform.machine(),
        "cpu_model": _cpuinfo_field("model name") or platform.processor(),
        "llvm_cpu": llvmlite.binding.get_host_cpu_name(),
        "numba_threads": numba.get_num_threads(),
        "platform": platform.platform(),
        "source_commit": source_commit(),
    }
