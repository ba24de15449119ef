"""Rows of metrics per run and measuring point (the sweep's) carry the point's role in
columns, so that tables, figures and claims select points by what they are, not by their
names. The roles come from the vehicle built from the runs' scenario (`sweep.collect`)."""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import Any

from pmeds_ros.physics.vehicles.vehicle import Part, Place, PointRole, spread

Rows = Sequence[dict[str, Any]]
ROLE_COLUMNS = ("part", "place", "bogie")  # PointRole.part (str), .place ("" if none), .bogie (0 if none)


def role_columns(role: PointRole) -> dict[str, Any]:
    """The role columns of a row of a point with `role`."""
    return {"part": str(role.part), "place": role.place or "", "bogie": role.bogie or 0}


def locations(rows: Rows, part: Part, place: Place | None = None, bogies: Collection[int] | None = None) -> list[str]:
    """The locations of the rows' points on `part` (first seen first), optionally only at
    `place` or on the bogies numbered in `bogies`."""
    out: list[str] = []
    for r in rows:
        if r["part"] != str(part) or (place is not None and r["place"] != place):
            continue
        if bogies is not None and r["bogie"] not in bogies:
            continue
        if r["location"] not in out:
            out.append(r["location"])
    return out


def body_centre(rows: Rows) -> str:
    """The car body's centre point: the one the figures and claims take for the car body."""
    found = locations(rows, Part.CAR_BODY, "centre")
    return found[0] if found else ""


def body_rear(rows: Rows) -> str:
    """The car body's rear point (over the last bogie)."""
    found = locations(rows, Part.CAR_BODY, "rear")
    return found[0] if found else ""


def shown_bogies(rows: Rows) -> list[str]:
    """The bogies of `spread` (the car's bogie1, bogie4, bogie8), front first."""
    numbers = [int(r["bogie"]) for r in rows if r["part"] == str(Part.BOGIE) and int(r["bogie"]) > 0]
    return sorted(locations(rows, Part.BOGIE, bogies=spread(numbers)), key=lambda n: _bogie_of(rows, n))


def first_unit(rows: Rows) -> str:
    """The vehicle's first magnet unit (the car's b1_fl: front left on bogie 1); "" if none."""
    found = locations(rows, Part.MAGNET_UNIT)
    return found[0] if found else ""


def _bogie_of(rows: Rows, location: str) -> int:
    return next(int(r["bogie"]) for r in rows if r["location"] == location)
