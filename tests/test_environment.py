"""The shell environment the set-up writes: sourcing the venv's activate
script gives what `ros2` tools need, AMENT_PREFIX_PATH for ament_index (how `ros2 interface
show` finds pmeds_msgs) and loopback discovery, without overriding a user's own choice."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from pmeds_ros.resources import MSG_DIR

VENV = Path(sys.prefix)
SHOW = (
    "from ament_index_python.packages import get_package_share_directory as share; "
    "import pathlib; print(pathlib.Path(share('pmeds_msgs'), 'msg', 'RunStatus.msg').read_text(), end='')"
)


def in_activated_shell(command: str, **env: str) -> subprocess.CompletedProcess[str]:
    clean = {k: v for k, v in os.environ.items() if k not in ("AMENT_PREFIX_PATH", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    script = f'. "{VENV}/bin/activate" && {command}'
    return subprocess.run(
        ["bash", "-c", script], capture_output=True, text=True, env={**clean, **env}, timeout=120, check=False
    )


def test_activate_sets_what_ros2_tools_need() -> None:
    without = subprocess.run(
        [sys.executable, "-c", SHOW],
        capture_output=True,
        text=True,
        env={k: v for k, v in os.environ.items() if k != "AMENT_PREFIX_PATH"},
        timeout=120,
        check=False,
    )
    assert without.returncode != 0 and "AMENT_PREFIX_PATH" in without.stderr  # what the users met
    result = in_activated_shell(f'echo "$AMENT_PREFIX_PATH|$ROS_AUTOMATIC_DISCOVERY_RANGE"; python -c "{SHOW}"')
    assert result.returncode == 0, result.stderr
    first, _, shown = result.stdout.partition("\n")
    assert first == f"{VENV}|LOCALHOST"
    assert shown == (MSG_DIR / "RunStatus.msg").read_text()


def test_activate_keeps_the_users_own_settings_and_is_idempotent() -> None:
    result = in_activated_shell(
        f'. "{VENV}/bin/activate"; echo "$AMENT_PREFIX_PATH|$ROS_AUTOMATIC_DISCOVERY_RANGE"',
        AMENT_PREFIX_PATH="/opt/other",
        ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET",
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"{VENV}:/opt/other|SUBNET"
