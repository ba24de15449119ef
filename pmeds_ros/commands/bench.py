"""`pmeds-ros bench`: measured speed figures, printed (benchmarks, not timed tests)."""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import signal
import subprocess
import sys
import tempfile
import time
import timeit
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

from pmeds_ros.bagio import read_messages
from pmeds_ros.benchmarks import attach, endurance, first_run, long_runs, sweep, teardown
from pmeds_ros.benchmarks.goals import Direction, Figure, Goal, goal_lines
from pmeds_ros.commands.argument_types import positive_seconds
from pmeds_ros.config import (
    CONFIG_DIR,
    DEFAULT_ELECTROMAGNETICS,
    DEFAULT_SCENARIO,
    load_electromagnetics,
    load_scenario,
)
from pmeds_ros.interface.nodes import BY_NAME
from pmeds_ros.interface.topics import RUN_CONFIG, RUN_STATUS
from pmeds_ros.nodes.context import default_track_blocks
from pmeds_ros.nodes.runtime import SPIN_ENV, SPINNERS
from pmeds_ros.orchestrator import RunOptions, domain_lock, lower_priority, node_environment
from pmeds_ros.orchestrator import run as run_graph
from pmeds_ros.physics.electromagnetics.end_damping import end_damping_force
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables
from pmeds_ros.physics.electromagnetics.levitation import track_forces
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.simulation.block_step import Rig
from pmeds_ros.physics.simulation.monolithic import prepare, simulate_metrics
from pmeds_ros.physics.track.irregularity import ExcitationSource

HELP = "benchmark the force tables, the node graph, the full car, long runs or the teardown and print the figures"
DESCRIPTION = (
    "Print measured speed figures. `forces`: time per call of the tabulated forces for 48 units, "
    "against the direct Fourier model, with the table's error. `graph`: the single-unit rig's graph against a "
    "bare ping-pong chain. `car`: real-time factors of the full car, monolithic and through the graph. "
    "`long`: the full car through the graph at growing simulated durations (--durations): for each run the peak "
    "resident memory (RSS) of every process (each node's, reported by the node itself as it exits from the kernel's "
    "high-water mark, so a true peak and not a sample; 'not reported' if a node exited without reporting it; and "
    "this process's, the orchestrator's), the wall time per simulated second while stepping (the dynamics' own "
    "real-time factor) and in total (checks, start-up, stepping, closing the bag), and the bag's size per simulated "
    "second; then the goals as ratios measured in this one invocation, each PASS or FAIL (n/a with one duration): "
    + "; ".join(g.label.format_map(g.placeholders) for g in long_runs.GOALS)
    + ". The peak RSS compares the first two durations (600 s against 60 s by default); the wall time is that while "
    "stepping. "
    "Exit status 0 whatever the goals say, 1 if a run failed, 2 if a run was refused because its bag would not fit "
    "on the disk (checked before each run, from the previous run's MB per simulated second). MB = 10^6 bytes. "
    "`endurance`: runs of any length, monolithic (which gives the graph's numbers): every sweep case and both default "
    "scenarios for --duration s; exit status 1 if any run was ended by a gap event (touchdown, lift-off). "
    "`teardown`: --runs runs of the full car at real time whose orchestrator is SIGKILLed while stepping; the seconds "
    f"each node took to exit after it; goal: every node gone within {teardown.TEARDOWN_LIMIT:g} s. "
    "`sweep`: the sweep (config/sweep.yaml) of this tree against that of --baseline (a git worktree run with "
    "this interpreter), back to back, and against the CPU its cases spend stepping; goals: "
    + "; ".join(g.label.format_map(g.placeholders) for g in sweep.GOALS)
    + ". `attach`: how soon `run --attach` starts stepping on a `pmeds-ros serve`, and a cold `run` (each from "
    "its command's start, read at real time from its first progress line). "
    "Each benchmark ends with its goals, each PASS, FAIL or n/a."
)

# the goals of `forces`, `car` and `graph` (those of `long` and `endurance` are beside them,
# in pmeds_ros/benchmarks/): figures computed by forces_figures, car_figures, graph_figures
FORCES_UNITS = 48  # magnet units per call the force-table goal is for (the default --units)
TABLE_CALL = 30.0  # us per call for FORCES_UNITS units at one forward speed, at most
MONOLITHIC_CAR = 100.0  # real-time factor of the monolithic car, at least
GRAPH_OVER_MONOLITHIC = 0.5  # graph with recording / monolithic runner, in the same run, at least
GRAPH_OVER_BARE = 0.80  # graph / bare chain of the same processes and messages, at least
BLOCKS_OVER_PER_STEP = 10.0  # single unit through the graph: in blocks / an exchange every step, at least
GRAPH_MODES = ("blocks", "per step")  # `bench graph`: exchanges in blocks (the default), every step

