"""Constants shared by the RMRC solver and its generated fast path."""

from __future__ import annotations

# The joint-limit barrier's denominator (u - q)(q - l) is floored at this fraction of its centre
# value (r / 2)^2, so the pull stays finite on a limit.
BARRIER_FLOOR = 1e-6
