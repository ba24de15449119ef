"""Exit statuses of node processes and of `pmeds-ros` commands. Each error class of the
rig's family (`pmeds_ros.errors.RigError`) names its status; the command line and the node
processes map an error to it in one place each (`cli.main`, `nodes.runtime.run_node`)."""

from __future__ import annotations

from enum import IntEnum


class ExitCode(IntEnum):
    OK = 0
    FAILED = 1  # a node failed or a run did not finish (the message names which and why)
    CONFIGURATION = 2  # a bad configuration or command line: nothing was started
    GAP_EVENT = 3  # the physics ended the run: a gap limit (touchdown, lift-off; the message names the mode)
    COMMAND_TIMEOUT = 4  # lockstep: the controller's command came later than run.command_timeout
    DATA_LOSS = 5  # a consumer (metrics, recorder) found a gap in the steps it received
    INTERRUPTED = 130  # SIGINT / Ctrl-C (128 + 2)