FORCES_GOALS = (
    Goal(
        label=f"table call for {FORCES_UNITS} units at one forward speed <= {TABLE_CALL:g} us",
        figure="table_call_one_speed",
        bound=TABLE_CALL,
        direction=Direction.AT_MOST,
        unit="us per call",
        value_format=".1f",
    ),
)
CAR_GOALS = (
    Goal(
        label=f"monolithic real-time factor >= {MONOLITHIC_CAR:g}",
        figure="monolithic_real_time_factor",
        bound=MONOLITHIC_CAR,
        direction=Direction.AT_LEAST,
        unit="x real time",
        value_format=".1f",
    ),
    Goal(
        label=f"graph / bare chain >= {GRAPH_OVER_BARE:.2f}",
        figure="graph_over_bare_chain",
        bound=GRAPH_OVER_BARE,
        direction=Direction.AT_LEAST,
        ratio_of="median over the runs of the graph's real-time factor / the bare chain's beside it",
        value_format=".3f",
    ),
    Goal(
        label=f"graph with recording / monolithic >= {GRAPH_OVER_MONOLITHIC:g}",
        figure="graph_over_monolithic",
        bound=GRAPH_OVER_MONOLITHIC,
        direction=Direction.AT_LEAST,
        ratio_of="median over the runs of the graph's real-time factor while stepping / the monolithic runner's "
        "beside it",
        value_format=".3f",
    ),
)
GRAPH_GOALS = (
    *(
        Goal(
            label=f"{mode}: graph / bare chain >= {GRAPH_OVER_BARE:.2f}",
            figure=f"graph_over_bare_chain_{mode.replace(' ', '_')}",
            bound=GRAPH_OVER_BARE,
            direction=Direction.AT_LEAST,
            ratio_of="median over the runs of the graph's real-time factor / the bare chain's beside it",
            value_format=".2f",
        )
        for mode in GRAPH_MODES
    ),
    Goal(
        label=f"blocks / per step through the graph >= {BLOCKS_OVER_PER_STEP:g}",
        figure="blocks_over_per_step",
        bound=BLOCKS_OVER_PER_STEP,
        direction=Direction.AT_LEAST,
        ratio_of="median over the runs of the graph's real-time factor in blocks / with an exchange every step",
        value_format=".1f",
    ),
    Goal(
        label=f"blocks: graph with recording / monolithic >= {GRAPH_OVER_MONOLITHIC:g}",
        figure="blocks_over_monolithic",
        bound=GRAPH_OVER_MONOLITHIC,
        direction=Direction.AT_LEAST,
        ratio_of="median over the runs of the graph's real-time factor in blocks while stepping / the monolithic "
        "runner's beside it",
        value_format=".3f",
    ),
)


def forces_figures(units: int, table_call: float) -> dict[str, Figure]:
    """The figure FORCES_GOALS read: us per table call for `units` units at one speed."""
    if units != FORCES_UNITS:
        return {"table_call_one_speed": Figure(None, f"the goal is for {FORCES_UNITS} units; measured for {units}")}
    return {"table_call_one_speed": Figure(table_call * 1e6)}


def car_figures(mono: Sequence[float], graph: Sequence[float], bare: Sequence[float]) -> dict[str, Figure]:
    """The figures CAR_GOALS read, from each run's real-time factors (a run: monolithic,
    graph and bare chain, in this order)."""
    return {
        "monolithic_real_time_factor": Figure(float(np.median(mono))),
        "graph_over_bare_chain": Figure(float(np.median(np.array(graph) / np.array(bare)))),
        "graph_over_monolithic": Figure(float(np.median(np.array(graph) / np.array(mono)))),
    }


