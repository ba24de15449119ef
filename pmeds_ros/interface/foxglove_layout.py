"""The Foxglove layout of the rig (`config/foxglove_layout.json`), built with the layout
classes of Foxglove's own SDK: a 3-D panel of the markers (`topics.MARKERS`) that follows the `car` frame
(sent by `pmeds-ros view`), plots of the car-body accelerations, of the gaps and of W.

The same layout opens a live run (through `pmeds-ros view`) and a bag (its markers and
accelerations are recorded with `run --scene`). Plots use the header stamps, which are
simulated time, so live and recorded runs share a time axis.
"""

from __future__ import annotations

from pathlib import Path

import foxglove.layouts as fl

from pmeds_ros import resources
from pmeds_ros.config import load_scenario
from pmeds_ros.interface.scene import body_points
from pmeds_ros.interface.topics import FRAME, MAGNET_FORCES, MARKERS, NAMESPACE, RIDE_METRICS, accel_topic
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.simulation.block_step import build_vehicle

LAYOUT_FILE = resources.FOXGLOVE_LAYOUT
CAR_FRAME = "car"  # moves with the vehicle along x at the run's speed (`view` sends it)
# the shipped scenarios (resources.SCENARIOS) whose body points are plotted, the car's first
PLOTTED_SCENARIOS = ("vehicle", "single_unit", "unit_share")


def body_point_names() -> list[str]:
    """The car-body measuring points (by role) of the built-in scenarios' vehicles, each name
    once, in that order: the car's front, centre, rear, then the small rigs' body."""
    names: list[str] = []
    for name in PLOTTED_SCENARIOS:
        scenario, _ = load_scenario(name)
        vehicle = build_vehicle(scenario, load_tables(scenario.electromagnetics))
        names += [p for p in body_points(vehicle.measuring_points) if p not in names]
    return names


def _series(topic: str, field: str, label: str) -> fl.PlotSeries:
    return fl.PlotSeries(value=f"{topic}.{field}", label=label, timestamp_method="headerStamp")


def rig_layout() -> fl.Layout:
    """The layout: the scene on the left, three plots on the right."""
    scene = fl.ThreeDeePanel(
        title=f"rig (displacements exaggerated: parameter exaggeration of {NAMESPACE}/scene)",
        config=fl.ThreeDeeConfig(
            follow_tf=CAR_FRAME,
            fixed_frame=FRAME,
            follow_mode="follow-position",
            topics={MARKERS.path: fl.BaseRendererRosMarkerTopicSettings(visible=True)},
        ),
    )
    accelerations = fl.PlotPanel(
        title="car-body vertical acceleration (m/s^2)",
        config=fl.PlotConfig(
            paths=[_series(accel_topic(p).path, "accel.linear.z", p) for p in body_point_names()],
        ),
    )
    gaps = fl.PlotPanel(
        title="gap of the first units (m)",
        config=fl.PlotConfig(paths=[_series(MAGNET_FORCES.path, f"gap[{u}]", f"unit {u}") for u in range(3)]),
    )
    ride = fl.PlotPanel(
        title="Sperling W, vertical (so far)",
        config=fl.PlotConfig(
            paths=[_series(RIDE_METRICS.path, f"sperling_vertical[{i}]", f"point {i}") for i in range(3)]
        ),
    )
    plots = fl.SplitContainer(
        direction="column",
        items=[fl.SplitItem(content=accelerations), fl.SplitItem(content=gaps), fl.SplitItem(content=ride)],
    )
    return fl.Layout(
        content=fl.SplitContainer(
            direction="row",
            items=[fl.SplitItem(proportion=3, content=scene), fl.SplitItem(proportion=2, content=plots)],
        )
    )


def write_layout(path: Path = LAYOUT_FILE) -> Path:
    """Write the layout as Foxglove's JSON (import it with Layout > Import from file)."""
    path.write_text(rig_layout().to_json() + "\n")
    return path
