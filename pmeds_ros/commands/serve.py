"""`pmeds-ros serve`: keep the rig's graph up for `pmeds-ros run --attach` (`pmeds_ros.serve`)."""

from __future__ import annotations

import argparse

from pmeds_ros.attach import default_socket
from pmeds_ros.commands.argument_types import domain_id, path

HELP = "keep a warm rig up: its nodes wait, and `pmeds-ros run --attach ...` runs on them at once"
DESCRIPTION = (
    "Start the rig's node processes (ROS 2 managed nodes) and keep them up, waiting for runs: `pmeds-ros run "
    "--attach [SCENARIO] [KEY=VALUE ...] [options]` then runs on them, with the output, bag and exit status of a "
    "cold `pmeds-ros run`, and its stepping starts within about a second. One run at a time. A run that needs "
    "other nodes (--scene, --start-skyhook) or another --stall-timeout or --discovery-range starts them anew. "
    "Ctrl-C, SIGTERM or SIGHUP stop the server and every node."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--socket", type=path, default=None, help=f"the Unix socket to serve on (default: {default_socket()})"
    )
    parser.add_argument(
        "--domain-id", type=domain_id, default=None, help="ROS_DOMAIN_ID (default: a free one, held while serving)"
    )


def execute(args: argparse.Namespace) -> int:
    from pmeds_ros.serve import serve

    return serve(args.socket if args.socket is not None else default_socket(), args.domain_id)