def graph_figures(
    graph: Mapping[str, Sequence[float]], bare: Mapping[str, Sequence[float]], mono: Sequence[float] = ()
) -> dict[str, Figure]:
    """The figures GRAPH_GOALS read, from each run's real-time factors per mode (GRAPH_MODES)
    and the monolithic runner's of the single unit (one per run; none: not measured)."""
    found = {
        f"graph_over_bare_chain_{mode.replace(' ', '_')}": Figure(
            float(np.median(np.array(graph[mode]) / np.array(bare[mode])))
        )
        for mode in GRAPH_MODES
    }
    found["blocks_over_per_step"] = Figure(float(np.median(np.array(graph["blocks"]) / np.array(graph["per step"]))))
    if len(mono):
        found["blocks_over_monolithic"] = Figure(float(np.median(np.array(graph["blocks"]) / np.array(mono))))
    return found


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "what",
        nargs="?",
        default="forces",
        choices=["forces", "graph", "car", "long", "endurance", "teardown", "sweep", "attach", "first-run"],
        help="forces: the force tables; graph: the node graph on the single-unit rig against a bare "
        "4-process ping-pong chain with the same messages, in the same run; car: the full car at 1 kHz "
        "physics and 110 m/s, monolithic runner and node graph with recording; long: the full car through "
        "the graph at each of --durations, memory, time and bag size per simulated second; endurance: the default "
        "scenarios at 50, 80 and 110 m/s and every case of --sweep, monolithic, for --duration s each (default 600), "
        "each finished or ended by the gap event it names, with its gap extremes; teardown: the seconds each node "
        "takes to exit after its orchestrator is SIGKILLed; sweep: the sweep against --baseline's and its stepping "
        "CPU; attach: how soon an attached and a cold run step; first-run: the single-unit rig with an empty "
        "force-table cache against the same run warm, and a table build's peak memory "
        "(`pmeds_ros/benchmarks/first_run.py`) "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        help="graph, car: simulated s per run (default 5); endurance: simulated s per run (default 600)",
    )
    parser.add_argument(
        "--sweep",
        type=Path,
        default=CONFIG_DIR / "sweep.yaml",
        help="endurance: the sweep whose cases run (default: %(default)s)",
    )
    parser.add_argument(
        "--runs",
        type=int,
        default=2,
        help="graph, car: (pairs of) runs; teardown: runs; attach: measured attached runs (default: %(default)s)",
    )
    parser.add_argument(
        "--durations",
        type=positive_seconds,
        nargs="+",
        default=list(long_runs.DEFAULT_DURATIONS),
        metavar="S",
        help="long: simulated s of each run, run shortest first; the memory goal compares the first two "
        "(default: 60 600 3600; a 3600 s car run writes a bag of about 17 GB)",
    )
    parser.add_argument(
        "--keep",
        type=Path,
        default=None,
        metavar="DIR",
        help="long: keep the bags (and their .run folders with the node logs) in DIR as long-<S>s; by default each "
        "goes to a temporary folder and is deleted once measured. Before each run the free space there is checked "
        "against the bag size the previous run's MB per simulated second predicts (+20 %% and 1 GB to spare); "
        "a run that would not fit is refused",
    )
    parser.add_argument(
        "--executors",
        nargs="+",
        choices=SPINNERS,
        default=[SPINNERS[0]],
        metavar="E",
        help="graph, car: what spins every node process, rig and bare chain alike, each measured in turn within "
        "every run: fastloop (the rig's own loop on a dedicated wait set), single (rclpy's SingleThreadedExecutor), "
        "events (rclpy's C++ EventsExecutor); the goals read the first (default: %(default)s)",
    )
    parser.add_argument("--config", type=Path, default=DEFAULT_ELECTROMAGNETICS, help="electromagnetics YAML")
    parser.add_argument(
        "--units", type=int, default=FORCES_UNITS, help="forces: magnet units per call (default: %(default)s)"
    )
    parser.add_argument(
        "--repeat", type=int, default=7, help="timing repeats; the minimum is reported (default: %(default)s)"
    )
    sweep.add_sweep_arguments(parser)


def machine() -> str:
    return (
        f"{platform.node()} {platform.machine()} {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {np.__version__}"
    )


def execute(args: argparse.Namespace) -> int:
    if args.what == "teardown":
        return teardown.bench_teardown("vehicle", args.runs, machine())
    if args.what == "sweep":
        return sweep.bench_sweep(args.baseline, args.cases, args.workers, machine())
    if args.what == "attach":
        return attach.bench_attach(args.runs, machine())
    if args.what == "first-run":
        return first_run.bench_first_run("single_unit", args.duration or 5.0, machine())
    if args.what == "endurance":
        return endurance.bench_endurance(args.duration or 600.0, args.sweep, machine())
    if args.duration is None:
        args.duration = 5.0
    if args.what == "long":
        return long_runs.bench_long(args.durations, args.keep, machine())
    if args.what == "car":
        return bench_car(args)
    return bench_graph(args) if args.what == "graph" else bench_forces(args)


