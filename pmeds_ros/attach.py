"""`pmeds-ros run --attach ...`: the client of a serving rig (`serve.py`). It sends the
run's arguments to the server and writes what the run prints, then exits with the run's
status, as `pmeds-ros run ...` would. Ctrl-C, SIGTERM and SIGHUP interrupt the run (the
server stops it as a cold run stops); the server keeps serving. Light on purpose: it
imports neither the rig nor ROS, so the run starts at once."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import sys
import tempfile
from pathlib import Path
from typing import TextIO

from pmeds_ros.interface.exit_codes import ExitCode

OWN = ("--attach",)  # this client's options, not the run's (with --socket PATH)


def default_socket() -> Path:
    """$XDG_RUNTIME_DIR/pmeds-ros.sock, else pmeds-ros-<uid>.sock in the temporary folder."""
    runtime = os.environ.get("XDG_RUNTIME_DIR")
    if runtime and Path(runtime).is_dir():
        return Path(runtime) / "pmeds-ros.sock"
    return Path(tempfile.gettempdir()) / f"pmeds-ros-{os.getuid()}.sock"


def split(words: list[str]) -> tuple[list[str], Path | None, str | None]:
    """(the run's own arguments, the socket given with --socket, a usage problem)."""
    run: list[str] = []
    path: Path | None = None
    i = 0
    while i < len(words):
        word = words[i]
        if word in OWN:
            pass
        elif word == "--socket":
            if i + 1 >= len(words):
                return run, path, "--socket needs a path"
            path = Path(words[i + 1])
            i += 1
        elif word.startswith("--socket="):
            path = Path(word.split("=", 1)[1])
        else:
            run.append(word)
        i += 1
    return run, path, None


def attach(words: list[str]) -> int:
    """Run `pmeds-ros run WORDS` (with --attach, and --socket PATH) on the serving rig."""
    argv, path, problem = split(words)
    if problem is not None:
        print(f"pmeds-ros run: usage error: {problem}", file=sys.stderr)
        return int(ExitCode.CONFIGURATION)
    where = path if path is not None else default_socket()
    conn = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        conn.connect(str(where))
    except OSError as exc:
        print(
            f"pmeds-ros run: failed: --attach: no rig serving on {where} ({exc.strerror}); start one with "
            "`pmeds-ros serve`" + ("" if path is None else f" --socket {where}") + ", or run without --attach",
            file=sys.stderr,
        )
        return int(ExitCode.FAILED)

    def interrupt(signum: int, _frame: object) -> None:
        with contextlib.suppress(OSError):
            conn.sendall(b'{"interrupt": true}\n')

    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, interrupt)
    with conn:
        conn.sendall((json.dumps({"argv": argv, "cwd": os.getcwd()}) + "\n").encode())
        reader = conn.makefile("r", encoding="utf-8")
        gone = False  # our stdout's reader went away (`| head`): the run is stopped as by Ctrl-C
        for line in reader:
            message = json.loads(line)
            if "exit" in message:
                if gone:
                    print("pmeds-ros: stopped: the reader of its output (stdout) went away", file=sys.stderr)
                    return int(ExitCode.INTERRUPTED)
                return int(message["exit"])
            stream = sys.stdout if "out" in message else sys.stderr
            if not gone and not write(stream, str(message.get("out", message.get("err", "")))):
                gone = True
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())  # Python's last flush would fail again
                os.close(devnull)
                interrupt(signal.SIGPIPE, None)
    print("pmeds-ros run: failed: the serving rig went away during the run", file=sys.stderr)
    return int(ExitCode.FAILED)


def write(stream: TextIO, text: str) -> bool:
    """Write and flush; False once the stream's reader has gone."""
    try:
        stream.write(text)
        stream.flush()
    except BrokenPipeError:
        return False
    return True
