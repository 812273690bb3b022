"""``imitate vision track|calibrate|render|check``: the percept without Zenoh, for scripts."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from services.vision.config import VisionConfig


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate vision ...`` to the ``imitate`` parser."""
    vision = sub.add_parser(
        "vision", help="the body percept without Zenoh: track, calibrate, render, render-door"
    )
    cmds = vision.add_subparsers(title="vision commands", metavar="COMMAND", required=True)
    track = cmds.add_parser(
        "track", help="print one JSON line per frame (markers, demonstrator, target, objects)"
    )
    track.add_argument("source", help="camera index, video file, image folder, image or URL")
    track.add_argument("--json", action="store_true", help="JSON lines (the only output format)")
    track.add_argument("--num-frames", type=int, help="stop after this many frames")
    track.add_argument("--ranges", type=Path, help="colour ranges from `imitate vision calibrate`")
    track.set_defaults(func=_track)
    calib = cmds.add_parser(
        "calibrate", help="learn the marker colour ranges from a frame and the markers' positions"
    )
    calib.add_argument("frame", type=Path, help="an image showing the markers")
    calib.add_argument("positions", type=Path, help='JSON {"head": [u, v], "wrist": [u, v], ...}')
    calib.add_argument("--out", type=Path, help="write the ranges here (default: stdout)")
    calib.set_defaults(func=_calibrate)
    render = cmds.add_parser("render", help="render a demonstration video and its ground truth")
    render.add_argument("out", type=Path, help="video file (.mp4 with mp4v, .avi with MJPG)")
    render.add_argument("--letter", default="a", help="synthetic letter to write (default a)")
    render.add_argument("--writer", type=int, default=1, help="synthetic writer (default 1)")
    render.add_argument("--num-frames", type=int, default=90, help="frames (default 90)")
    render.add_argument("--seed", type=int, default=0, help="scene seed (default 0)")
    render.set_defaults(func=_render)
    door = cmds.add_parser(
        "render-door",
        help="render the door demonstration (walk to a fridge, open its door) and its truth",
    )
    door.add_argument("out", type=Path, help="video file (.mp4 with mp4v, .avi with MJPG)")
    door.add_argument("--seed", type=int, default=0, help="scene seed (default 0)")
    door.set_defaults(func=_render_door)
    check = cmds.add_parser(
        "check", help="per-marker errors, misses and confident mistakes under camera conditions"
    )
    check.add_argument(
        "--condition",
        action="append",
        help="plain, clutter, drift, blur, noise_jpeg, occlusion, distractors (repeat; all)",
    )
    check.add_argument("--seeds", default="0,1,2", help="comma-separated seeds (default 0,1,2)")
    check.add_argument("--num-frames", type=int, default=120, help="frames a seed (default 120)")
    check.add_argument("--ranges", type=Path, help="colour ranges from `imitate vision calibrate`")
    check.add_argument("--json", action="store_true", help="one JSON line per condition")
    check.set_defaults(func=_check)


def _config(ranges: Path | None) -> VisionConfig:
    cfg = VisionConfig()
    if ranges is None:
        return cfg
    import dataclasses

    from services.vision.calibrate import apply_ranges, load_marker_area, load_ranges

    cfg = apply_ranges(cfg, load_ranges(ranges))
    area = load_marker_area(ranges)
    if area is None:
        return cfg
    return dataclasses.replace(cfg, detector=dataclasses.replace(cfg.detector, marker_area_px=area))


def _track(args: argparse.Namespace) -> int:
    from services.vision.pipeline import track  # keeps `imitate --help` fast
    from services.vision.sources import SourceError

    source: str | int = int(args.source) if args.source.isdigit() else args.source
    try:
        for result in track(source, _config(args.ranges), num_frames=args.num_frames):
            print(json.dumps(result.to_dict()), flush=True)
    except SourceError as exc:
        print(f"imitate vision track: {exc}", file=sys.stderr)
        return 1
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    from services.vision.calibrate import calibrate_files

    try:
        result = calibrate_files(args.frame, args.positions)
    except (OSError, ValueError) as exc:
        print(f"imitate vision calibrate: {exc}", file=sys.stderr)
        return 1
    text = json.dumps(result.to_json(), indent=2)
    if args.out is None:
        print(text)
    else:
        args.out.write_text(text + "\n")
    return 0


def _render(args: argparse.Namespace) -> int:
    from services.vision.letters import write_letter
    from services.vision.media import render_video
    from services.vision.render import RenderConfig

    try:
        path = tuple(map(tuple, write_letter(args.letter, writer=args.writer)))
    except KeyError as exc:
        print(f"imitate vision render: {exc.args[0]}", file=sys.stderr)
        return 1
    fourcc = "MJPG" if args.out.suffix == ".avi" else "mp4v"
    cfg = RenderConfig(num_frames=args.num_frames, seed=args.seed, path=path)
    render_video(args.out, cfg, fourcc=fourcc)
    print(f"wrote {args.out} and {args.out}.truth.json")
    return 0


def _render_door(args: argparse.Namespace) -> int:
    from services.vision.door import DoorConfig  # keeps `imitate --help` fast
    from services.vision.media import render_door_video

    fourcc = "MJPG" if args.out.suffix == ".avi" else "mp4v"
    truth = render_door_video(args.out, DoorConfig(seed=args.seed), fourcc=fourcc)
    fps = truth.truth.fps
    phases = ", ".join(f"{name} {first / fps:.2f}s" for name, (first, _) in truth.spans.items())
    print(f"wrote {args.out} ({len(truth.phases)} frames) and {args.out}.truth.json")
    print(f"phases from: {phases}; door opened to {max(truth.door_angle_rad):.2f} rad")
    return 0


def _check(args: argparse.Namespace) -> int:
    from services.vision.check import check_condition, format_table
    from services.vision.conditions import CONDITIONS

    names = args.condition or list(CONDITIONS)
    unknown = [n for n in names if n not in CONDITIONS]
    if unknown:
        print(
            f"imitate vision check: no condition {unknown[0]!r}; have {', '.join(CONDITIONS)}",
            file=sys.stderr,
        )
        return 1
    seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    scores = []
    for name in names:
        score = check_condition(
            name, seeds=seeds, num_frames=args.num_frames, cfg=_config(args.ranges)
        )
        scores.append(score)
        if args.json:
            print(json.dumps(score.to_json()), flush=True)
    if not args.json:
        print(format_table(scores))
    return 0
