"""``imitate fuzz``: bad input on every queryable, and what each one did with it.

For every case of ``services.fuzz_cases``, in turn, on the stack of ``services.fuzz_stack``: the
stored state is read, N bad inputs (``services.fuzz_inputs``, seeded) are sent one at a time,
each reply is checked (a ``reply_err`` whose payload decodes as ``{error, message}`` with the
code the contract gives and a message), the state is read again and must be what it was, and
then the case's good request must still be answered. :func:`table` prints one row per key.
"""

from __future__ import annotations

import dataclasses
import json
import random
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import msgspec

from services.fuzz_cases import CASES, Case
from services.fuzz_inputs import BadInput, make, schedule
from services.fuzz_stack import FuzzStack, fuzz_stack
from shared.messages import ErrorReply

#: Failures kept per case, to show what went wrong.
KEEP_FAILURES = 3


class RandomPick:
    """The choices of :mod:`services.fuzz_values` from a seeded ``random.Random``."""

    def __init__(self, seed: int | str) -> None:
        """Seeded, so that a run can be repeated."""
        self._rng = random.Random(seed)

    def between(self, lo: int, hi: int) -> int:
        """An integer in [lo, hi]."""
        return self._rng.randint(lo, hi)

    def blob(self, lo: int, hi: int) -> bytes:
        """Between lo and hi random bytes."""
        return self._rng.randbytes(self._rng.randint(lo, hi))


@dataclass
class CaseReport:
    """What one queryable did with its bad inputs."""

    key: str
    tried: int = 0
    #: Answered reply_err with {error, message}, the expected code and a message.
    refused: int = 0
    #: Answered with a normal reply: a bad input taken as a good one.
    accepted: int = 0
    #: Anything else: another code, an undecodable error, an empty message, no answer.
    unclear: int = 0
    answering_after: bool = False
    state_unchanged: bool = False
    slowest_secs: float = 0.0
    categories: dict[str, int] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Every input refused as the contract says, the service answering, nothing changed."""
        return self.refused == self.tried and self.answering_after and self.state_unchanged


def verdict(bad: BadInput, answer: tuple[bool, bytes] | None) -> str:
    """``refused``, ``accepted`` or ``unclear`` (with why) for one input's answer."""
    if answer is None:
        return "unclear: no answer"
    ok, body = answer
    if ok:
        return "accepted"
    try:
        error = msgspec.json.decode(body, type=ErrorReply)
    except (msgspec.DecodeError, msgspec.ValidationError):
        return f"unclear: not an ErrorReply: {body[:120]!r}"
    if error.error != bad.expect or not error.message.strip():
        return f"unclear: {error.error} (wanted {bad.expect}): {error.message[:160]}"
    return "refused"


def fuzz_case(stack: FuzzStack, case: Case, *, examples: int, seed: int = 0) -> CaseReport:
    """Throw ``examples`` bad inputs at ``case``'s key (see the module)."""
    report = CaseReport(case.key)
    good = case.good_request(stack.ask)
    before = stack.state()
    pick = RandomPick(f"{seed}:{case.key}")
    for category in schedule(case, examples):
        bad = make(case, good, category=category, pick=pick)
        start = time.monotonic()
        outcome = verdict(bad, stack.ask_raw(bad.key, bad.payload))
        report.slowest_secs = max(report.slowest_secs, time.monotonic() - start)
        report.tried += 1
        report.categories[category] = report.categories.get(category, 0) + 1
        if outcome == "refused":
            report.refused += 1
            continue
        if outcome == "accepted":
            report.accepted += 1
        else:
            report.unclear += 1
        if len(report.failures) < KEEP_FAILURES:
            report.failures.append(f"{category} {bad.payload[:100]!r}: {outcome}")
    report.state_unchanged = stack.state() == before
    answer = stack.ask_raw(case.key, json.dumps(good).encode())
    report.answering_after = answer is not None and (
        answer[0] if not case.good_error else _error_code(answer) == case.good_error
    )
    if case.service == "robot":
        stack.settle()  # a good command may have moved it: at rest before the next case
    return report


def run_fuzz(examples: int, *, seed: int = 0) -> list[CaseReport]:
    """Every case, ``examples`` inputs each, on a fresh stack."""
    with fuzz_stack() as stack:
        return [fuzz_case(stack, case, examples=examples, seed=seed) for case in CASES]


def table(reports: list[CaseReport]) -> str:
    """A Markdown table, one row per key, a row of totals, then the inputs per category."""
    head = "| key | tried | refused | accepted | unclear | answering after | state kept | slowest |"
    lines = [head, "|---|---|---|---|---|---|---|---|"]
    for r in reports:
        after, kept = ("yes" if ok else "NO" for ok in (r.answering_after, r.state_unchanged))
        counts = f"{r.tried} | {r.refused} | {r.accepted} | {r.unclear}"
        lines.append(f"| `{r.key}` | {counts} | {after} | {kept} | {r.slowest_secs:.2f} s |")
    total = Counter[str]()
    by_category = Counter[str]()
    for r in reports:
        total.update(tried=r.tried, refused=r.refused, accepted=r.accepted, unclear=r.unclear)
        by_category.update(r.categories)
    counts = " | ".join(str(total[k]) for k in ("tried", "refused", "accepted", "unclear"))
    n = len(reports)
    answering = sum(r.answering_after for r in reports)
    unchanged = sum(r.state_unchanged for r in reports)
    slowest = max((r.slowest_secs for r in reports), default=0.0)
    lines.append(f"| all | {counts} | {answering} of {n} | {unchanged} of {n} | {slowest:.2f} s |")
    lines.append("")
    lines.append("inputs by category: " + ", ".join(f"{c} {k}" for c, k in by_category.items()))
    failures = [f"  {r.key}: {f}" for r in reports for f in r.failures]
    return "\n".join(lines + (["failures:", *failures] if failures else []))


def summary(reports: list[CaseReport]) -> dict[str, Any]:
    """The reports as JSON data."""
    return {"cases": [dataclasses.asdict(r) for r in reports], "ok": all(r.ok for r in reports)}


def _error_code(answer: tuple[bool, bytes]) -> str:
    try:
        return msgspec.json.decode(answer[1], type=ErrorReply).error
    except (msgspec.DecodeError, msgspec.ValidationError):
        return ""
