"""Checks a run passes before its first node starts. Each failure is one ConfigError line
(exit status 2) and nothing is started or written: no bag, no run folder, no --bag-dir
(the orchestrator creates it once every check has passed).

What is checked: the run's name and bag folder, the ROS domain, the timeouts, that a
trim exists, a measured track profile's contents, the time step against the fastest
mode of the linearised vehicle, and the disk space the bag will take. (The nodes' memory
does not grow with the run: the metrics, the track and the analysis stream.)
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass
from pathlib import Path

from pmeds_ros.bag_writer import RESERVE_BYTES
from pmeds_ros.commands.argument_types import DOMAIN_IDS, existing_ancestor, folder_problem, name_problem
from pmeds_ros.config import ConfigError
from pmeds_ros.errors import shown
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.simulation.block_step import build_vehicle
from pmeds_ros.physics.track.irregularity import load_profile_csv
from pmeds_ros.physics.vehicles.linear_model import linearise, modes
from pmeds_ros.physics.vehicles.trim import TrimError
from pmeds_ros.physics.vehicles.vehicle import Vehicle

VALID_DOMAINS = (DOMAIN_IDS,)
STEPS_PER_PERIOD = 10  # the fastest mode's period must span at least this many time steps
DISK_SHARE = (
    0.9  # a run's bag (and the recorder's reserve for a full disk) may plan to use at most this share of the free disk
)
MESSAGE_OVERHEAD = 47  # bytes per message in an MCAP file besides its data: record header (31), index entry (16)
FIXED_BAG_BYTES = 32_000  # schemas, run_config (the scenario), the MCAP summary, metadata.yaml


@dataclass(frozen=True)
class RunPlace:
    """Where and how a run is to start (the orchestrator's options that can be wrong)."""

    bag_dir: Path
    name: str
    domain_id: int | None
    stall_timeout: float  # s
    ready_timeout: float  # s
    thin_state: int = 1  # one vehicle_state block in this many is recorded


def check_run(scenario: Scenario, tables: ForceTables, place: RunPlace) -> Vehicle:
    """The scenario's trimmed vehicle, checked; ConfigError (one line) for the first problem found."""
    check_place(place)
    try:
        vehicle = build_vehicle(scenario, tables)
    except TrimError as exc:
        raise ConfigError(f"vehicle: no static trim: {exc}") from None
    run, track = scenario.run, scenario.track
    if track.profile_csv is not None:
        try:
            load_profile_csv(track.profile_csv, run.speed * run.duration)
        except ValueError as exc:
            raise ConfigError(f"track.profile_csv: {exc}") from None
    fastest = max(modes(linearise(vehicle, tables, run.speed)), key=lambda m: m.frequency)
    if run.time_step * STEPS_PER_PERIOD > 1.0 / fastest.frequency:
        raise ConfigError(
            f"run.time_step: {run.time_step:g} s is more than 1/{STEPS_PER_PERIOD} of the period of the fastest "
            f"mode ({fastest.frequency:.1f} Hz, {', '.join(fastest.dominant)}); use at most "
            f"{1.0 / (STEPS_PER_PERIOD * fastest.frequency):.2g} s"
        )
    planned = bag_bytes(scenario, vehicle.n_dof, vehicle.n_units, place.thin_state) + RESERVE_BYTES
    free = shutil.disk_usage(existing_ancestor(place.bag_dir)).free
    if planned > DISK_SHARE * free:
        raise ConfigError(
            f"run.duration: {run.duration:g} s ({run.n_steps} steps) writes a bag of about {planned / 1e9:,.1f} GB, "
            f"more than {DISK_SHARE:.0%} of the {free / 1e9:,.1f} GB free in {place.bag_dir}; shorten the run, "
            "choose another --bag-dir or record fewer vehicle_state blocks (--thin-state N)"
        )
    return vehicle


def bag_bytes(scenario: Scenario, n_dof: int, n_units: int, thin_state: int = 1) -> float:
    """The bag's size (bytes) estimated message by message: each message's float64
    payload, its fixed part (CDR and std_msgs/Header, the step, the array lengths; measured
    on recorded bags) and MESSAGE_OVERHEAD in the MCAP file. Per block: /clock, the unit
    kinematics (5 values per unit), the magnet forces (11 per unit and the speed), the
    applied command (empty without a controller), the vehicle state (3 per DOF and a gap
    per unit for each of the block's steps; one block in `thin_state`); every 0.1 s of
    simulated time a track excitation message (4 values per unit for each of its steps and
    the one it shares with the next) and a run status; every report period the ride
    metrics; and FIXED_BAG_BYTES (schemas, run_config, summary, metadata.yaml). Within 3 %
    of the bags recorded by `pmeds-ros run` for the single unit (20 s: 3.05 MB) and the car
    (4 s: 19.4 MB)."""
    run = scenario.run
    blocks = run.n_steps // run.coupling_steps + 1
    tenths = math.ceil(run.duration / 0.1) + 2  # track_excitation and run_status messages
    # clock, kinematics, forces and the applied command (empty without a controller; one
    # holds 8 bytes per unit more, within the stated accuracy for the car)
    per_block = (8 * 5 * n_units + 76) + (8 * (11 * n_units + 1) + 124) + 12 + 40 + 4 * MESSAGE_OVERHEAD
    state = math.ceil(blocks / thin_state) * (8 * run.coupling_steps * (3 * n_dof + n_units) + 68 + MESSAGE_OVERHEAD)
    track = 8 * 4 * n_units * (run.n_steps + tenths) + tenths * (100 + 64 + 2 * MESSAGE_OVERHEAD)
    reports = math.ceil(run.duration / 5.0) + 1
    metrics = reports * (200 + 100 * n_units + MESSAGE_OVERHEAD)
    return float(blocks * per_block + state + track + metrics + FIXED_BAG_BYTES)


def check_place(place: RunPlace) -> None:
    """The run's name, bag folder, domain and timeouts."""
    problem = name_problem(place.name)
    if problem is not None:
        raise ConfigError(f"--name {shown(place.name)}: {problem}")
    problem = folder_problem(place.bag_dir)
    if problem is not None:
        raise ConfigError(f"--bag-dir {place.bag_dir}: {problem}")
    if place.domain_id is not None and not any(place.domain_id in r for r in VALID_DOMAINS):
        raise ConfigError(
            f"--domain-id {place.domain_id}: use a ROS 2 domain ID in 0-101 (215-232 allow only a few participants); "
            "0 is every ROS user's default, so a run picks 1-101 unless told"
        )
    for option, value in (("--stall-timeout", place.stall_timeout), ("--ready-timeout", place.ready_timeout)):
        if not (value > 0 and math.isfinite(value)):
            raise ConfigError(f"{option} {value:g}: must be > 0 s and finite")
