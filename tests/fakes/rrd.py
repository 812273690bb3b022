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


def blueprint_views(path: Path) -> set[tuple[str, str, str]]:
    """Return (view kind, name, origin) of every view in the ``.rrd``'s blueprints."""
    reader = rrc.RrdReader(str(path))
    views = set()
    for store in reader.blueprints():
        for chunk in reader.stream(store=store):
            batch = chunk.to_record_batch()
            names = batch.schema.names
            if "ViewBlueprint:class_identifier" not in names:
                continue
            kinds, titles, origins = (
                batch.column(f"ViewBlueprint:{c}").to_pylist()
                for c in ("class_identifier", "display_name", "space_origin")
            )
            rows = zip(kinds, titles, origins, strict=True)
            views |= {(kind[0], name[0], origin[0]) for kind, name, origin in rows}
    return views
