"""The one JSON codec of the contract: typed decoding whose failures become ``reply_err`` payloads.

Every failure to decode or validate a request is a :class:`RequestError` whose message names the
field that was wrong (msgspec's ``$.path``), so a client learns what to send instead. A request is
also refused before it is decoded when its payload is larger than its key's limit
(:func:`check_size`) or, on a key that does something, empty (:func:`decode_request`); the limits
and the rule are docs/architecture.md §3.3.
"""

from __future__ import annotations

from typing import Any, TypeVar

import msgspec

from shared.messages.common import ErrorReply

T = TypeVar("T")

_ENCODER = msgspec.json.Encoder()

BAD_REQUEST = "bad_request"
UNREACHABLE = "unreachable"
NOT_FOUND = "not_found"
BUSY = "busy"
INTERNAL = "internal"
#: A request payload above its key's size limit; refused before it is decoded.
TOO_LARGE = "too_large"


class RequestError(Exception):
    """A request the service refuses; carried to the client as ``{"error", "message"}``."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message

    def payload(self) -> bytes:
        """Return the JSON ``reply_err`` payload."""
        return encode(ErrorReply(error=self.code, message=self.message))


def encode(message: Any) -> bytes:
    """Encode a message (a msgspec Struct, or plain JSON data) as JSON bytes."""
    return _ENCODER.encode(message)


def check_size(size: int, *, max_bytes: int, key: str) -> None:
    """Refuse a request payload of ``size`` bytes on ``key`` when it is above ``max_bytes``.

    Raises:
        RequestError: with code ``too_large``, saying the limit.
    """
    if size > max_bytes:
        raise RequestError(
            TOO_LARGE,
            f"the request is {size} bytes; {key} takes at most {max_bytes} bytes "
            f"({_size(max_bytes)}): send a smaller request",
        )


def decode_request(
    payload: bytes | bytearray | memoryview, message_type: type[T], *, allow_empty: bool
) -> T:
    """Decode a request as :func:`decode` does; an empty payload only where ``allow_empty``.

    An empty payload is what a bare ``get`` sends. On a key that moves the robot or changes what
    a service holds it is refused rather than read as ``{}``: defaults must not make a command.

    Raises:
        RequestError: with code ``bad_request``.
    """
    if not allow_empty and not bytes(payload).strip(_JSON_SPACE):
        raise RequestError(
            BAD_REQUEST, f"empty payload; send a JSON object {_describe(message_type)}"
        )
    return decode(payload, message_type)


def decode(payload: bytes | bytearray | memoryview, message_type: type[T]) -> T:
    """Decode and validate JSON ``payload`` as ``message_type``.

    An empty payload reads as ``{}``, so requests without fields need no body (a request on a
    key that refuses empty payloads goes through :func:`decode_request`).

    Raises:
        RequestError: with code ``bad_request`` and a message naming the wrong field.
    """
    data = bytes(payload)
    if not data.strip():
        data = b"{}"
    try:
        return msgspec.json.decode(data, type=message_type)
    except msgspec.ValidationError as exc:
        raise RequestError(BAD_REQUEST, f"{exc} (expected {_describe(message_type)})") from exc
    except msgspec.DecodeError as exc:
        raise RequestError(
            BAD_REQUEST, f"{exc}; send a JSON object (NaN and Infinity are not JSON numbers)"
        ) from exc
    except RecursionError as exc:  # msgspec's depth guard where a field takes any JSON value
        raise RequestError(
            BAD_REQUEST, f"JSON nested too deeply (expected {_describe(message_type)})"
        ) from exc


def error_payload(code: str, message: str) -> bytes:
    """Return a ``reply_err`` payload for ``code`` and ``message``."""
    return encode(ErrorReply(error=code, message=message))


def decode_error(payload: bytes | bytearray | memoryview) -> ErrorReply:
    """Read a ``reply_err`` payload; a payload that is not one becomes an ``internal`` error."""
    try:
        return msgspec.json.decode(bytes(payload), type=ErrorReply)
    except (msgspec.ValidationError, msgspec.DecodeError):
        text = bytes(payload).decode("utf-8", errors="replace")
        return ErrorReply(error=INTERNAL, message=text)


_JSON_SPACE = b" \t\r\n"


def _size(n_bytes: int) -> str:
    return f"{n_bytes / (1 << 20):g} MiB" if n_bytes >= 1 << 20 else f"{n_bytes / 1024:g} KiB"


def _describe(message_type: type[Any]) -> str:
    fields = getattr(message_type, "__struct_fields__", None)
    if not fields:
        return getattr(message_type, "__name__", str(message_type))
    required = set(getattr(message_type, "__struct_fields__", ())) - set(
        fields[len(fields) - len(getattr(message_type, "__struct_defaults__", ())) :]
    )
    shown = ", ".join(f"{name}{'' if name in required else '?'}" for name in fields)
    return f"{message_type.__name__} {{{shown}}}"
