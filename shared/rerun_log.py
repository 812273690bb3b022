"""The Rerun helper: one application and recording id for every process, four sinks.

Rerun is imported only when a recording is opened, so pure modules and the robot laptop (which
does not install rerun-sdk) never need it. Sinks, as given to ``--rerun``:

- ``off``: no recording (the default of ``imitate serve``).
- ``save:PATH``: write ``PATH`` when it ends in ``.rrd``, else ``PATH/<process>.rrd``; files of one
  stack share the recording id, so ``rerun PATH/*.rrd`` shows them as one recording.
- ``connect`` or ``connect:URL``: stream to a viewer (default ``rerun+http://127.0.0.1:9876/proxy``).
  The SDK buffers while no viewer listens, up to its quota; then it would block the caller, so
  every call goes through a bounded queue of its own (``shared/rerun_queue.py``) and a service
  never blocks on logging: a full queue drops its oldest call and counts it.
- ``serve`` or ``serve:GRPC_PORT:WEB_PORT``: serve gRPC (default port 9876) and the web viewer
  (default http://127.0.0.1:9090) from this process for others to connect to.
"""

from __future__ import annotations

import os
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from shared.rerun_queue import BoundedRecording

if TYPE_CHECKING:
    import rerun as rr

APPLICATION_ID = "imitate"
#: Set by ``imitate up`` so that every process it starts logs into the same recording.
RECORDING_ID_ENV = "IMITATE_RECORDING_ID"
DEFAULT_VIEWER_URL = "rerun+http://127.0.0.1:9876/proxy"
#: The ports ``serve`` uses unless told: Rerun's own defaults for gRPC and the web viewer.
GRPC_PORT = 9876
WEB_VIEWER_PORT = 9090


@dataclass(frozen=True)
class RerunSink:
    """A parsed ``--rerun`` value."""

    kind: str
    target: str = ""

    @classmethod
    def parse(cls, text: str) -> RerunSink:
        """Parse ``off``, ``save:PATH``, ``connect[:URL]`` or ``serve[:GRPC_PORT:WEB_PORT]``."""
        kind, _, target = text.partition(":")
        kind = kind.strip().lower()
        if kind in ("off", "serve") and not target:
            return cls(kind)
        if kind == "serve" and _ports(target) is not None:
            return cls(kind, target)
        if kind == "save" and target:
            return cls(kind, target)
        if kind == "connect":
            return cls(kind, target or DEFAULT_VIEWER_URL)
        raise ValueError(
            "--rerun takes off, save:PATH, connect[:URL] or serve[:GRPC_PORT:WEB_PORT], "
            f"got {text!r}"
        )

    def __str__(self) -> str:
        return f"{self.kind}:{self.target}" if self.target else self.kind

    @property
    def ports(self) -> tuple[int, int]:
        """(gRPC, web viewer) ports of a ``serve`` sink."""
        return _ports(self.target) or (GRPC_PORT, WEB_VIEWER_PORT)


def _ports(text: str) -> tuple[int, int] | None:
    grpc, _, web = text.partition(":")
    if not (grpc.isdigit() and web.isdigit()):
        return None
    ports = int(grpc), int(web)
    return ports if all(0 < p < 65536 for p in ports) and ports[0] != ports[1] else None


def web_viewer_url(web_port: int = WEB_VIEWER_PORT) -> str:
    """The page to open in a browser for the web viewer ``serve`` hosts (it shows the stack)."""
    return f"http://127.0.0.1:{web_port}"


def recording_id() -> str:
    """Return the stack's recording id, making one for this process if none was handed down."""
    rid = os.environ.get(RECORDING_ID_ENV)
    if not rid:
        rid = str(uuid.uuid4())
        os.environ[RECORDING_ID_ENV] = rid
    return rid


def save_path(sink: RerunSink, process: str) -> Path:
    """Return the file a ``save`` sink writes for ``process``."""
    path = Path(sink.target)
    return path if path.suffix == ".rrd" else path / f"{process}.rrd"


def open_recording(sink: RerunSink | str, *, process: str) -> BoundedRecording | None:
    """Open the recording of ``process`` for ``sink``; None when the sink is ``off``.

    Its ``log`` never waits for the sink (see :class:`~shared.rerun_queue.BoundedRecording`);
    report its :meth:`~shared.rerun_queue.BoundedRecording.stats` in the service's health.
    """
    if isinstance(sink, str):
        sink = RerunSink.parse(sink)
    if sink.kind == "off":
        return None
    import rerun as rr  # lazy: rerun is optional for most processes

    stream = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id(), make_default=False)
    if sink.kind == "save":
        path = save_path(sink, process)
        path.parent.mkdir(parents=True, exist_ok=True)
        stream.save(path)
    elif sink.kind == "connect":
        stream.connect_grpc(sink.target)
    else:
        serve(stream, sink.ports)
    return BoundedRecording(stream, name=f"rerun/{process}")


def serve(stream: rr.RecordingStream, ports: tuple[int, int] = (GRPC_PORT, WEB_VIEWER_PORT)) -> str:
    """Serve ``stream`` over gRPC and the web viewer on ``ports``; return the gRPC URL.

    ``ports`` is (gRPC, web viewer); the viewer answers at :func:`web_viewer_url` on return.
    """
    import rerun as rr  # lazy: rerun is optional for most processes

    grpc_port, web_port = ports
    url: str = stream.serve_grpc(grpc_port=grpc_port)
    rr.serve_web_viewer(web_port=web_port, connect_to=url, open_browser=False)
    return url
