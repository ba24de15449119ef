"""CPU time of processes, read from /proc/<pid>/stat, and the CPU a run's node processes
spend while the dynamics steps (`SteppingCpu`): what `pmeds-ros bench sweep` holds a
sweep's wall time against."""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

_TICK = 1.0 / os.sysconf("SC_CLK_TCK")  # s per clock tick of /proc/<pid>/stat


def process_cpu(pid: int) -> float | None:
    """User + system CPU s of process `pid` so far (also readable while it is a zombie,
    until it is reaped); None where /proc/<pid>/stat cannot be read (gone, not Linux)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) * _TICK  # utime, stime: fields 14 and 15 of stat(5)
    except (OSError, IndexError, ValueError):
        return None


@dataclass
class SteppingCpu:
    """CPU s every node process of a run spends from the dynamics' start (`start`, when
    the orchestrator starts it stepping) to its last step: `sample` is called as the run
    is watched (each process's latest reading is kept, so one that exits keeps its last),
    and `total` sums latest minus start over the processes. Resolution: the polling
    period of `sample` for a process that exits, a clock tick (10 ms) otherwise."""

    started: dict[int, float] = field(default_factory=dict)  # pid -> CPU s at the start
    latest: dict[int, float] = field(default_factory=dict)  # pid -> CPU s at its latest reading
    unread: set[int] = field(default_factory=set)  # pids whose CPU could not be read at the start

    def start(self, pids: Iterable[int]) -> None:
        for pid in pids:
            cpu = process_cpu(pid)
            if cpu is None:
                self.unread.add(pid)
            else:
                self.started[pid] = self.latest[pid] = cpu

    def sample(self) -> None:
        for pid in self.started:
            cpu = process_cpu(pid)
            if cpu is not None:
                self.latest[pid] = cpu

    def total(self) -> float | None:
        """CPU s summed over the processes; None if one could not be read at the start."""
        if self.unread or not self.started:
            return None
        return sum(self.latest[pid] - self.started[pid] for pid in self.started)


# `pmeds-ros sweep`'s line with its runs' stepping CPU, as `bench sweep` reads it
STEPPING_CPU = re.compile(r"^stepping CPU: ([0-9.]+) s summed over the ([0-9]+) runs made$", re.MULTILINE)


def stepping_cpu_line(cpu: list[float | None]) -> str:
    """The line `pmeds-ros sweep` prints with the stepping CPU s of the runs it made (each
    `RunReport.stepping_cpu`), summed; STEPPING_CPU matches it where every run's is known."""
    unknown = cpu.count(None)
    if not cpu or unknown:
        return f"stepping CPU: not measured for {unknown} of the {len(cpu)} runs made"
    return f"stepping CPU: {sum(c for c in cpu if c is not None):.1f} s summed over the {len(cpu)} runs made"
