"""Step continuity: every consumer checks that the messages of a topic cover consecutive
steps, so that a lost message fails the run, naming the topic and the steps, instead of
leaving a hole that reads as zeros."""

from __future__ import annotations

from pmeds_ros.errors import RigError
from pmeds_ros.interface.exit_codes import ExitCode


class DataLossError(RigError):
    """Messages of a topic were lost (or came out of order); the message says which steps."""

    exit_code = ExitCode.DATA_LOSS
    kind = "data loss"


class StepSequence:
    """The steps one topic's messages have covered so far, from step `first`.

    `add(step, advance)`: a message for `step` must start where the previous one left off;
    `advance` is how far it moves the next expected step (a block's rows; one message per
    block: the coupling steps; rows that share a boundary step with the next message:
    rows - 1)."""

    def __init__(self, topic: str, first: int = 0) -> None:
        self.topic = topic
        self.next = first  # the step the next message must start at
        self.count = 0  # messages so far

    def add(self, step: int, advance: int) -> None:
        if step != self.next:
            if step > self.next:
                raise DataLossError(
                    f"{self.topic}: steps {self.next}..{step - 1} missing (message {self.count + 1} is for step {step})"
                )
            raise DataLossError(f"{self.topic}: step {step} again or out of order (expected step {self.next})")
        self.next = step + advance
        self.count += 1
