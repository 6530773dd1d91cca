"""The machine line of the benchmark pages is read from the machine, not typed in."""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from benchmarks.report import machine  # noqa: E402


def test_core_count_and_gpu_come_from_the_machine(tmp_path: Path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # no nvidia-smi here
    line = machine()
    assert f", {os.cpu_count()} cores, no GPU," in line
    smi = tmp_path / "nvidia-smi"  # the query nvidia-smi answers on a one-GPU machine
    smi.write_text("#!/bin/sh\necho 'NVIDIA H100 80GB HBM3'\n")
    smi.chmod(smi.stat().st_mode | stat.S_IEXEC)
    assert f", {os.cpu_count()} cores, NVIDIA H100 80GB HBM3," in machine()
