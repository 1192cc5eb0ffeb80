"""Machine facts recorded with every run and benchmark result."""

from pathlib import Path

import pytest

from aispo.runtime import cpu_bf16_instructions, cpu_has_amx, machine_info


def test_bf16_instructions_agree_with_the_cpuinfo_flags():
    flags = next((line.split(":", 1)[1].split() for line in Path("/proc/cpuinfo").read_text().splitlines()
                  if line.startswith("flags")), None)
    if flags is None:
        pytest.skip("no /proc/cpuinfo flags on this system")
    found = cpu_bf16_instructions()
    assert set(found) <= {"amx_bf16", "avx512_bf16"}
    assert found == [name for name in ("amx_bf16", "avx512_bf16") if name in flags]
    assert cpu_has_amx() == ("amx_bf16" in found)


def test_machine_info_names_the_cpu_generation():
    info = machine_info()
    assert info["cores"] >= 1 and info["torch_threads"] >= 1
    assert info["bf16_instructions"] == cpu_bf16_instructions()
    if Path("/proc/cpuinfo").is_file():
        assert "family" in info["cpu"] and "model" in info["cpu"]  # "AMD EPYC" alone names several generations
