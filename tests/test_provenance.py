"""roadevo.provenance: the machine record, read from /proc/cpuinfo where there is one."""

import platform
import subprocess
from pathlib import Path

from roadevo import provenance


def test_the_cpu_comes_from_cpuinfo_and_from_platform_without_it(tmp_path, monkeypatch):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nvendor_id\t: GenuineIntel\nmodel name\t: Intel(R) Xeon(R) CPU @ 2.20GHz\n\n"
                    "processor\t: 1\nvendor_id\t: GenuineIntel\nmodel name\t: Intel(R) Xeon(R) CPU @ 2.20GHz\n")
    monkeypatch.setattr(provenance, "CPUINFO", info)
    record = provenance.machine_record()
    assert record["cpu_vendor"] == "GenuineIntel" and record["cpu_model"] == "Intel(R) Xeon(R) CPU @ 2.20GHz"
    assert record["python"] == platform.python_version()
    assert set(record) == {"roadevo", "python", "numpy", "numba", "llvmlite", "cpu_vendor", "cpu_model", "llvm_cpu",
                           "numba_threads", "platform", "source_commit"}
    monkeypatch.setattr(provenance, "CPUINFO", tmp_path / "absent")
    record = provenance.machine_record()
    assert record["cpu_vendor"] == platform.machine() and record["cpu_model"] == platform.processor()


def test_the_source_commit_is_the_checkouts_and_none_outside_one(tmp_path):
    """In a git checkout of roadevo (as the tests run): its HEAD, "+dirty" with uncommitted
    changes to the package; None for a directory that is not a checkout of it."""
    package = Path(provenance.__file__).resolve().parent
    head = subprocess.run(["git", "-C", str(package), "rev-parse", "HEAD"], capture_output=True, text=True)
    if head.returncode != 0:
        assert provenance.source_commit() is None
    else:
        dirty = subprocess.run(["git", "-C", str(package), "status", "--porcelain", "--untracked-files=no", "--", "."],
                               capture_output=True, text=True).stdout.strip()
        assert provenance.source_commit() == head.stdout.strip() + ("+dirty" if dirty else "")
    assert provenance.source_commit(tmp_path) is None
