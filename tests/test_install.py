"""pmeds-ros as a user installs it: `pip install .` (not editable) of the checkout into a fresh
virtual environment, the message package built into it, then runs from a folder outside
the checkout, which read the configurations and message definitions the wheel ships.

The dependencies come from the package index (the first install on a machine downloads
them; pip's cache may help). The force tables of the shipped scenarios ship in the wheel:
the runs get an empty cache folder of their own, and build nothing into it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pmeds_ros.bagio import bag_problem

pytestmark = pytest.mark.graph  # real node processes: the slow tier

ROOT = Path(__file__).resolve().parent.parent
# what a fresh clone does not have (.gitignore), or that only the checkout's own set-up uses
NOT_IN_A_CLONE = (".git", ".venv", "build", "bags", "design", "__pycache__", "*.egg-info", ".*_cache", ".cache")
# variables of the environment this test runs in that would point the fresh one at it
FOREIGN = ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV", "LD_LIBRARY_PATH", "_ROS_WHEELS_BOOTSTRAP_COMPLETE")
FOREIGN_PREFIXES = ("AMENT_", "CMAKE_", "COLCON_", "ROS_")


def fresh_environment(venv: Path) -> dict[str, str]:
    """The environment of a shell with only `venv` on it: nothing that names the checkout or
    the environment of this test (ROS wheels' library path included), LOCALHOST discovery."""
    env = {k: v for k, v in os.environ.items() if k not in FOREIGN and not k.startswith(FOREIGN_PREFIXES)}
    env["PATH"] = os.pathsep.join([str(venv / "bin"), *(p for p in env.get("PATH", "").split(os.pathsep) if p)])
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    env["PIP_NO_COMPILE"] = "1"  # byte-compiled on first import instead: the install takes a third less
    return env


def step(what: str, args: list[str | Path], env: dict[str, str], cwd: Path, timeout: float) -> str:
    """Run one step to completion; its stdout, or a failure with the end of its output."""
    start = time.monotonic()
    done = subprocess.run(
        [str(a) for a in args], env=env, cwd=cwd, capture_output=True, text=True, timeout=timeout, check=False
    )
    print(f"{what}: {time.monotonic() - start:.0f} s")  # shown with -s or when the test fails
    output = "\n".join(line for line in (done.stdout + done.stderr).splitlines() if "WARNING: Location" not in line)
    assert done.returncode == 0, f"{what}: exit {done.returncode}\n{output[-4000:]}"
    return done.stdout


def test_a_non_editable_install_runs_anywhere_from_its_own_data(tmp_path: Path) -> None:
    source = tmp_path / "checkout"  # pip builds in the source tree (build/, *.egg-info): a copy keeps ours clean
    shutil.copytree(ROOT, source, symlinks=True, ignore=shutil.ignore_patterns(*NOT_IN_A_CLONE))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    env = fresh_environment(venv)
    cache = tmp_path / "cache"  # the force tables' cache of the installed rig: stays empty
    env["PMEDS_ROS_CACHE_DIR"] = str(cache)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    python, pmeds_ros = venv / "bin" / "python", venv / "bin" / "pmeds-ros"

    step("pip install .", [python, "-m", "pip", "install", source], env, elsewhere, timeout=1800)
    step("build-msgs", ["bash", source / ".ci" / "build-msgs", venv], env, elsewhere, timeout=1800)
    shutil.rmtree(source)  # nothing may read the checkout from here on

    where = step(
        "locate",
        [python, "-c", "import pmeds_ros.resources as r; print(r.__file__); print(r.CONFIG_DIR); print(r.MSG_DIR)"],
        env,
        elsewhere,
        timeout=120,
    ).split()
    site = venv / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
    assert [Path(p) for p in where] == [
        site / "pmeds_ros" / "resources.py",
        site / "pmeds_ros" / "data" / "config",
        site / "pmeds_ros" / "data" / "msg_defs" / "pmeds_msgs" / "msg",
    ]
    assert not list(site.glob("__editable__*")) and not (site / "pmeds_ros" / "data" / "config").is_symlink()

    step(
        "run (default scenario)",
        [pmeds_ros, "run", "run.duration=1", "run.settle_time=0.2", "--quiet"],
        env,
        elsewhere,
        timeout=600,
    )
    (bag,) = (m.parent for m in (elsewhere / "bags").glob("*/metadata.yaml"))
    assert bag_problem(bag) is None  # closed, complete, DONE and the final metrics: recorded with the shipped .msg
    assert bag.name.startswith("single-unit-"), bag.name  # the default scenario's run.name

    step(
        "run vehicle",
        [pmeds_ros, "run", "vehicle", "run.duration=0.5", "run.settle_time=0.1", "--quiet"],
        env,
        elsewhere,
        timeout=600,
    )
    (car,) = (m.parent for m in (elsewhere / "bags").glob("*/metadata.yaml") if m.parent != bag)
    assert car.name.startswith("car-") and bag_problem(car) is None  # the shipped scenario, by its name
    assert not cache.exists() or not any(cache.iterdir())  # the wheel's own tables served: nothing built
    shutil.rmtree(venv)  # about 0.8 GB; kept when the test fails
