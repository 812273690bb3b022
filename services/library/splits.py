"""Which part of each data set may choose the library's defaults, and which part reports them.

The library's README ("Tuning and reporting data") gives the history: the defaults of
services/library/config.py were chosen on all of ``chartraj_half`` and on the $1 writers
s02-s11, before any part was kept back. From then on a choice is made on the ``tune`` part only,
and accuracy is reported on the ``report`` part only:

- ``dollar1_unistroke``: by writer, s02-s06 tune, s07-s11 report (s01, the pilot, is in neither;
  every protocol leaves it out).
- ``chartraj_half`` (one writer): by sample, alternating within each letter in the file's order;
  the 1st, 3rd, 5th ... sample of a letter tune, the 2nd, 4th ... report. Alternating rather than
  halving keeps both parts spread over the whole recording session.
- ``pbdlib_letters``: all report; it never chose a default.
"""

from __future__ import annotations

from collections.abc import Sequence

from services.library.samples import Sample

PARTS = ("tune", "report", "all")
TUNE_WRITERS = {"dollar1_unistroke": ("s02", "s03", "s04", "s05", "s06")}
REPORT_WRITERS = {"dollar1_unistroke": ("s07", "s08", "s09", "s10", "s11")}
ALTERNATING = ("chartraj_half",)
REPORT_ONLY = ("pbdlib_letters",)


def part_of(samples: Sequence[Sample], dataset: str | None, part: str) -> list[Sample]:
    """Keep the ``part`` (``"tune"``, ``"report"`` or ``"all"``) of a data set's samples.

    Args:
        samples: the data set's samples in its file's order (the alternation counts in it).
        dataset: the data set's name (shared/datasets.py), or None for a file of no data set.
        part: which part.

    Raises:
        ValueError: an unknown part, or ``tune`` / ``report`` of data with no split defined.
    """
    if part not in PARTS:
        raise ValueError(f"part must be one of {PARTS}, got {part!r}")
    if part == "all":
        return list(samples)
    if dataset in TUNE_WRITERS:
        writers = (TUNE_WRITERS if part == "tune" else REPORT_WRITERS)[dataset]
        return [s for s in samples if s.writer in writers]
    if dataset in ALTERNATING:
        seen: dict[str, int] = {}
        keep = []
        for s in samples:
            k = seen[s.label] = seen.get(s.label, -1) + 1
            if (k % 2 == 1) == (part == "report"):
                keep.append(s)
        return keep
    if dataset in REPORT_ONLY:
        return list(samples) if part == "report" else []
    raise ValueError(
        f"no tuning/reporting split is defined for {dataset or 'a file of no data set'}; "
        "use the whole data (part 'all')"
    )
