"""A run believes only its own graph: who may publish a topic that a node of the run
consumes, counted from the subscription's matched-publisher status against the run plan
(`plan.RunPlan.publishers_of`). No ROS imports: the nodes feed in what DDS reports.

A sample can only reach a subscription from a writer it has matched, so a subscription
that has matched more publishers than the plan names for its topic has heard from a
stranger (another run, `pmeds-ros play`, a hand-written node), even one that left again.
DDS reports the status as counts: `total` matches so far and `current` ones. A planned
publisher that was lost (its participant's lease ran out during a long pause) and comes
back matches again; that shows as a loss in one report and a match in a later one, which
the ledger tells apart from a stranger. Only a loss and a match that fall into one report
(a stranger that came and went between two checks, or a planned publisher lost and back
while this node itself was stopped) cannot be told apart by counting: `UNSURE`, for the
node to look up in the graph.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import ClassVar

from pmeds_ros.errors import RigError
from pmeds_ros.interface.exit_codes import ExitCode


class ForeignPublisherError(RigError):
    """A node outside the run plan publishes a topic the run consumes: its messages would be
    counted as the run's, so the run stops (the message names the topic and the node)."""

    exit_code: ClassVar[ExitCode] = ExitCode.FAILED
    kind: ClassVar[str] = "foreign publisher"


class Verdict(Enum):
    OWN = "only the planned publishers"
    STRANGER = "a publisher beyond the planned ones"
    UNSURE = "a match and a loss in one report: a planned publisher back, or a stranger that left"


@dataclass
class MatchLedger:
    """The matched-publisher counts of one subscription, checked against `planned`, the
    number of the run's nodes that publish its topic."""

    planned: int
    current: int = 0  # publishers matched at the last report
    total: int = 0  # matches ever, at the last report

    def update(self, total: int, current: int) -> Verdict:
        """Take a matched status (its total_count and current_count)."""
        new = total - self.total  # matches since the last report
        free = max(0, self.planned - self.current)  # planned publishers not matched at the last report
        self.total, self.current = total, current
        if current > self.planned:
            return Verdict.STRANGER
        if new <= free:
            return Verdict.OWN
        return Verdict.UNSURE  # more matches than free places, yet no more matched now: some also left


@dataclass(frozen=True)
class Endpoint:
    """A publisher as the ROS graph names it."""

    node_name: str  # empty or rmw's "_NODE_NAME_UNKNOWN_" until its node is known
    node_namespace: str
    gid: bytes

    @property
    def known(self) -> bool:
        return bool(self.node_name) and not self.node_name.startswith("_NODE_NAME_UNKNOWN")

    @property
    def node(self) -> str:
        if not self.known:
            return "a publisher whose node the graph does not know yet"
        namespace = self.node_namespace.rstrip("/")
        return f"node {namespace}/{self.node_name}"


def strangers(publishers: list[Endpoint], planned: tuple[str, ...], namespace: str) -> list[Endpoint]:
    """The publishers that are not the run's: every one whose node is not a planned node of
    the run's namespace, and of those that are, any beyond one per planned node (a second
    node of the same name)."""
    out, seen = [], set()
    for p in publishers:
        ours = p.known and p.node_name in planned and p.node_namespace.rstrip("/") == namespace.rstrip("/")
        if not ours or p.node_name in seen:
            out.append(p)
        seen.add(p.node_name)
    return out


def stranger_message(path: str, found: list[Endpoint], planned: tuple[str, ...], namespace: str) -> str:
    """One line: the topic, the stranger(s) and the run's own publisher(s)."""
    ns = namespace.rstrip("/")
    own = ", ".join(f"{ns}/{n}" for n in planned) or "none (no node of the run publishes it)"
    if found:
        # a stranger of a planned node's name and namespace: a second one (another run's)
        who = "; ".join(
            sorted(
                {
                    f"a second {p.node}" if p.node_name in planned and p.node_namespace == namespace else p.node
                    for p in found
                }
            )
        )
    else:
        who = "a publisher that left again before the graph named it"
    return (
        f"{path} has a publisher that is not this run's: {who} (the run's own: {own}); its messages "
        "would be counted as the run's, so the run stops: stop it or use another ROS domain"
    )
