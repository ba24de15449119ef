"""The paper's claims on the car (Fu et al., Sec. 4.2-4.3, Figs 21-25) as one table of
data: what each says, its figure, the measuring points it is about (by role), the metric,
the kind of test and the paper's number. Both reports evaluate this table: the sweep's
comparison (`report.paper_comparison`, one realisation or the means) and the test against
the 95 % intervals over the track realisations (`intervals.interval_claims`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

from pmeds_ros.analysis.point_rows import body_centre, locations, shown_bogies
from pmeds_ros.physics.ride.metrics import PEAK_LIMIT, RMS_LIMIT
from pmeds_ros.physics.vehicles.vehicle import Part

Rows = Sequence[dict[str, Any]]
# which points, by role: the car body's centre; every car-body point; each, the first or the
# last of the bogies shown one by one (`point_rows.shown_bogies`: bogie1, bogie4, bogie8)
Points = Literal["body centre", "car body", "each bogie", "first bogie", "last bogie"]
# below: every value (every speed and point, damped) under `bound`; level: where the paper's
# value lies (no verdict of its own); rising / falling: over speed (`design`); designs: the
# damped design's value below the original's; loads: the value rises along `loads`
Test = Literal["below", "level", "rising", "falling", "designs", "loads"]


@dataclass(frozen=True)
class Claim:
    text: str  # the paper's statement; "{point}" is replaced by the point's name
    figure: str  # where the paper makes it
    points: Points
    metrics: tuple[str, ...]  # ride metric fields (physics.ride.metrics.METRIC_FIELDS); several only for "below"
    test: Test
    bounds: tuple[float, ...] = ()  # below: the bound of each metric, level: the paper's value; SI units
    unit: str = ""  # the bound's unit as shown
    scale: float = 1.0  # shown value per SI value (1e3: mm)
    design: str = "damped"  # the design a below / level / rising / falling test is on
    loads: tuple[str, ...] = ()  # loads: the order in which the value rises
    why: str = ""  # why the rig may differ where it does not hold (shown with the verdict)


EXCITATION = "excitation"  # `why`: the track excitation (its amplitude is fitted on the single unit)
CLAIMS: tuple[Claim, ...] = (
    Claim(
        "Fig. 21: damped car body W < 2.5 at every speed",
        "Fig. 21",
        "body centre",
        ("sperling_vertical",),
        "below",
        (2.5,),
        why=EXCITATION,
    ),
    Claim(
        "Fig. 21: damped car body RMS about 0.02 m/s^2",
        "Fig. 21",
        "body centre",
        ("rms_vertical_acceleration",),
        "level",
        (0.02,),
        "m/s^2",
        why=EXCITATION,
    ),
    Claim(
        "Fig. 21: the original's peak acceleration grows with speed",
        "Fig. 21",
        "body centre",
        ("peak_vertical_acceleration",),
        "rising",
        design="original",
    ),
    Claim(
        "Fig. 21: the damped car body rides better than the original (W)",
        "Fig. 21",
        "body centre",
        ("sperling_vertical",),
        "designs",
        why="the plates damp the units' own mode (about 28 Hz), which the soft secondary suspension keeps from "
        "the car body",
    ),
    Claim(
        "Fig. 22: the plates lower {point}'s RMS",
        "Fig. 22",
        "each bogie",
        ("rms_vertical_acceleration",),
        "designs",
    ),
    Claim(
        "Fig. 22: bogie RMS grows with speed ({point})",
        "Fig. 22",
        "last bogie",
        ("rms_vertical_acceleration",),
        "rising",
    ),
    Claim(
        "Fig. 23: bogie displacement < 2.5 mm ({point})",
        "Fig. 23",
        "first bogie",
        ("max_vertical_displacement",),
        "below",
        (0.0025,),
        "mm",
        1e3,
        why=EXCITATION,
    ),
    Claim(
        "Fig. 23: bogie displacement falls with speed ({point})",
        "Fig. 23",
        "first bogie",
        ("max_vertical_displacement",),
        "falling",
    ),
    Claim(
        "Fig. 24: more payload, lower car body W",
        "Fig. 24",
        "body centre",
        ("sperling_vertical",),
        "loads",
        loads=("overload", "rated", "empty"),
    ),
    Claim(
        "Fig. 25: less mass, lower bogie RMS",
        "Fig. 25",
        "first bogie",
        ("rms_vertical_acceleration",),
        "loads",
        loads=("empty", "rated", "overload"),
    ),
    Claim(
        f"Sec. 4.3: car-body peak < {PEAK_LIMIT}, RMS < {RMS_LIMIT} m/s^2 (every car-body point)",
        "Sec. 4.3",
        "car body",
        ("peak_vertical_acceleration", "rms_vertical_acceleration"),
        "below",
        (PEAK_LIMIT, RMS_LIMIT),
        "m/s^2",
    ),
)


def claim_points(claim: Claim, rows: Rows) -> list[list[str]]:
    """The point groups a claim is tested on, by role from the rows' role columns: one group
    per line of a report (each bogie: one line per bogie; every car-body point: one line)."""
    bogies = shown_bogies(rows)
    if claim.points == "body centre":
        return [[body_centre(rows)]]
    if claim.points == "car body":
        return [sorted(locations(rows, Part.CAR_BODY))]
    if not bogies:
        return []
    if claim.points == "each bogie":
        return [[b] for b in bogies]
    return [[bogies[0] if claim.points == "first bogie" else bogies[-1]]]


def claim_text(claim: Claim, points: Sequence[str]) -> str:
    """The claim's text for one point group (its "{point}" named)."""
    return claim.text.replace("{point}", points[0] if len(points) == 1 else "every point")
