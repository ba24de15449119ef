"""Counting a subscription's matched publishers against the run plan's, and naming strangers."""

from __future__ import annotations

from pmeds_ros.interface.matching import Endpoint, MatchLedger, Verdict, stranger_message, strangers


def test_the_planned_publisher_matching_lost_and_back_is_its_own() -> None:
    ledger = MatchLedger(planned=1)
    assert ledger.update(total=1, current=1) is Verdict.OWN  # the run's publisher comes
    assert ledger.update(total=1, current=0) is Verdict.OWN  # its lease ran out
    assert ledger.update(total=2, current=1) is Verdict.OWN  # and it is back


def test_a_second_publisher_is_a_stranger_even_after_it_left() -> None:
    ledger = MatchLedger(planned=1)
    ledger.update(total=1, current=1)
    assert ledger.update(total=2, current=2) is Verdict.STRANGER
    assert MatchLedger(planned=1, current=1, total=1).update(total=2, current=1) is Verdict.UNSURE  # came and went
    assert MatchLedger(planned=0).update(total=1, current=1) is Verdict.STRANGER  # nobody of the run publishes it


def test_several_planned_publishers_may_come_in_one_report() -> None:
    assert MatchLedger(planned=2).update(total=2, current=2) is Verdict.OWN  # consumer_progress: metrics, recorder
    assert MatchLedger(planned=2).update(total=3, current=2) is Verdict.UNSURE


def test_strangers_are_the_nodes_the_plan_does_not_name_and_duplicates() -> None:
    own = Endpoint("metrics", "/pmeds", b"1")
    impostor = Endpoint("impostor", "/", b"2")
    twin = Endpoint("metrics", "/pmeds", b"3")
    elsewhere = Endpoint("metrics", "/rig2", b"4")
    assert strangers([own], ("metrics",), "/pmeds") == []
    assert strangers([own, impostor, twin, elsewhere], ("metrics",), "/pmeds") == [impostor, twin, elsewhere]
    line = stranger_message("/pmeds/ride_metrics", [impostor], ("metrics",), "/pmeds")
    assert line.startswith("/pmeds/ride_metrics has a publisher that is not this run's: node /impostor")
    assert "(the run's own: /pmeds/metrics)" in line
    assert not Endpoint("_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_", b"5").known
