"""The DDS participant lease of a run's nodes, made to outlast the run's stall timeout.

Every participant announces itself every few seconds (Fast DDS: 3 s) and the others drop
it, with its readers, writers and every sample in flight to it, when they have not heard
from it for its lease (Fast DDS's default: 20 s). A node paused for longer (SIGSTOP, a
debugger, a machine that swaps) was dropped so, and the volatile samples it had not yet
acknowledged were gone for good: the run stood still until the stall timeout ended it,
though the pause was shorter. So each run gives its nodes a Fast DDS XML profile whose
default participant profile sets the lease to the stall timeout plus a margin, never less
than Fast DDS's default: a node paused for less than the stall timeout is still there
when it resumes, and the run goes on losing nothing.

A longer lease also means that a participant that crashed stays "alive" in the others'
eyes for that long; the orchestrator does not rely on that: it watches its node processes
itself and fails the run at a node's exit (`watch.running`), and the run's domain stays
locked until its last node has exited (`orchestrator.domain_lease`), so no later run in
that domain meets the ghost. Only a tool of the user's that stays in the domain from one
run to the next (`ros2 topic list`, RViz) may list a crashed run's topics for up to the
lease.

A Fast DDS profile of the user's own (FASTRTPS_DEFAULT_PROFILES_FILE, the Fast DDS 3 name
FASTDDS_DEFAULT_PROFILES_FILE, or DEFAULT_FASTRTPS_PROFILES.xml in the current folder,
which Fast DDS reads too) is left as it is: merging XML profiles could silently change what
the user set, so the run uses theirs and says what that means for pauses (`DdsProfile.note`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"  # the profile file Fast DDS 2.x (ROS 2 Jazzy's) reads
USER_PROFILE_ENVS = (PROFILE_ENV, "FASTDDS_DEFAULT_PROFILES_FILE")
CWD_PROFILE = "DEFAULT_FASTRTPS_PROFILES.xml"  # read from the current folder unless SKIP_DEFAULT_XML_FILE=1
PROFILE_FILE = "fastdds_profile.xml"  # in the run's folder
FAST_DDS_LEASE = 20.0  # s, Fast DDS's default participant lease
# s added to the stall timeout: the paused participant's last announcement may be up to an
# announcement period (3 s) older than the pause, and after SIGCONT it needs a moment to
# announce itself again
LEASE_MARGIN = 10.0
_MAX_SECONDS = 2**31 - 1  # a Fast DDS Duration_t's seconds are an int32


def participant_lease(stall_timeout: float) -> float:
    """The participant lease in s for a run with `stall_timeout` s (> 0, may be inf)."""
    return max(FAST_DDS_LEASE, stall_timeout + LEASE_MARGIN)


# ns between a reliable writer's heartbeats (Fast DDS's default: 3 s). A reader acknowledges
# what it has on a heartbeat, so a writer waiting for every acknowledgement (the dynamics
# as a run ends, before it cleans its case up) waited up to 3 s for the next one: measured,
# 2.2-2.5 s at the end of every run; and a paused reader's missed samples come again on it
HEARTBEAT_NS = 100_000_000


def profile_xml(lease: float) -> str:
    """A Fast DDS XML profile file whose default participant profile has a lease of
    `lease` s (whole seconds, rounded up) and whose default writer profile a heartbeat
    period of HEARTBEAT_NS; Fast DDS's defaults otherwise."""
    seconds = min(_MAX_SECONDS, math.ceil(lease)) if math.isfinite(lease) else _MAX_SECONDS
    return (
        '<?xml version="1.0" encoding="UTF-8" ?>\n'
        "<!-- written by pmeds-ros: the participant lease outlasts the run's stall timeout "
        "(pmeds_ros/dds_profile.py) -->\n"
        '<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">\n'
        '  <participant profile_name="pmeds_ros_node" is_default_profile="true">\n'
        "    <rtps><builtin><discovery_config>\n"
        f"      <leaseDuration><sec>{seconds}</sec><nanosec>0</nanosec></leaseDuration>\n"
        "    </discovery_config></builtin></rtps>\n"
        "  </participant>\n"
        '  <data_writer profile_name="pmeds_ros_writer" is_default_profile="true">\n'
        f"    <times><heartbeatPeriod><sec>0</sec><nanosec>{HEARTBEAT_NS}</nanosec></heartbeatPeriod></times>\n"
        "  </data_writer>\n"
        "</profiles>\n"
    )


@dataclass(frozen=True)
class DdsProfile:
    """What a run adds to its nodes' environment (`env`), and a line for the user when
    their own profile rules the lease (`note`, else None)."""

    env: dict[str, str] = field(default_factory=dict)
    note: str | None = None


def user_profile(environ: Mapping[str, str], cwd: Path) -> str | None:
    """The user's own Fast DDS profile as they gave it (a variable's setting, or the file
    Fast DDS reads from the current folder), or None."""
    for name in USER_PROFILE_ENVS:
        if environ.get(name):
            return f"{name}={environ[name]}"
    if environ.get("SKIP_DEFAULT_XML_FILE") != "1" and (cwd / CWD_PROFILE).is_file():
        return str(cwd / CWD_PROFILE)
    return None


def run_profile(folder: Path, stall_timeout: float, environ: Mapping[str, str], cwd: Path) -> DdsProfile:
    """Write the run's profile (PROFILE_FILE in `folder`, the run's folder) and name it in
    the nodes' environment; or, if the user has a profile of their own, leave it and say
    what it means."""
    own = user_profile(environ, cwd)
    if own is not None:
        return DdsProfile(
            note=f"Fast DDS profile of yours ({own}): the nodes use it as it is, so their participant lease is "
            f"the one it sets (Fast DDS's default: {FAST_DDS_LEASE:g} s); a node paused for longer than that lease "
            f"may stop the run before --stall-timeout ({stall_timeout:g} s). pmeds-ros sets "
            f"<leaseDuration> {participant_lease(stall_timeout):g} s in the default participant profile otherwise"
        )
    path = folder / PROFILE_FILE
    path.write_text(profile_xml(participant_lease(stall_timeout)))
    return DdsProfile(env={PROFILE_ENV: str(path.resolve())})
