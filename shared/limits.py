"""The contract's size limits on a request payload, bytes (docs/architecture.md §3.3).

A queryable refuses a payload above its key's limit with ``too_large`` before it decodes it, so
what one request can cost a worker in time and memory is bounded (decoding the worst 8 MiB takes
about a second). Each limit is chosen from the largest legitimate request of its keys, measured,
with margin; the array lengths inside a request are bounded by its message type
(``shared/messages/``).
"""

from __future__ import annotations

#: Every key unless it sets another. The largest request on such a key is an ``actions/plan``
#: whose state and goal are at their type limits (512 values each, 64-character names and
#: words): 146 kB measured; a command, an FK or IK query is under 1 kB.
MAX_REQUEST_BYTES = 1 << 20
#: Keys that take a movement, a path or a demonstration (``library/classify``, ``library/learn``,
#: ``schema/path``, ``actions/learn``): 100 000 three-dimensional points at full float precision,
#: the most ``library/learn`` takes, measured at 6.1 MB (the longest movement of the shipped data
#: sets is 200 points, 3 kB; ``schema/path``'s 20 000 six-value poses are 2.4 MB).
BULK_REQUEST_BYTES = 8 << 20
#: ``library/import`` and ``actions/import``: a library of 156 templates exports 0.9 MB, so one
#: import takes about 2700 templates (a larger library goes in parts: import adds by default).
IMPORT_REQUEST_BYTES = 16 << 20
