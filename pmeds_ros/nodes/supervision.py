"""A node process dies with the orchestrator that started it, however that died.

The orchestrator names its PID in PMEDS_ROS_PARENT_PID; the node asks Linux for a SIGTERM
when its parent exits (prctl PR_SET_PDEATHSIG) and exits at once if the parent is gone
already. Nodes started by hand (no such variable) are left alone. Deliberately free of
rclpy imports: it runs before rclpy starts.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

from pmeds_ros.errors import OrchestratorGoneError

PARENT_ENV = "PMEDS_ROS_PARENT_PID"
_PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """Arrange a SIGTERM for this process when the orchestrator that started it dies."""
    parent = os.environ.get(PARENT_ENV)
    if not parent or not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    if os.getppid() != int(parent):  # the orchestrator died before the request took effect
        raise OrchestratorGoneError(f"{sys.argv[0]}: the orchestrator (pid {parent}) is gone; stopping")
