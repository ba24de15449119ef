"""`pmeds-ros modes`: trim a scenario's vehicle, linearise it and print its natural
frequencies, damping ratios and mode shapes (what moves in each mode)."""

from __future__ import annotations

import argparse
import json

import numpy as np

from pmeds_ros.commands.argument_types import output_file, within
from pmeds_ros.commands.scenario_args import add_scenario_arguments, scenario_from_args
from pmeds_ros.physics.simulation.block_step import build_vehicle
from pmeds_ros.physics.vehicles.linear_model import linearise, modes
from pmeds_ros.tables import load_tables_shown

HELP = "trim and linearise a scenario's vehicle; print natural frequencies, damping ratios and mode shapes"
DESCRIPTION = (
    "Find the static trim (the levitation gaps at which the lift carries the static loads at the "
    "scenario's speed), linearise the vehicle there (suspension, guidance and the magnet forces' derivatives) and "
    "print its undamped natural frequencies with modal damping ratios and the DOFs that move in each mode."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    parser.add_argument(
        "--max-frequency",
        type=within(0.0, 1e6, above=True),
        default=40.0,
        help="list modes up to this frequency, Hz (default: %(default)s)",
    )
    parser.add_argument("--all", action="store_true", help="list repeated modes one by one (default: group them)")
    parser.add_argument(
        "--json", type=output_file, default=None, help="also write every mode (shapes too) to this JSON file"
    )


def execute(args: argparse.Namespace) -> int:
    choice = scenario_from_args(args)
    scenario = choice.scenario
    tables = load_tables_shown(scenario.electromagnetics)  # a first use's build: with its progress line
    vehicle = build_vehicle(scenario, tables)
    model = linearise(vehicle, tables, scenario.run.speed)
    found = modes(model)
    gaps = vehicle.trim_heights * 1e3
    print(
        f"{choice.path}: {vehicle.n_dof} DOF, {vehicle.n_units} magnet units, speed {scenario.run.speed:g} m/s; "
        f"trim gap {gaps.min():.3f}..{gaps.max():.3f} mm, lift {vehicle.trim_lift.min():.0f}.."
        f"{vehicle.trim_lift.max():.0f} N per unit, levitation stiffness {-model.lift_stiffness.mean() / 1e3:.1f} kN/m"
    )
    print(f"{'f Hz':>8} {'zeta':>6} {'count':>5}  dominant DOFs (kinetic energy)")
    i = 0
    while i < len(found) and found[i].frequency <= args.max_frequency:
        j = i + 1
        if not args.all:
            kind = _kind(found[i].dominant, vehicle.unit_names)
            while j < len(found) and abs(found[j].frequency - found[i].frequency) < 0.02 * found[i].frequency:
                if _kind(found[j].dominant, vehicle.unit_names) != kind:
                    break
                j += 1
        m = found[i]
        print(f"{m.frequency:8.3f} {m.damping_ratio:6.3f} {j - i:5d}  {', '.join(m.dominant)}")
        i = j
    if args.json is not None:
        data = [
            {
                "frequency_hz": m.frequency,
                "damping_ratio": m.damping_ratio,
                "dominant": list(m.dominant),
                "shape": dict(zip(vehicle.dof_names, np.round(m.shape, 12).tolist(), strict=True)),
            }
            for m in found
        ]
        args.json.write_text(json.dumps(data, indent=1))
        print(f"modes written to {args.json}")
    return 0


def _kind(dofs: tuple[str, ...], units: tuple[str, ...]) -> str:
    """The motion of a mode's first DOF with the body number left out, e.g. 'bogie_heave';
    'unit_<motion>' for a DOF of one of the vehicle's magnet `units` (e.g. b2_ml_heave)."""
    body, _, motion = dofs[0].rpartition("_")
    if body in units:
        return "unit_" + motion
    return "".join(c for c in body if not c.isdigit()) + "_" + motion
