"""``imitate serve vision`` (or ``python -m services.vision``): the body percept service."""

from __future__ import annotations

import argparse
import sys
import threading
from dataclasses import replace

from services.vision.config import VisionServiceConfig
from services.vision.node import run
from shared import keys
from shared.cli import add_common_args, service_config, zenoh_config
from shared.service import run_main


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of the vision service's flags."""
    parser = argparse.ArgumentParser(
        prog="imitate serve vision",
        description="Watch a demonstrator and publish percept/markers, percept/demonstrator, "
        "percept/target and percept/objects per frame.",
    )
    parser.add_argument(
        "--source",
        help="demo (default: a rendered demonstration), a camera index, a video, an image "
        f"folder, a stream URL, or zenoh:KEY (frames on KEY; zenoh: = {keys.ROBOT_CAMERA})",
    )
    parser.add_argument("--num-frames", type=int, help="stop publishing after this many frames")
    add_common_args(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the vision service with ``argv``; return the exit code."""
    args = build_parser().parse_args(argv)

    def body(stop: threading.Event) -> None:
        cfg = service_config(VisionServiceConfig, args, service="vision")
        if args.source is not None:
            cfg = replace(cfg, source=args.source)
        run(
            cfg,
            zenoh_config(args),
            rerun=args.rerun,
            stop=stop,
            duration_secs=args.duration_secs,
            num_frames=args.num_frames,
        )

    return run_main("vision", args, body)


if __name__ == "__main__":
    sys.exit(main())
