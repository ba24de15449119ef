"""How much longer a first run takes than the same run again (`pmeds-ros bench first-run`).

A first run is one whose force-table cache folder is empty (a fresh install or clone):
`pmeds-ros run` of a scenario in a process of its own with `$PMEDS_ROS_CACHE_DIR` an
empty temporary folder; the warm run is the same command again with that folder as the
first run left it. Each is timed from the start of its process to its exit (Python's
start-up and imports, the checks, the graph, the bag). The shipped scenarios' tables ship
with the package (`pmeds_ros/tables.py`), so a first run should build nothing: goal, the
first run at most `FIRST_OVER_WARM` times the warm one. A build that does happen (a model
without shipped tables, or shipped tables made stale by a change to the electromagnetics
code) is then measured on its own: `build_tables` of the scenario's model in a process of
its own, its peak resident set size (the kernel's high-water mark, `getrusage`) against
`BUILD_MEMORY` MB, and its wall time.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pmeds_ros.benchmarks.goals import Direction, Figure, Goal, Verdict, goal_lines

FIRST_OVER_WARM = 2.0  # first run (empty cache folder) / the same run warm, at most
BUILD_MEMORY = 500.0  # MB (10^6 bytes) peak resident set size of a force-table build, at most

GOALS = (
    Goal(
        label=f"first run (empty table cache) <= {FIRST_OVER_WARM:g} x the same run warm",
        figure="first_over_warm",
        bound=FIRST_OVER_WARM,
        direction=Direction.AT_MOST,
        ratio_of="first run / warm run",
        if_missing=Verdict.FAIL,
        value_format=".2f",
    ),
    Goal(
        label=f"a force-table build's peak memory <= {BUILD_MEMORY:g} MB",
        figure="build_memory",
        bound=BUILD_MEMORY,
        direction=Direction.AT_MOST,
        unit="MB",
        if_missing=Verdict.FAIL,
        value_format=".0f",
    ),
)

# builds the tables of a scenario's model (never from a file) and prints its peak RSS (VmHWM: ru_maxrss
# of a child carries its parent's peak) and wall time as JSON
_BUILD = """
import json, sys, time
from pmeds_ros.config import load_scenario
from pmeds_ros.interface.status import peak_rss
from pmeds_ros.physics.electromagnetics.force_tables import build_tables
model = load_scenario(sys.argv[1])[0].electromagnetics
started = time.perf_counter()
build_tables(model)
seconds = time.perf_counter() - started
print(json.dumps({"peak_bytes": peak_rss(), "seconds": seconds}))
"""


def timed_run(scenario: str, duration: float, bag_dir: Path, name: str, cache: Path) -> float:
    """Wall seconds of `pmeds-ros run` of `scenario` for `duration` simulated s, its force tables
    cached in `cache`; RuntimeError with its last output line if it fails."""
    command = [sys.executable, "-m", "pmeds_ros.cli", "run", scenario, f"run.duration={duration!r}", "--quiet"]
    env = {**os.environ, "PMEDS_ROS_CACHE_DIR": str(cache)}
    started = time.perf_counter()
    done = subprocess.run(
        [*command, "--bag-dir", str(bag_dir), "--name", name], capture_output=True, text=True, env=env, check=False
    )
    seconds = time.perf_counter() - started
    if done.returncode != 0:
        last = (done.stdout + done.stderr).strip().splitlines()[-1:] or ["no output"]
        raise RuntimeError(f"{name} run failed (exit {done.returncode}): {last[0]}")
    return seconds


def measured_build(scenario: str) -> tuple[float, float]:
    """(peak RSS in MB, wall s) of building `scenario`'s force tables in a fresh process."""
    done = subprocess.run([sys.executable, "-c", _BUILD, scenario], capture_output=True, text=True, check=True)
    figures = json.loads(done.stdout.strip().splitlines()[-1])
    return figures["peak_bytes"] / 1e6, figures["seconds"]


def figures(first: float, warm: float, build_mb: float, build_s: float) -> dict[str, Figure]:
    """The figures GOALS read."""
    return {
        "first_over_warm": Figure(first / warm, f"{first / warm:.2f}: {first:.1f} s / {warm:.1f} s"),
        "build_memory": Figure(build_mb, f"{build_mb:.0f} MB, built in {build_s:.0f} s"),
    }


def bench_first_run(scenario: str, duration: float, machine: str) -> int:
    """Print the first and the warm run's wall time, the build's peak memory, and the goals."""
    print(f"machine: {machine}")
    print(f"{scenario}, {duration:g} s simulated: a first run (empty force-table cache) and the same run warm")
    with tempfile.TemporaryDirectory(prefix="pmeds-bench-") as tmp:
        cache = Path(tmp) / "cache"
        cache.mkdir()
        first = timed_run(scenario, duration, Path(tmp), "first", cache)
        built = sorted(p.name for p in cache.glob("forces-*.npz"))
        source = f"built {', '.join(built)} into the empty cache" if built else "shipped tables, nothing built"
        print(f"  first run: {first:.1f} s ({source})")
        warm = timed_run(scenario, duration, Path(tmp), "warm", cache)
        print(f"  warm run:  {warm:.1f} s")
    build_mb, build_s = measured_build(scenario)
    print(f"  a build of the scenario's force tables on its own: {build_s:.0f} s, peak RSS {build_mb:.0f} MB")
    print("\n".join(goal_lines(GOALS, figures(first, warm, build_mb, build_s))))
    return 0
