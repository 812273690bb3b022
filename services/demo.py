"""``imitate demo``: the paper's stages end to end, on embedded defaults, over Zenoh only.

It starts the whole stack as ``imitate up`` does (an embedded router on a free port, every
service in its own process, the robot simulator) and then, as any Zenoh client could:

1. watches immediate imitation: vision's demo source renders a demonstrator writing a letter,
   the schema makes the simulated arm follow the hand (``percept/target`` -> ``robot/cmd/arm``);
2. checks the body schema: FK -> IK -> FK round trips through ``schema/fk`` and ``schema/ik``
   (``demo_schema``);
3. teaches the library synthetic letters by several writers (``library/learn``), classifies the
   hand path it saw (``library/classify``) and performs the template's unique representation
   with the arm (deferred imitation: ``library/templates`` -> ``schema/path`` -> ``robot/cmd/arm``);
4. imitates actions on objects (the door; ``demo_actions``, ``demo_door``);
5. runs the paper's experiments, short (``demo_experiments``: Table 2, Figures 8-9).

It prints a short summary and writes a Rerun recording (``DIR/<process>.rrd``, one recording id,
with the viewer's layout in ``demo.rrd``, ``demo_blueprint``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from services.demo_actions import actions_stage
from services.demo_blueprint import send_blueprint
from services.demo_client import Client, DemoError
from services.demo_door import door_stage
from services.demo_experiments import Videos, experiments_stage
from services.demo_library import perform_on_arm, teach_letters
from services.demo_schema import schema_stage
from services.demo_stack import Stack, StackError, demo_stack
from services.demo_watch import TargetWatch
from services.registry import available_services
from services.schema.config import FitConfig
from services.schema.loader import load_description
from services.schema.path import fit_path_to_workspace
from services.vision.letters import LETTERS
from shared import keys
from shared.messages import RobotState
from shared.session import open_session

#: Demonstrations vision plays before it stops publishing (the arm is then free for the rest).
LOOPS = 4


@dataclass
class DemoConfig:
    """What the demo does."""

    # Rerun sink of every process: off | save:DIR | connect[:URL] | serve.
    rerun: str = "save:imitate-demo"
    # Library database folder; a temporary one when None.
    data_dir: Path | None = None
    # FK -> IK -> FK round trips of the body-schema stage.
    ik_trials: int = 100
    # Synthetic writers each letter is learnt from; two more are classified.
    writers: int = 3
    # The letter the demonstrator writes, and the frames of one demonstration.
    letter: str = "a"
    demo_frames: int = 90
    # Waypoints of the deferred performance sent to the arm.
    perform_waypoints: int = 24
    # Run the short experiments (Table 2, Figures 8-9) at the end.
    experiments: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        if self.letter not in LETTERS:
            raise ValueError(f"letter must be one of {', '.join(LETTERS)}, got {self.letter!r}")
        if self.demo_frames < 30 or self.ik_trials < 1 or self.writers < 1:
            raise ValueError("need demo_frames >= 30, ik_trials >= 1 and writers >= 1")


@dataclass
class DemoSummary:
    """What the demo measured, line by line."""

    lines: list[str] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    values: dict[str, Any] = field(default_factory=dict)

    def add(self, text: str) -> None:
        """Add one line and print it at once (the demo takes a while)."""
        self.lines.append(text)
        print(text, flush=True)

    def fail(self, text: str) -> None:
        """Record a stage that did not work."""
        self.failures.append(text)
        self.add(f"  FAILED: {text}")


#: What the demo says it will do, before it starts.
OPENING = (
    "imitate demo: starts the stack (router, robot simulator, schema, library, planner, vision) "
    "on a free port, then over Zenoh: the arm follows a rendered demonstrator's hand, FK->IK->FK "
    "checks, the library learns and recognises letters and the arm performs one, the planner "
    "learns and opens the door, and the paper's Table 2 and Figures 8-9 run short through "
    "vision (a few minutes)"
)


def run_demo(cfg: DemoConfig) -> DemoSummary:
    """Start a stack, run every stage, stop the stack; return the summary."""
    summary = DemoSummary()
    summary.add(OPENING)
    started = time.monotonic()
    summary.values["started"] = started
    videos = Videos() if cfg.experiments and "library" in available_services() else None
    # The demonstration plays once every other service is up, so none of them misses it.
    others = [name for name in available_services() if name != "vision"]
    vision_args = [
        "--num-frames",
        str(LOOPS * cfg.demo_frames),
        "--cfg",
        f"demo_letter:{cfg.letter}",
        "--cfg",
        f"demo_frames:{cfg.demo_frames}",
        "--cfg",
        f"start_after:{','.join(others)}",
    ]
    try:
        with demo_stack(
            rerun=cfg.rerun,
            data_dir=cfg.data_dir,
            vision_args=vision_args,
        ) as stack:
            send_blueprint(cfg.rerun)
            took = time.monotonic() - started
            summary.add(
                f"stack up on {stack.endpoint} in {took:.0f} s: {', '.join(stack.services)}"
            )
            with open_session(stack.zenoh_cfg) as session:
                try:
                    _stages(Client(session), cfg, summary, stack=stack, videos=videos)
                finally:
                    if "watch" in summary.values:
                        summary.values.pop("watch").close()
    except StackError as exc:
        summary.fail(str(exc))
    finally:
        if videos is not None:
            videos.close()
    if cfg.rerun.startswith("save:"):
        summary.add(f"Rerun recording: rerun {cfg.rerun[5:]}/*.rrd")
    return summary


def _stages(
    client: Client, cfg: DemoConfig, summary: DemoSummary, *, stack: Stack, videos: Videos | None
) -> None:
    stages: list[tuple[str, Callable[[], None]]] = [
        ("immediate imitation", lambda: _watch(client, cfg, summary)),
        ("body schema", lambda: _schema(client, cfg, summary)),
    ]
    if "library" in available_services():
        stages += [
            ("movement library", lambda: _learn(client, cfg, summary)),
            ("recognition and deferred imitation", lambda: _recognise(client, cfg, summary)),
        ]
    if {"planner", "vision"} <= set(available_services()):
        stages.append(("imitation of actions on objects", lambda: _objects(client, summary, stack)))
    if videos is not None and "robot" in stack.services:
        stages.append(
            (
                "the paper's experiments, short",
                lambda: _experiments(client, summary, stack, videos=videos),
            )
        )
    for k, (name, stage) in enumerate(stages, start=1):
        elapsed = time.monotonic() - summary.values["started"]
        summary.add(f"== [{k}/{len(stages)}, {elapsed:.0f} s] {name}")
        try:
            stage()
        except (DemoError, RuntimeError) as exc:
            summary.fail(f"{name}: {exc}")


def _experiments(client: Client, summary: DemoSummary, stack: Stack, *, videos: Videos) -> None:
    summary.values["experiments"] = experiments_stage(
        client, stack.zenoh_cfg, summary.add, videos=videos
    )


def _objects(client: Client, summary: DemoSummary, stack: Stack) -> None:
    actions_stage(client, summary.add, DemoError)
    door_stage(client, summary.add, DemoError, zenoh_cfg=stack.zenoh_cfg, truth=stack.truth)


def _watch(client: Client, cfg: DemoConfig, summary: DemoSummary) -> None:
    """Collect one whole demonstration from percept/target, and the arm following it."""
    loop = cfg.demo_frames
    watch = TargetWatch(client.session, loop=loop, total=LOOPS * loop)
    summary.values["watch"] = watch
    if not watch.whole.wait(LOOPS * loop / 30.0 + 20.0) or watch.start is None:
        raise DemoError(f"saw {len(watch.targets)} targets, not one whole demonstration")
    path = [watch.targets[s] for s in range(watch.start, watch.start + loop) if s in watch.targets]
    summary.values["observed_path"] = path
    states = list(watch.states)
    moved = _joint_travel_rad(states)
    summary.add(f"  vision: one demonstration of {len(path)} frames kept from percept/target")
    connected = bool(states) and states[-1].connected
    summary.add(
        f"  robot: {len(states)} robot/state messages, connected={connected}, "
        f"arm joints travelled {moved:.2f} rad following the hand"
    )
    if not connected:
        raise DemoError("the robot simulator never reported connected")


def _joint_travel_rad(states: list[RobotState]) -> float:
    if len(states) < 2:
        return 0.0
    joints = np.asarray([s.joints_rad for s in states])
    return float(np.abs(np.diff(joints, axis=0)).sum())


def _schema(client: Client, cfg: DemoConfig, summary: DemoSummary) -> None:
    """FK -> IK -> FK round trips over Zenoh from random joint configurations."""
    summary.values["ik_success"] = schema_stage(
        client, summary.add, trials=cfg.ik_trials, seed=cfg.seed
    )


def _learn(client: Client, cfg: DemoConfig, summary: DemoSummary) -> None:
    """Teach the library every synthetic letter, then classify unseen writers."""
    right, total, templates = teach_letters(client, writers=cfg.writers)
    summary.values["library_accuracy"] = right / total
    summary.add(
        f"  learnt {len(LETTERS)} letters x {cfg.writers} writers -> {templates} "
        f"templates; unseen writers classified {right}/{total}"
    )


def _recognise(client: Client, cfg: DemoConfig, summary: DemoSummary) -> None:
    """Classify the watched hand path, then perform its template with the arm."""
    path = summary.values.get("observed_path")
    if not path:
        raise DemoError("no demonstration was watched")
    # The arm's y points left and the camera's u right: (-y, z) is the letter as seen.
    points = [[-pose[1], pose[2]] for pose in path]
    reply = client.ask(keys.LIBRARY_CLASSIFY, {"points": points})
    label = reply["label"]
    summary.values["recognised"] = label
    summary.add(
        f"  the demonstrator wrote {cfg.letter!r}; the library says {label!r} "
        f"(novel={reply['novel']})"
    )
    if label is None:
        raise DemoError("the watched movement was not recognised")
    watch = summary.values.get("watch")
    if watch is not None:
        # Immediate imitation commands the arm until vision's last demonstration has played.
        watch.finished.wait(LOOPS * cfg.demo_frames / 30.0 + 10.0)
    template = client.ask(keys.library_template(label))["templates"][0]["path"]
    # Placing the letter in the workspace is the schema's pure function, run here on the
    # default arm (the stack's schema serves it too).
    fitted = fit_path_to_workspace(load_description(), template, FitConfig(mirror=True))
    plan = client.ask(keys.SCHEMA_PATH, {"path": fitted.points_m.tolist()})
    joints = plan["joints"]
    step = max(1, len(joints) // cfg.perform_waypoints)
    waypoints = list(range(0, len(joints), step))
    errors = perform_on_arm(client, [joints[i] for i in waypoints])
    planned = fitted.points_m[waypoints]
    achieved_m = [math.dist(a, b) for a, b in zip(errors, planned.tolist(), strict=True)]
    summary.values["perform_error_m"] = achieved_m
    summary.add(
        f"  performed {label!r} with the arm: {len(waypoints)} of {len(joints)} planned waypoints "
        f"(all reachable: {all(plan['reached'])}); tool within "
        f"{1000 * float(np.median(achieved_m)):.1f} mm (median) of the plan"
    )