@contextlib.contextmanager
def spinning_with(executor: str) -> Iterator[None]:
    """Node processes started in the block (the rig's, the bare chain's) spin with
    `executor` (one of runtime.SPINNERS, through the environment: `runtime.make_loop`)."""
    before = os.environ.get(SPIN_ENV)
    os.environ[SPIN_ENV] = executor
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(SPIN_ENV, None)
        else:
            os.environ[SPIN_ENV] = before


def executor_lines(graph: Mapping[str, Sequence[float]], bare: Mapping[str, Sequence[float]]) -> list[str]:
    """Medians per executor of the graph's and the bare chain's real-time factors (each
    executor's runs beside the others'), and each executor's over the first's, run by run."""
    names = list(graph)
    if len(names) < 2:
        return []
    first = names[0]
    lines = ["executors, medians of the runs (ratios: run by run, over " + first + "):"]
    for name in names:
        g, b = np.array(graph[name]), np.array(bare[name])
        line = f"  {name:8s}: graph {float(np.median(g)):7.3f}, bare chain {float(np.median(b)):7.3f}"
        line += f", graph / bare chain {float(np.median(g / b)):.2f}"
        if name != first:
            line += (
                f"; over {first}: graph {float(np.median(g / np.array(graph[first]))):.2f}, "
                f"bare chain {float(np.median(b / np.array(bare[first]))):.2f}"
            )
        lines.append(line)
    return lines


def bench_car(args: argparse.Namespace) -> int:
    """Real-time factors of the full car: monolithic (set-up and stepping apart), the node
    graph with recording, and the bare chain of the same processes and messages per block
    (the transport's limit), alternating in one run so that all see the same load."""
    overrides = [f"run.duration={args.duration}", "run.speed=110", f"run.settle_time={min(1.0, args.duration / 2)}"]
    scenario, resolved = load_scenario(CONFIG_DIR / "vehicle.yaml", overrides)
    run_ = scenario.run
    tables = load_tables(scenario.electromagnetics)
    print(f"machine: {machine()}")
    print(
        f"full car (config/vehicle.yaml), {run_.duration:g} s at {run_.speed:g} m/s, {run_.n_steps} steps of "
        f"{run_.time_step * 1e3:g} ms, forces exchanged every {run_.coupling_steps} steps"
    )
    mono: list[float] = []
    graphs: dict[str, list[float]] = {e: [] for e in args.executors}
    bares: dict[str, list[float]] = {e: [] for e in args.executors}
    with tempfile.TemporaryDirectory(prefix="pmeds-bench-") as tmp:
        for i in range(args.runs):
            prepared, setup, stepping = monolithic_timing(scenario, tables)
            mono.append(run_.duration / stepping)
            print(
                f"  monolithic: set-up {setup:.2f} s, stepping {stepping:.2f} s -> real-time factor {mono[-1]:.1f} "
                f"(with set-up {run_.duration / (setup + stepping):.1f})"
            )
            for executor in args.executors:
                with spinning_with(executor):
                    options = RunOptions(bag_dir=Path(tmp), name=f"car-{i}-{executor}", quiet=True)
                    report = run_graph(scenario, resolved, options)
                    steps_per_s, n_dof = graph_steps_per_second(report.bag)
                    graphs[executor].append(steps_per_s * run_.time_step)
                    vehicle = prepared[0].vehicle
                    bares[executor].append(bare_chain_for(scenario, n_dof, vehicle.n_units) * run_.time_step)
                print(
                    f"    {executor:8s}: graph {graphs[executor][-1]:.2f} while stepping ({report.wall_time:.1f} s "
                    f"wall with start-up);  bare chain: {bares[executor][-1]:.2f}"
                )
    graph, bare = graphs[args.executors[0]], bares[args.executors[0]]
    lines = executor_lines(graphs, bares)
    if lines:
        print("\n".join(lines))
        for executor in args.executors:
            ratio = float(np.median(np.array(graphs[executor]) / np.array(mono)))
            print(f"  {executor:8s}: graph / monolithic {ratio:.3f}")
        print(f"the lines below: {args.executors[0]}")
    m, g, b = (float(np.median(x)) for x in (mono, graph, bare))
    print(f"median of {args.runs}, real-time factors: monolithic {m:.1f}, graph {g:.2f}, bare chain {b:.2f}")
    print(f"graph / bare chain: {float(np.median(np.array(graph) / np.array(bare))):.3f}")
    print(f"graph / monolithic: {float(np.median(np.array(graph) / np.array(mono))):.3f}")
    print("\n".join(goal_lines(CAR_GOALS, car_figures(mono, graph, bare))))
    return 0


