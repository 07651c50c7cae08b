"""roadevo.provenance: the machine record, read from /proc/cpuinfo where there is one."""

import platform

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
                           "numba_threads", "platform"}
    monkeypatch.setattr(provenance, "CPUINFO", tmp_path / "absent")
    record = provenance.machine_record()
    assert record["cpu_vendor"] == platform.machine() and record["cpu_model"] == platform.processor()
