"""The schema's arm sender against a robot service older than the command trace.

Such a robot decodes ``robot/cmd/arm`` strictly without ``trace`` and refuses a traced command;
immediate imitation must go on, untraced, instead of stopping at the first refusal.
"""

from __future__ import annotations

import msgspec
import zenoh

from services.schema.node import _arm_sender
from shared import keys
from shared.codec import RequestError, decode_request, encode
from shared.messages import ArmCommand, ArmCommanded, ArmTrace
from shared.messages.common import Request


class OldArmCommand(Request):
    """``robot/cmd/arm`` as a robot service before the trace decoded it."""

    joints_rad: list[float]


TRACE = ArmTrace(captured_t=1.0, published_t=1.01, received_t=1.02, solved_t=1.03, sent_t=1.04)


def test_a_robot_that_does_not_know_the_trace_gets_the_commands_untraced(client):
    payloads: list[bytes] = []

    def old_robot(query: zenoh.Query) -> None:
        with query:
            data = b"" if query.payload is None else query.payload.to_bytes()
            payloads.append(data)
            try:
                command = decode_request(data, OldArmCommand, allow_empty=False)
            except RequestError as exc:
                query.reply_err(exc.payload())
                return
            query.reply(
                keys.ROBOT_CMD_ARM,
                encode(ArmCommanded(joints_rad=command.joints_rad, clamped=False)),
            )

    # On the sender's own session: its queries reach it without waiting for routes.
    queryable = client.declare_queryable(keys.ROBOT_CMD_ARM, old_robot)
    try:
        send = _arm_sender(client)
        send((0.1, 0.2, 0.3, 0.4, 0.5), TRACE)
        send((0.2, 0.2, 0.3, 0.4, 0.5), TRACE)
    finally:
        queryable.undeclare()
    sent = [msgspec.json.decode(p) for p in payloads]
    # The first traced command refused, then sent again untraced; the next one untraced at once.
    assert ["trace" in s for s in sent] == [True, False, False]
    assert [s["joints_rad"][0] for s in sent] == [0.1, 0.1, 0.2]


def test_a_newer_trace_with_stamps_the_robot_does_not_know_is_still_a_command():
    text = encode({"joints_rad": [0.0] * 5, "trace": msgspec.to_builtins(TRACE) | {"x_t": 2.0}})
    command = decode_request(text, ArmCommand, allow_empty=False)
    assert command.trace is not None and command.trace.sent_t == 1.04
