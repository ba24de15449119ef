"""The README as users read it: its command table names exactly the CLI's verbs, every
link to a file of the repository resolves, and it stays short (the rest is in docs/)."""

from __future__ import annotations

import re
from pathlib import Path

from pmeds_ros.cli import build_parser
from pmeds_ros.commands import COMMANDS

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def cli_verbs() -> set[str]:
    """The verbs the real parser accepts (its sub-commands)."""
    parser = build_parser()
    (sub,) = [a for a in parser._actions if a.dest == "command"]  # argparse's sub-parsers action
    return set(sub.choices)  # type: ignore[arg-type]


def test_the_command_table_names_exactly_the_clis_verbs() -> None:
    section = README.split("## Commands", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| `pmeds-ros ")]
    verbs = {re.match(r"\| `pmeds-ros ([a-z]+)", row).group(1) for row in rows}  # type: ignore[union-attr]
    assert verbs == cli_verbs() == set(COMMANDS)
    assert len(rows) == len(COMMANDS)  # one row per verb


def test_every_relative_link_resolves() -> None:
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" not in target:
                assert (page.parent / target).exists(), f"{page.name}: {target}"


def test_the_readme_stays_short() -> None:
    assert len(README.splitlines()) <= 250
