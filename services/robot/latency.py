"""The robot's record of traced arm commands: how long each hop from frame to command took.

Immediate imitation's commands carry their stamps (``ArmTrace``); the robot adds when the command
reached its handler and when it accepted it, keeps the last :data:`WINDOW_COMMANDS` and reports
them in ``health/robot`` (``arm_latency``). Pure Python: the robot's laptop has no numpy.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Sequence

from shared.messages import ArmLatency, ArmTrace, LatencyStats
from shared.messages.latency import ARM_HOPS, LINK_WAIT

#: Commands kept: over 3 minutes of a full-rate arm link (21 commands a second).
WINDOW_COMMANDS = 4096
#: A hop may look this much negative when it crosses machines whose clocks differ (NTP keeps
#: them within milliseconds); a trace with a hop further back is not a trace of this command.
MAX_CLOCK_SKEW_SECS = 1.0
#: A frame older than this when its command was accepted is not immediate imitation.
MAX_TRACE_SECS = 10.0


def quantile(sorted_values: Sequence[float], q: float) -> float:
    """The ``q`` quantile (0..1) of ascending ``sorted_values``, linear between ranks.

    Raises:
        ValueError: when there are no values or ``q`` is outside 0..1.
    """
    if not sorted_values or not 0.0 <= q <= 1.0:
        raise ValueError("need at least one value and 0 <= q <= 1")
    position = q * (len(sorted_values) - 1)
    low = math.floor(position)
    high = min(low + 1, len(sorted_values) - 1)
    return sorted_values[low] + (sorted_values[high] - sorted_values[low]) * (position - low)


def stats_ms(durations_secs: Sequence[float]) -> LatencyStats:
    """p50, p99, max and mean of ``durations_secs``, in milliseconds (at least one value)."""
    ordered = sorted(durations_secs)
    return LatencyStats(
        p50_ms=1e3 * quantile(ordered, 0.5),
        p99_ms=1e3 * quantile(ordered, 0.99),
        max_ms=1e3 * ordered[-1],
        mean_ms=1e3 * sum(ordered) / len(ordered),
    )


def hop_secs(trace: ArmTrace, robot_received_t: float, accepted_t: float) -> dict[str, float]:
    """Each hop of :data:`~shared.messages.latency.ARM_HOPS` of one command, seconds."""
    stamps = {
        "captured_t": trace.captured_t,
        "published_t": trace.published_t,
        "received_t": trace.received_t,
        "solved_t": trace.solved_t,
        "sendable_t": trace.sent_t if trace.sendable_t is None else trace.sendable_t,
        "sent_t": trace.sent_t,
        "robot_received_t": robot_received_t,
        "accepted_t": accepted_t,
    }
    return {name: stamps[end] - stamps[start] for name, start, end in ARM_HOPS}


class ArmLatencyLog:
    """The hops of the last traced arm commands; thread-safe."""

    def __init__(self, window: int = WINDOW_COMMANDS) -> None:
        """Keep at most ``window`` commands, the oldest dropped first."""
        self._hops: deque[dict[str, float]] = deque(maxlen=window)
        self._lock = threading.Lock()
        self.skipped = 0

    def record(self, trace: ArmTrace, robot_received_t: float, accepted_t: float) -> bool:
        """One accepted command: its trace, when it reached the handler and when accepted.

        A trace whose stamps cannot be this command's (a hop going back in time beyond clock
        skew, or a frame older than :data:`MAX_TRACE_SECS`) is counted as skipped, not kept:
        any client may send one, and it would distort the window's figures for thousands of
        commands. Returns whether it was kept.
        """
        hops = hop_secs(trace, robot_received_t, accepted_t)
        plausible = min(hops.values()) >= -MAX_CLOCK_SKEW_SECS and (
            0.0 <= accepted_t - trace.captured_t <= MAX_TRACE_SECS
        )
        with self._lock:
            if plausible:
                self._hops.append(hops)
            else:
                self.skipped += 1
        return plausible

    def summary(self) -> ArmLatency | None:
        """The window's hops, total and total without the link wait; None before a command."""
        with self._lock:
            rows = list(self._hops)
        if not rows:
            return None
        totals = [sum(row.values()) for row in rows]
        return ArmLatency(
            commands=len(rows),
            skipped=self.skipped,
            hops={name: stats_ms([row[name] for row in rows]) for name, _, _ in ARM_HOPS},
            total=stats_ms(totals),
            without_link_wait=stats_ms(
                [total - row[LINK_WAIT] for total, row in zip(totals, rows, strict=True)]
            ),
        )
