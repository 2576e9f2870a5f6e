"""The machine a record names (`provenance.machine()`), read from a cpuinfo file written here."""

import os
import platform

from lfs_lerobot.provenance import machine

CPUINFO = """processor\t: 0
vendor_id\t: AuthenticAMD
model name\t: AMD EPYC 9R14 96-Core Processor
flags\t\t: fpu sse2 avx avx2 avx512f avx512bw avx512_bf16 sha_ni

processor\t: 1
vendor_id\t: AuthenticAMD
model name\t: AMD EPYC 9R14 96-Core Processor
flags\t\t: fpu sse2 avx avx2 avx512f avx512bw avx512_bf16 sha_ni
"""


def test_the_machine_is_the_cpu_model_its_usable_cores_and_the_step_relevant_instructions(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text(CPUINFO)
    found = machine(info)
    assert found["cpu"] == "AMD EPYC 9R14 96-Core Processor"
    assert found["cpu_flags"] == ["avx2", "avx512f", "avx512_bf16"]  # no amx_tile; sha_ni is not one of them
    assert found["cores"] == len(os.sched_getaffinity(0))


def test_without_cpuinfo_the_model_is_the_platforms(tmp_path):
    found = machine(tmp_path / "absent")
    assert found["cpu"] == (platform.processor() or platform.machine()) and found["cpu_flags"] == []
