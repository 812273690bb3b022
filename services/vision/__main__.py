"""``imitate serve vision`` (or ``python -m services.vision``): the body percept service."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping
from dataclasses import replace

from services.vision.config import VisionServiceConfig
from services.vision.node import run
from shared import keys
from shared.service import ServiceEntry

DESCRIPTION = (
    "Watch a demonstrator and publish percept/markers, percept/demonstrator, percept/target and "
    "percept/objects per frame."
)


class VisionEntry(ServiceEntry[VisionServiceConfig]):
    """The vision service's flags: ``--source`` and ``--num-frames``."""

    def add_flags(self, parser: argparse.ArgumentParser) -> None:
        """Add ``--source`` and ``--num-frames``."""
        parser.add_argument(
            "--source",
            help="demo (default: a rendered demonstration), a camera index, a video, an image "
            f"folder, a stream URL, or zenoh:KEY (frames on KEY; zenoh: = {keys.ROBOT_CAMERA})",
        )
        parser.add_argument("--num-frames", type=int, help="stop publishing after this many frames")

    def configure(self, cfg: VisionServiceConfig, args: argparse.Namespace) -> VisionServiceConfig:
        """Return ``cfg`` with ``--source`` as its frame source."""
        return cfg if args.source is None else replace(cfg, source=args.source)

    def run_args(self, args: argparse.Namespace) -> Mapping[str, object]:
        """Return ``num_frames`` for ``run``, from ``--num-frames``."""
        return {"num_frames": args.num_frames}


ENTRY = VisionEntry("vision", VisionServiceConfig, run, description=DESCRIPTION)
build_parser = ENTRY.build_parser
main = ENTRY.main

if __name__ == "__main__":
    sys.exit(main())