def monolithic_timing(scenario: Scenario, tables: ForceTables) -> tuple[tuple[Rig, ExcitationSource], float, float]:
    """(what `prepare` made, its set-up s, stepping s) of one monolithic run of `scenario`."""
    started = time.perf_counter()
    prepared = prepare(scenario, tables)
    setup = time.perf_counter() - started
    started = time.perf_counter()
    simulate_metrics(scenario, tables, prepared=prepared)
    return prepared, setup, time.perf_counter() - started


def bare_chain_for(scenario: Scenario, n_dof: int, n_units: int) -> float:
    """Steps per second of the bare chain with the scenario's message sizes and blocks."""
    run_ = scenario.run
    span = default_track_blocks(run_.coupling_steps, run_.time_step) * run_.coupling_steps
    return bare_chain(run_.n_steps, n_dof, n_units, span, run_.coupling_steps)


def bench_forces(args: argparse.Namespace) -> int:
    model = load_electromagnetics(args.config)
    tables = load_tables(model)
    rng = np.random.default_rng(0)
    n = args.units
    gaps = rng.uniform(0.006, 0.030, n)
    speed = 80.0
    relative = rng.normal(0.0, 0.3, n)
    speeds = np.full(n, speed)
    number = 2000

    def best(stmt: object) -> float:
        return min(timeit.repeat(stmt, number=number, repeat=args.repeat)) / number  # type: ignore[arg-type]

    t_fast = best(lambda: tables.evaluate(gaps, speed, relative))
    t_general = best(lambda: tables.evaluate(gaps, speeds, relative))
    t_ref = best(lambda: np.sin(gaps))
    plate = model.track.plate()
    k = 3
    t_model = min(timeit.repeat(lambda: track_forces(model.array, plate, gaps[0], speed), number=k, repeat=3)) / k
    forces = tables.evaluate(gaps, speed, relative)
    err_lift = max(abs(forces.lift[i] / track_forces(model.array, plate, gaps[i], speed).lift - 1.0) for i in range(4))
    err_damp = 0.0
    if model.damping_plates is not None:
        err_damp = max(
            abs(forces.damping[i] / end_damping_force(model.array, model.damping_plates, relative[i]) - 1.0)
            for i in range(4)
        )
    print(f"machine: {machine()}")
    print(f"force tables, {n} units per call (min of {args.repeat} x {number} calls):")
    print(f"  one forward speed for all units : {t_fast * 1e6:8.1f} us per call")
    print(f"  a speed per unit                : {t_general * 1e6:8.1f} us per call")
    print(f"  reference np.sin on {n} floats   : {t_ref * 1e6:8.2f} us  -> table call = {t_fast / t_ref:.0f} x np.sin")
    print(
        f"  direct Fourier model, one unit  : {t_model * 1e3:8.1f} ms"
        f"  -> table is {t_model * n / t_fast:,.0f} x faster for {n} units"
    )
    print(f"  table error against the model (4 units): lift {err_lift:.1e}, damping {err_damp:.1e} (relative)")
    print("\n".join(goal_lines(FORCES_GOALS, forces_figures(n, t_fast))))
    return 0


def bare_chain(n_steps: int, n_dof: int, n_units: int, span: int, block: int) -> float:
    """Steps per second of the bare chain (`benchmarks.bare_chain`), in a ROS domain of its own."""
    with domain_lock(None) as domain:
        env = node_environment(domain, "LOCALHOST")
        procs = {
            role: subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "pmeds_ros.benchmarks.bare_chain",
                    role,
                    *(str(a) for a in (n_steps, n_dof, n_units, span, block)),
                ],
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
                env=env,
                start_new_session=True,
            )
            for role in ("sink", "metrics", "track", "forces", "dynamics")
        }
        for role, p in procs.items():  # the same priorities as the rig's nodes
            lower_priority(p.pid, BY_NAME["recorder" if role == "sink" else role].niceness)
        try:
            out, _ = procs["dynamics"].communicate(timeout=600)
        finally:
            for p in procs.values():
                if p.poll() is None:
                    p.send_signal(signal.SIGINT)
            for p in procs.values():
                try:
                    p.wait(5)
                except subprocess.TimeoutExpired:
                    p.kill()
    for line in out.splitlines():
        if line.startswith("BENCH_RESULT"):
            return float(line.split()[1])
    raise RuntimeError("the bare chain did not report")


