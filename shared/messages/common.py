"""Base classes and small messages every service uses (errors, health, empty requests)."""

from __future__ import annotations

from typing import Annotated

import msgspec

#: Any finite number a client may send. NaN is not JSON, and the bound rejects ``1e999`` (inf).
Finite = Annotated[float, msgspec.Meta(ge=-1e9, le=1e9)]
#: A time a client may send, Unix seconds: Finite's bound is below today's clock (1.7e9 s).
UnixTime = Annotated[float, msgspec.Meta(ge=0.0, le=1e11)]

#: A label a client may give (movement names, action names): short, printable, one key chunk.
Label = Annotated[str, msgspec.Meta(min_length=1, max_length=64, pattern=r"^[^/*$#?\s]+$")]

#: Values of an abstract state variable (docs/architecture.md §1, stage 3).
StateValue = bool | int | float | str


class Request(msgspec.Struct, kw_only=True, forbid_unknown_fields=True):
    """Base of every request: unknown fields are refused, so a misspelt field is an error."""


class Message(msgspec.Struct, kw_only=True):
    """Base of every reply and publication: clients ignore fields they do not know."""


class Stamped(Message, kw_only=True):
    """A publication: every one carries its Unix time and a per-publisher sequence number."""

    #: Unix time of the data (capture time for frames), seconds.
    t: float
    #: Sequence number, counting from 0 for each publisher.
    seq: int


class Empty(Request):
    """A request without fields, e.g. ``schema/info`` or ``health/<service>``."""


class ErrorReply(Message):
    """The payload of every ``reply_err``: a code and what to send instead."""

    #: One of ``bad_request``, ``unreachable``, ``not_found``, ``busy``, ``internal``.
    error: str
    #: What was wrong and what to send instead.
    message: str


class BufferStats(Message):
    """One bounded buffer between a producer that never waits and a slower consumer."""

    #: What it buffers, e.g. ``percept/target`` or ``rerun``.
    name: str
    #: Most items it holds; a full buffer drops instead of growing.
    capacity: int
    #: Items waiting now.
    queued: int
    #: Most items it has held at once since start (never above ``capacity``).
    high_water: int
    #: Items dropped since start because the buffer was full.
    dropped: int
    #: Which are dropped when full: ``oldest`` (the waiting item that came first) or ``newest``
    #: (the item offered is refused).
    drops: str


class Health(Message):
    """Reply of ``health/<service>``."""

    service: str
    pid: int
    uptime_secs: float
    version: str
    #: Queries answered (with a reply or an error) since start.
    queries: int = 0
    #: Queries answered with ``reply_err``.
    errors: int = 0
    #: Queries refused because the worker pool was full.
    busy: int = 0
    #: Size of the worker pool that runs query handlers.
    workers: int = 0
    #: Keys this service answers.
    queryables: list[str] = msgspec.field(default_factory=list)
    #: The service's bounded buffers (subscriptions, Rerun logging) and what each dropped.
    buffers: list[BufferStats] = msgspec.field(default_factory=list)
