"""Reading Rerun recordings back: which entities a ``.rrd`` file holds, under which recording."""

from __future__ import annotations

from pathlib import Path

import rerun.chunk as rrc


def recording_entities(path: Path) -> tuple[set[str], set[str]]:
    """Return (recording ids, entity paths with at least one row) of the ``.rrd`` at ``path``."""
    reader = rrc.RrdReader(str(path))
    ids = {entry.recording_id for entry in reader.recordings()}
    entities = {str(chunk.entity_path) for chunk in reader.stream() if chunk.num_rows}
    return ids, entities