def graph_steps_per_second(bag: Path) -> tuple[float, int]:
    """(steps per second, number of coordinates) of a recorded run, from its last
    RunStatus (stepping only; start-up excluded) and its RunConfig."""
    last = None
    for _, _, msg in read_messages(bag, [RUN_STATUS.path]):
        last = msg
    config = next(m for _, _, m in read_messages(bag, [RUN_CONFIG.path]))
    if last is None:
        raise RuntimeError(f"{bag}: no run status recorded")
    return float(last.real_time_factor) / float(config.time_step), len(config.dof_names)


def bench_graph(args: argparse.Namespace) -> int:
    """The single-unit rig through the graph in blocks (the default) and with an exchange
    every step (for 1 kHz controllers), each against the bare chain of its own messages,
    alternating in one run."""
    print(f"machine: {machine()}")
    base, _ = load_scenario(DEFAULT_SCENARIO, [f"run.duration={args.duration}"])
    modes = dict(zip(GRAPH_MODES, (base.run.coupling_steps, 1), strict=True))
    h = base.run.time_step
    print(
        f"single-unit rig, {base.run.n_steps} steps of {h * 1e3:g} ms with recording, exchanges every "
        f"{modes['blocks']} steps (default) and every step; bare chain: the same processes and messages, "
        "no physics, no bag"
    )
    graphs = {e: {m: list[float]() for m in modes} for e in args.executors}
    bares = {e: {m: list[float]() for m in modes} for e in args.executors}
    mono: list[float] = []
    with tempfile.TemporaryDirectory(prefix="pmeds-bench-") as tmp:
        for i in range(args.runs):
            mono.append(single_unit_monolithic(base))
            for mode, coupling in modes.items():
                overrides = [f"run.duration={args.duration}", f"run.coupling_steps={coupling}"]
                scenario, resolved = load_scenario(DEFAULT_SCENARIO, overrides)
                for executor in args.executors:
                    with spinning_with(executor):
                        name = f"bench-{i}-{coupling}-{executor}"
                        report = run_graph(scenario, resolved, RunOptions(bag_dir=Path(tmp), name=name, quiet=True))
                        steps, n_dof = graph_steps_per_second(report.bag)
                        graph_, bare_ = graphs[executor][mode], bares[executor][mode]
                        graph_.append(steps * h)
                        bare_.append(bare_chain_for(scenario, n_dof, 1) * h)
                    print(
                        f"  {mode:8s} {executor:8s}: graph real-time factor {graph_[-1]:7.3f}   bare chain "
                        f"{bare_[-1]:7.3f}   ratio {graph_[-1] / bare_[-1]:.2f}"
                    )
    for mode in modes if len(args.executors) > 1 else ():
        print(
            f"{mode}: "
            + "\n".join(
                executor_lines(
                    {e: graphs[e][mode] for e in args.executors}, {e: bares[e][mode] for e in args.executors}
                )
            )
        )
    graph, bare = graphs[args.executors[0]], bares[args.executors[0]]
    if len(args.executors) > 1:
        print(f"the lines below: {args.executors[0]}")
    g = {m: np.array(v) for m, v in graph.items()}
    r = {m: np.array(graph[m]) / np.array(bare[m]) for m in modes}
    print(f"medians of {args.runs}:")
    for mode in modes:
        print(
            f"  {mode:8s}: graph {float(np.median(g[mode])):.3f}x real time, graph / bare chain "
            f"{float(np.median(r[mode])):.2f}"
        )
    speedup = float(np.median(g["blocks"] / g["per step"]))
    print(f"blocks / per step through the graph: {speedup:.1f}x")
    print(
        f"monolithic {float(np.median(mono)):.1f}x real time; blocks through the graph / monolithic: "
        f"{float(np.median(g['blocks'] / np.array(mono))):.3f}"
    )
    print("\n".join(goal_lines(GRAPH_GOALS, graph_figures(graph, bare, mono))))
    return 0


def single_unit_monolithic(scenario: Scenario) -> float:
    """Real-time factor while stepping of the monolithic runner on `scenario` (the single
    unit of `bench graph`, exchanging in blocks as the graph's default does); printed."""
    _, setup, stepping = monolithic_timing(scenario, load_tables(scenario.electromagnetics))
    factor = scenario.run.duration / stepping
    print(f"  monolithic: set-up {setup:.2f} s, stepping {stepping:.2f} s -> real-time factor {factor:.1f}")
    return factor
