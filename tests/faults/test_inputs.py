"""Hostile input: configuration files and command lines built to hurt (alias bombs, deep
nesting, huge values, options out of range), a damaged force-table cache and two first
builds of one table at once. Each gives one bounded line and a status, or is survived;
nothing starts with an option that cannot be used."""

from __future__ import annotations

import dataclasses
import io
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from pmeds_ros.config import CONFIG_DIR, MAX_FILE_BYTES, ConfigError, load_electromagnetics, load_scenario
from pmeds_ros.physics.electromagnetics.force_tables import load_tables, table_key
from pmeds_ros.physics.electromagnetics.model import Electromagnetics, TableGrid
from tests.conftest import cli, node_pids, raw_by_topic, start_run

SCENARIO_TAIL = "vehicle: {model: single_unit}\ntrack: {}\nelectromagnetics: electromagnetics.yaml\n"


def scenario_file(folder: Path, head: str) -> Path:
    """A scenario file beside a copy of the shipped electromagnetics, with `head` first."""
    (folder / "electromagnetics.yaml").write_text((CONFIG_DIR / "electromagnetics.yaml").read_text())
    path = folder / "scenario.yaml"
    path.write_text(head + SCENARIO_TAIL)
    return path


def alias_bomb(levels: int) -> str:
    """`run.speed:` a list of 9^levels strings, written in about 50 bytes per level."""
    lines = ['a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]")
    return "\n".join(lines) + f"\nrun: {{speed: *a{levels - 1}}}\n"


# ---- hostile configuration ----------------------------------------------------------


@pytest.mark.parametrize("levels", [4, 7], ids=["200 bytes", "385 bytes"])
def test_an_alias_bomb_is_one_short_line_naming_the_file_and_line(tmp_path: Path, levels: int) -> None:
    """PyYAML expands aliases as shared references; the validation (and its message, which
    echoed the whole value: 8 MB from 200 bytes) then walks billions of items."""
    path = scenario_file(tmp_path, alias_bomb(levels))
    result = cli("modes", str(path), timeout=300)
    assert result.returncode == 2, result.stderr[:2000]
    assert result.stderr.count("\n") == 1 and len(result.stderr) < 500, result.stderr[:2000]
    assert f"{path}: line 2: alias *a0" in result.stderr


def test_deep_nesting_is_one_line_not_a_recursion_error(tmp_path: Path) -> None:
    path = scenario_file(tmp_path, "run: {speed: " + "[" * 5000 + "]" * 5000 + "}\n")
    with pytest.raises(ConfigError, match="nested more than") as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: line 1: ")


def test_a_huge_value_is_echoed_shortened(tmp_path: Path) -> None:
    path = scenario_file(tmp_path, f"run: {{speed: '{'9' * (MAX_FILE_BYTES - 10_000)}'}}\n")
    with pytest.raises(ConfigError, match=r"run\.speed") as info:
        load_scenario(path)
    assert "\n" not in str(info.value) and len(str(info.value)) < 400


def test_a_file_beyond_the_size_limit_is_not_read(tmp_path: Path) -> None:
    path = scenario_file(tmp_path, f"run: {{name: '{'x' * MAX_FILE_BYTES}'}}\n")
    with pytest.raises(ConfigError, match=f"more than a configuration's {MAX_FILE_BYTES:,}") as info:
        load_scenario(path)
    assert len(str(info.value)) < 300


def test_many_bad_keys_are_a_bounded_message(tmp_path: Path) -> None:
    path = scenario_file(tmp_path, "run: {" + ", ".join(f"k{i}: 1" for i in range(5000)) + "}\n")
    result = cli("modes", str(path))
    assert result.returncode == 2
    lines = result.stderr.splitlines()
    assert 5 < len(lines) < 40 and "more problems" in result.stderr, result.stderr[:3000]


@pytest.mark.parametrize(
    "override,expected",
    [
        ("run.speed=" + "[" * 100 + "]" * 100, "nested more than"),
        ("run.speed=*anchor", r"alias \*anchor"),
        ("run.speed=" + "x" * 100_000, "Input should be a valid number"),
        ("run.speed=[" + "a" * 100_000, "not valid YAML"),
        ("run." + "k" * 100_000 + "=1", "unknown key"),
    ],
    ids=["deep", "alias", "long value", "long bad YAML", "long key"],
)
def test_hostile_overrides_are_one_short_line(override: str, expected: str) -> None:
    with pytest.raises(ConfigError, match=expected) as info:
        load_scenario(CONFIG_DIR / "single_unit.yaml", [override])
    assert "\n" not in str(info.value) and len(str(info.value)) < 400, str(info.value)[:1000]


@pytest.mark.parametrize("kind", ["sweep", "design --grid"])
def test_sweep_and_design_grids_refuse_aliases(tmp_path: Path, kind: str) -> None:
    path = tmp_path / "grid.yaml"
    path.write_text("speeds: &s [50, 60]\nthicknesses: *s\n")
    result = cli(*kind.split(), str(path), "--out", str(tmp_path / "out"))
    assert result.returncode == 2 and f"{path}: line 2: alias *s" in result.stderr, result.stderr[-2000:]
    assert not (tmp_path / "out").exists()


# ---- the force-table cache ------------------------------------------------------------


def tiny_model() -> Electromagnetics:
    """The default model on a 4 x 4 grid (4 relative speeds): its tables build in seconds."""
    grid = dataclasses.replace(
        TableGrid(),
        gap_min=0.008,
        gap_max=0.011,
        n_gaps=4,
        speed_max=20.0,
        n_speeds=4,
        relative_speed_max=1.0,
        n_relative_speeds=4,
    )
    return dataclasses.replace(load_electromagnetics(), tables=grid)


@pytest.fixture(scope="module")
def good_table(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, np.ndarray]:
    """A cache file of the tiny model's tables as the rig writes it, and its lift."""
    folder = tmp_path_factory.mktemp("cache")
    lift = load_tables(tiny_model(), folder).data["lift"]
    (path,) = folder.glob("forces-*.npz")
    return path, lift


def _truncated(good: bytes) -> bytes:
    return good[: len(good) // 2]


def _flipped(good: bytes) -> bytes:
    """One bit of the stored lift flipped: a whole zip that numpy reads without complaint."""
    at = good.index(np.asarray(np.load(io.BytesIO(good))["lift"]).tobytes()) + 100
    broken = bytearray(good)
    broken[at] ^= 0x01
    return bytes(broken)


def _other_keys(_good: bytes) -> bytes:

    buffer = io.BytesIO()
    np.savez(buffer, gaps=np.zeros(4))
    return buffer.getvalue()


CORRUPTIONS = {
    "empty": lambda _good: b"",
    "truncated": _truncated,
    "a flipped byte": _flipped,
    "not a zip": lambda _good: b"PK\x03\x04 this is not a table" * 10,
    "other keys": _other_keys,
}


@pytest.mark.parametrize("damage", list(CORRUPTIONS), ids=list(CORRUPTIONS))
def test_a_damaged_cached_table_is_named_once_and_rebuilt(
    good_table: tuple[Path, np.ndarray], tmp_path: Path, damage: str, capsys: pytest.CaptureFixture[str]
) -> None:
    good, lift = good_table
    path = tmp_path / good.name
    path.write_bytes(CORRUPTIONS[damage](good.read_bytes()))
    tables = load_tables(tiny_model(), tmp_path)
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "rebuilding" in lines[0], lines
    np.testing.assert_array_equal(tables.data["lift"], lift)
    again = load_tables(tiny_model(), tmp_path)  # the rebuilt file is used as it is
    assert capsys.readouterr().err == ""
    np.testing.assert_array_equal(again.data["lift"], lift)
    assert [p.name for p in tmp_path.iterdir()] == [good.name]


def test_a_table_of_another_grid_under_the_key_is_rebuilt(
    good_table: tuple[Path, np.ndarray], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A whole, well-formed table that is not the model's (its grid differs) is not used."""
    good, lift = good_table
    finer = dataclasses.replace(tiny_model(), tables=dataclasses.replace(tiny_model().tables, n_gaps=5))
    (tmp_path / f"forces-{table_key(finer)}.npz").write_bytes(good.read_bytes())
    tables = load_tables(finer, tmp_path)
    assert "cannot be used" in capsys.readouterr().err
    assert tables.data["lift"].shape[0] == 5 and lift.shape[0] == 4


def test_a_cache_that_cannot_be_written_is_one_warning(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The tables are built and used; one line says they were not stored, and where."""
    blocked = tmp_path / "a-file"
    blocked.write_text("not a folder")
    tables = load_tables(tiny_model(), blocked / "cache")
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "force table not cached" in lines[0] and str(blocked) in lines[0], lines
    assert tables.data["lift"].shape == (4, 4)


RACE = textwrap.dedent(
    """
    import os, sys, time
    from pathlib import Path
    sys.path.insert(0, sys.argv[3])  # the repository, for the tests' tiny model
    import numpy as np
    from tests.faults.test_inputs import tiny_model
    from pmeds_ros.physics.electromagnetics.force_tables import load_tables

    here, parties = Path(sys.argv[1]), int(sys.argv[2])
    savez, replace = np.savez, os.replace

    def savez_together(*args, **kwargs):  # both builds reach the write at the same moment
        (here / f"arrived-{os.getpid()}").touch()
        deadline = time.monotonic() + 120
        while len(list(here.glob("arrived-*"))) < parties and time.monotonic() < deadline:
            time.sleep(0.01)
        return savez(*args, **kwargs)

    def slow_replace(src, dst):  # a slow disk: the rename comes half a second after the write
        time.sleep(0.5)
        return replace(src, dst)

    np.savez, os.replace = savez_together, slow_replace
    tables = load_tables(tiny_model())
    print(float(tables.data["lift"].sum()).hex())
    """
)


def test_two_first_builds_of_one_table_do_not_clobber_each_other(tmp_path: Path) -> None:
    """Two processes build the same table into an empty cache ($PMEDS_ROS_CACHE_DIR) and
    write it at the same moment: each writes a file of its own and renames it into place."""
    cache, meeting = tmp_path / "cache", tmp_path / "meeting"
    meeting.mkdir()
    env = {**os.environ, "PMEDS_ROS_CACHE_DIR": str(cache)}
    builds = [
        subprocess.Popen(
            [sys.executable, "-c", RACE, str(meeting), "2", str(Path(__file__).parents[2])],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for _ in range(2)
    ]
    results = [b.communicate(timeout=300) for b in builds]
    for build, (_out, err) in zip(builds, results, strict=True):
        assert build.returncode == 0 and err == "", err
    assert results[0][0] == results[1][0]
    assert [p.name for p in cache.iterdir()] == [f"forces-{table_key(tiny_model())}.npz"]  # no temporary left
    tables = load_tables(tiny_model(), cache)
    assert float(tables.data["lift"].sum()).hex() == results[0][0].strip()


# ---- options checked before anything starts ----------------------------------------

LONG = "9" * 100_000  # a command-line word of 100 kB (Linux allows 128 kB)
OPTIONS = [
    (["run", "--rate", "inf"], "argument --rate: inf: must be >= 0"),
    (["run", "--rate", "nan"], "argument --rate: nan: must be >= 0"),
    (["run", "--rate", "-1"], "argument --rate: -1: must be >= 0"),
    (["run", "--rate", LONG], "argument --rate: 999"),
    (["run", "--thin-state", "0"], "argument --thin-state: 0: must be >= 1"),
    (["run", "--start-skyhook", "nan"], "argument --start-skyhook: nan: must be >= 0"),
    (["run", "--start-skyhook", "-5"], "argument --start-skyhook: -5: must be >= 0"),
    (["run", "--name", ""], "--name '': a run name is one folder name"),
    (["run", "--name", "x" * 252], "252 bytes: a run name has at most 251"),
    (["run", "--name", "x" * 250, "--compare-original"], "-damped': 257 bytes: a run name has at most 251"),
    (["run", "--name", "a/b"], "--name 'a/b': a run name is one folder name"),
    (["run", "--stall-timeout", "inf"], "--stall-timeout inf: must be > 0 s and finite"),
    (["run", "--ready-timeout", "nan"], "--ready-timeout nan: must be > 0 s and finite"),
    (["run", "--domain-id", "500"], "--domain-id 500: use a ROS 2 domain ID in 0-101"),
    (["run", "--bag-dir", ""], "argument --bag-dir: a path must not be empty"),
    (["run", "--bag-dir", "FILE/bags"], "bags: cannot create it: "),
    (["play", "BAG", "--domain-id", "500"], "argument --domain-id: 500: use a ROS 2 domain ID in 0-101"),
    (["play", "BAG", "--timeout", "nan"], "argument --timeout: nan: a duration must be > 0 s and finite"),
    (["play", "BAG", "--rate", "inf"], "argument --rate: inf: must be >= 0"),
    (["play", "BAG", "--wait-for-subscribers", "-1"], "argument --wait-for-subscribers: -1: must be >= 0"),
    (["play", ""], "argument bag: a path must not be empty"),
    (["topic", "echo", "/pmeds/clock", "--count", "-1"], "argument --count: -1: must be >= 0"),
    (["topic", "list", "--timeout", "inf"], "argument --timeout: inf: a duration must be > 0 s"),
    (["topic", "list", "--domain-id", "-1"], "argument --domain-id: -1: use a ROS 2 domain ID"),
    (["topic", "echo", ""], "argument topic: must not be empty"),
    (["view", "--port", "70000"], "argument --port: 70000: must be >= 0 and <= 65535"),
    (["view", "--host", ""], "argument --host: must not be empty"),
    (["view", "--write-layout", "FILE/layout.json"], "argument --write-layout: its folder"),
    (["sweep", "--workers", "0", "--out", "OUT"], "argument --workers: 0: must be >= 1"),
    (["sweep", "--out", "FILE/out"], "argument --out: cannot create it: "),
    (["design", "--out", "FILE/out"], "argument --out: cannot create it: "),
    (["design", "--config", ""], "argument --config: a path must not be empty"),
    (["modes", "--json", "FILE/modes.json"], "argument --json: its folder"),
    (["modes", "--json", "BAG"], "argument --json: is a folder, not a file"),
    (["analyze", "BAG", "--out", "FILE/out"], "argument --out: cannot create it: "),
    (["analyze", "BAG"], "cannot write the analysis to BAG/analysis: exists and is not a folder"),
]


@pytest.mark.parametrize("words,expected", OPTIONS, ids=[" ".join(w)[:60] for w, _ in OPTIONS])
def test_options_that_cannot_be_used_exit_2_before_anything_starts(
    tmp_path: Path, words: list[str], expected: str
) -> None:
    """Exit status 2 with one short message (argparse's usage and one line, or one line),
    and nothing made: no node, no bag folder, no output folder."""
    stray, bag, out = tmp_path / "a-file", tmp_path / "bag", tmp_path / "out"
    stray.write_text("not a folder")
    bag.mkdir()
    (bag / "analysis").write_text("a file where the analysis would go")
    places = {"FILE": str(stray), "BAG": str(bag), "OUT": str(out)}
    words = [places.get(w.split("/")[0], w.split("/")[0]) + w[len(w.split("/")[0]) :] for w in words]
    expected = expected.replace("BAG", str(bag))
    bags = tmp_path / "bags"
    extra = ["--bag-dir", str(bags), "run.duration=1.5", "run.settle_time=0.3"]
    result = cli(*words, *(extra if words[0] == "run" and "--bag-dir" not in words else []), timeout=300)
    assert result.returncode == 2, (result.stdout + result.stderr)[-3000:]
    last = result.stderr.strip().splitlines()[-1]
    assert re.match(r"pmeds-ros( [a-z ]+: error)?: ", last) and expected in last, last[:3000]
    assert "Traceback" not in result.stderr and len(result.stderr) < 3000, result.stderr[-3000:]
    assert "ROS_DOMAIN_ID" not in result.stdout
    assert not bags.exists() and not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file", "bag"]  # nothing left behind, not a probe


def test_run_help_still_explains_the_options() -> None:
    result = cli("run", "--help")
    assert result.returncode == 0
    for option in ("--rate RATE", "--name NAME", "--thin-state N", "--start-skyhook GAIN", "--bag-dir BAG_DIR"):
        assert option in result.stdout, result.stdout


def test_a_run_refused_by_preflight_leaves_no_bag_folder(tmp_path: Path) -> None:
    """A check after the bag folder's (the time step against the fastest mode) refuses the
    run: the folder, which did not exist, still does not."""
    bags = tmp_path / "deep" / "bags"
    result = cli("run", "run.time_step=1.0", "run.duration=10", "--bag-dir", str(bags), "--quiet", timeout=300)
    assert result.returncode == 2 and "run.time_step: 1 s is more than" in result.stderr, result.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.graph
def test_a_closed_stdout_stops_the_run_like_ctrl_c(tmp_path: Path) -> None:
    """`pmeds-ros run | head -2`: the run's next line finds its reader gone; every node is
    stopped, the bag holds what was recorded, one line on stderr, exit status 130."""
    run, domain = start_run("run.duration=30", "--bag-dir", str(tmp_path), "--name", "piped")
    assert run.stdout is not None and run.stderr is not None
    run.stdout.close()  # what `head` does once it has its lines
    try:
        err = run.stderr.read()
        run.wait(timeout=300)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 130, err
    assert err.strip() == "pmeds-ros: stopped: the reader of its output (stdout) went away", err
    assert node_pids(domain, "pmeds_ros.nodes") == []
    assert raw_by_topic(tmp_path / "piped")["/pmeds/vehicle_state"]  # a readable bag, with what was recorded


def test_any_error_message_is_bounded() -> None:
    """The last guard, whatever a message echoes: lines and their number."""
    from pmeds_ros.errors import LINE_CHARACTERS, MESSAGE_LINES, UsageError, error_line

    text = error_line(UsageError("\n".join(["x" * 100_000] * 1000)), "pmeds-ros")
    lines = text.splitlines()
    assert len(lines) == 1 + MESSAGE_LINES + 1 and lines[-1] == "... and 975 more"
    assert all(len(line) < LINE_CHARACTERS + 40 for line in lines)


def test_an_empty_run_name_through_the_orchestrators_api_is_refused_not_replaced(tmp_path: Path) -> None:
    """`RunOptions(name="")` is a name the caller gave: refused before any node starts, like
    `--name ''`, instead of quietly running under the default name."""
    from pmeds_ros.orchestrator import RunOptions, run

    scenario, resolved = load_scenario(CONFIG_DIR / "single_unit.yaml")
    with pytest.raises(ConfigError, match="run name"):
        run(scenario, resolved, RunOptions(name="", bag_dir=tmp_path / "bags"))
    assert not (tmp_path / "bags").exists() or not any((tmp_path / "bags").iterdir())
