"""Step continuity checks (no ROS): a lost or repeated message is named, never skipped."""

from __future__ import annotations

import pytest

from pmeds_ros.interface.continuity import DataLossError, StepSequence


def test_consecutive_blocks_pass_and_count() -> None:
    seq = StepSequence("/pmeds/vehicle_state")
    for step in range(0, 100, 10):
        seq.add(step, 10)
    seq.add(100, 1)  # the run's last step
    assert seq.next == 101 and seq.count == 11


def test_a_gap_names_the_topic_and_the_missing_steps() -> None:
    seq = StepSequence("/pmeds/vehicle_state")
    seq.add(0, 10)
    with pytest.raises(
        DataLossError, match=r"/pmeds/vehicle_state: steps 10\.\.29 missing \(message 2 is for step 30\)"
    ):
        seq.add(30, 10)


def test_a_repeated_or_late_message_is_an_error_too() -> None:
    seq = StepSequence("/clock")
    seq.add(0, 1)
    seq.add(1, 1)
    with pytest.raises(DataLossError, match="step 1 again or out of order"):
        seq.add(1, 1)


def test_rows_that_share_a_boundary_step() -> None:
    seq = StepSequence("/pmeds/track_excitation")
    seq.add(0, 100)  # 101 rows: steps 0..100, the next message starts at 100
    seq.add(100, 100)
    with pytest.raises(DataLossError, match=r"steps 200\.\.299 missing"):
        seq.add(300, 100)
