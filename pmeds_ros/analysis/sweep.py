"""The seed's parameter study as a sweep of graph runs: which runs, where their bags go,
running them in parallel worker processes, and collecting their final metrics."""

from __future__ import annotations

import fcntl
import itertools
import shutil
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Annotated, Any, ClassVar, Literal

from annotated_types import Gt, MinLen

from pmeds_ros.bagio import bag_complete, final_metrics
from pmeds_ros.config import apply_override, load_scenario, read_yaml, validate
from pmeds_ros.orchestrator import RunOptions, run_files
from pmeds_ros.orchestrator import run as run_graph

Design = Literal["damped", "undamped"]
Load = Literal["empty", "rated", "overload"]


@dataclass(frozen=True)
class SweepSpec:
    """A sweep over speed x load x design of one scenario (config/sweep.yaml)."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    scenario: str  # scenario YAML, relative to the sweep file
    speeds: Annotated[list[Annotated[float, Gt(0)]], MinLen(1)]  # m/s
    loads: Annotated[list[Load], MinLen(1)]
    designs: Annotated[list[Design], MinLen(1)]
    duration: Annotated[float, Gt(0)] = 10.0  # s of simulated time per run
    settle_time: float = 1.0  # s left out of the metrics
    seed: int = 1
    name: str = "sweep"


@dataclass(frozen=True)
class SweepRun:
    speed: float  # m/s
    load: str
    design: str
    scenario: Path
    overrides: tuple[str, ...]

    @property
    def name(self) -> str:
        return f"v{self.speed:05.1f}-{self.load}-{self.design}"


def load_sweep(path: Path, overrides: list[str] | None = None) -> tuple[SweepSpec, Path]:
    """(sweep, its scenario file) from a sweep YAML with KEY=VALUE overrides."""
    data = read_yaml(path)
    for override in overrides or []:
        apply_override(data, override, "command line")
    spec = validate(SweepSpec, data, str(path))
    scenario = (path.parent / spec.scenario).resolve()
    return spec, scenario


def sweep_runs(spec: SweepSpec, scenario: Path) -> list[SweepRun]:
    runs = []
    for speed, load, design in itertools.product(spec.speeds, spec.loads, spec.designs):
        overrides = (
            f"run.speed={speed!r}",
            f"vehicle.load={load}",
            f"vehicle.damped={'true' if design == 'damped' else 'false'}",
            f"run.duration={spec.duration!r}",
            f"run.settle_time={spec.settle_time!r}",
            f"run.seed={spec.seed}",
        )
        runs.append(SweepRun(speed, load, design, scenario, overrides))
    return runs


def lock_output(out: Path) -> IO[str]:
    """An exclusive lock on a sweep's output folder, held while the returned file is open,
    so that two sweeps never run (and delete each other's partial bags) in one folder."""
    out.mkdir(parents=True, exist_ok=True)
    handle = (out / ".sweep.lock").open("w")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        raise RuntimeError(f"another sweep is writing to {out}; wait for it or choose another --out") from None
    return handle


def run_one(run: SweepRun, bag_dir: Path) -> tuple[str, float]:
    """Run one combination through the graph (in a worker process); (name, wall s)."""
    scenario, resolved = load_scenario(run.scenario, list(run.overrides))
    partial = bag_dir / run.name
    for folder in (partial, run_files(partial)):
        if folder.exists():  # an earlier, unfinished attempt
            shutil.rmtree(folder)
    report = run_graph(scenario, resolved, RunOptions(bag_dir=bag_dir, name=run.name, quiet=True))
    return run.name, report.wall_time


def execute_sweep(
    runs: list[SweepRun], bag_dir: Path, workers: int, progress: Callable[[str, bool], None]
) -> tuple[int, int]:
    """Run every combination whose bag is not complete; (ran, skipped). `progress(name,
    ran)` is called as each finishes. A failed run raises with its name."""
    bag_dir.mkdir(parents=True, exist_ok=True)
    todo = [r for r in runs if not bag_complete(bag_dir / r.name)]
    for r in runs:
        if r not in todo:
            progress(r.name, False)
    if not todo:
        return 0, len(runs)
    with ProcessPoolExecutor(max_workers=max(1, workers)) as pool:
        futures = {pool.submit(run_one, r, bag_dir): r for r in todo}
        for future in as_completed(futures):
            r = futures[future]
            try:
                future.result()
            except Exception as exc:
                for f in futures:
                    f.cancel()
                raise RuntimeError(f"sweep run {r.name} failed: {exc}") from exc
            progress(r.name, True)
    return len(todo), len(runs) - len(todo)


def collect(runs: list[SweepRun], bag_dir: Path) -> list[dict[str, Any]]:
    """One row per run and measuring point with the run's final metrics."""
    rows: list[dict[str, Any]] = []
    for r in runs:
        for location, metrics in final_metrics(bag_dir / r.name).items():
            rows.append({"speed": r.speed, "load": r.load, "design": r.design, "location": location, **metrics})
    return rows
