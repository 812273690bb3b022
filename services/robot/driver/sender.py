"""What reaches the wire: actions -> clamped frames on the current link.

The driver's arm and base rules: only joints whose target changed are sent; arm moves are held
while the servos settle after power-on, and a `Hold` tells the caller when they reached the
link or were dropped (a new session, a stop); STOP cancels queued motion; motion commands arm
the base command watchdog. Not thread-safe on its own: the driver calls it under its lock.
"""

from __future__ import annotations

import logging
import threading
import time

from services.robot.config import PioneerConfig
from services.robot.driver import action_frames as cmds
from services.robot.driver.connect import SETTLE_MARGIN_SECS
from services.robot.driver.link import Link
from services.robot.driver.state import StateTracker
from services.robot.driver.timers import BaseWatchdog
from services.robot.interface import (
    Action,
    ArmCommand,
    ArmModeCommand,
    BaseCommand,
    GripperCommand,
    HeadingCommand,
    MoveCommand,
    StopCommand,
    WheelsCommand,
)
from services.robot.protocol.arcos import Cmd, command
from services.robot.protocol.units import JointCalibration

log = logging.getLogger(__name__)

# After ARM_INIT the firmware ignores arm moves for about 700 ms (docs/arcos.md §5.2); wait a
# bit longer.
ARM_INIT_SECS = 0.8
_ARM_MODES = {
    "init": ((Cmd.ARM_INIT, None), (Cmd.ARM_STATUS, 2), (Cmd.ARM_INFO, None)),
    "home": ((Cmd.ARM_HOME, 0xFF),),
    "park": ((Cmd.ARM_PARK, None),),
    "power_on": ((Cmd.ARM_POWER, 1),),
}


class DeviceUnavailableError(RuntimeError):
    """The connected robot does not have the device a command is for; the message says why."""


class ArmUnavailableError(DeviceUnavailableError):
    """The robot reported no Pioneer Arm, so arm and finger commands cannot be sent."""


class GripperUnavailableError(DeviceUnavailableError):
    """The robot says it has no paddle gripper, so gripper commands cannot be sent."""


class NotSentError(RuntimeError):
    """A held command was dropped before it reached the link; the message says why."""


class Hold:
    """Arm moves held while the servos settle: `done` once they reached the link or were dropped."""

    def __init__(self) -> None:
        """Pending."""
        self.done = threading.Event()
        # Why the moves were dropped; None once they were sent.
        self.dropped: str | None = None

    def finish(self, dropped: str | None = None) -> None:
        """Sent (dropped None) or dropped for the reason given."""
        self.dropped = dropped
        self.done.set()


Sent = tuple[Action, Hold | None]


class CommandSender:
    """Turns actions into frames on the attached link."""

    def __init__(self, cfg: PioneerConfig, tracker: StateTracker) -> None:
        """Detached until `attach`."""
        self.cfg = cfg
        self.tracker = tracker
        self.watchdog = BaseWatchdog(cfg.watchdog_timeout_secs)
        self.watchdog_trips = 0
        self._link: Link | None = None
        self._sent_ticks: dict[int, int] = {}
        self._deferred: dict[int, int] = {}
        self._hold: Hold | None = None
        self._settled_at = 0.0

    def attach(
        self, link: Link | None, *, settle_secs: float = 0.0, why: str = "the session ended"
    ) -> None:
        """A new link (or None): forget what was sent on the old one, drop what was held."""
        self._drop_held(why)
        self._link = link
        self._sent_ticks.clear()
        self.watchdog.disarm()
        self._settled_at = time.monotonic() + settle_secs

    def settled(self, now_secs: float) -> bool:
        """The arm's servos finished settling after power-on."""
        return now_secs >= self._settled_at

    def settle_left_secs(self, now_secs: float) -> float:
        """Time until the servos have settled, seconds (0 when they have)."""
        return max(0.0, self._settled_at - now_secs)

    def drop_hold(self, hold: Hold, why: str) -> None:
        """Drop `hold`'s moves unless they were sent meanwhile."""
        if self._hold is hold:
            self._drop_held(why)

    def _drop_held(self, why: str) -> None:
        # The held ticks never reached the wire: the next command for those joints must go out.
        for joint in self._deferred:
            self._sent_ticks.pop(joint, None)
        self._deferred.clear()
        if self._hold is not None:
            self._hold.finish(why)
            self._hold = None

    def joint_limits_rad(self) -> cmds.Limits:
        """Configured limits intersected with the ARMINFO tick range."""
        return cmds.effective_joint_limits(self.cfg, self.tracker.calibration)

    def send(self, action: Action) -> Sent:
        """Clamp and queue; returns what was sent and, for arm moves held back, their `Hold`."""
        if isinstance(action, ArmCommand):
            return self._arm(action)
        if isinstance(action, GripperCommand):
            return self._gripper(action)
        if isinstance(action, StopCommand):
            return self._stop(action), None
        if isinstance(action, ArmModeCommand):
            return self._arm_mode(action), None
        if isinstance(action, BaseCommand | WheelsCommand | HeadingCommand | MoveCommand):
            sent, frames, moving = cmds.base_frames(action, self.cfg, self.tracker.params)
            self.watchdog.command(moving, time.monotonic())
            self._submit(frames)
            return sent, None
        raise TypeError(f"unknown action {type(action).__name__}; send one of robot.Action")

    def tick(self, now_secs: float) -> None:
        """Supervisor: run the base watchdog and release arm moves held while settling."""
        link = self._link
        if link is None:
            return
        if self.watchdog.expired(now_secs):
            self.watchdog_trips += 1
            self.watchdog.disarm()
            link.cancel("base")
            link.send(command(Cmd.STOP), urgent=True)
            log.warning(
                "no base command for %.2f s while moving: stopped", self.watchdog.timeout_secs
            )
        arm = self.tracker.arm
        if self._deferred and self.settled(now_secs) and arm is not None and arm.power:
            self._submit([cmds.arm_pos(j, t) for j, t in self._deferred.items()])
            self._deferred.clear()
            if self._hold is not None:
                self._hold.finish()
                self._hold = None

    def _submit(self, frames: list[cmds.Outgoing]) -> None:
        link = self._link
        if link is None:
            return
        # Urgent frames go to the front one by one, so submit them last-first to keep order.
        for o in reversed([o for o in frames if o.urgent]):
            link.send(o.frame, urgent=True)
        for o in frames:
            if not o.urgent:
                link.send(o.frame, key=o.key)

    def _calibration(self) -> tuple[JointCalibration, ...]:
        cals = self.tracker.calibration
        if cals is None:
            info = self.tracker.arm_info
            said = "no ARMINFO" if info is None else f"an ARMINFO of {len(info.joints)} joints"
            raise ArmUnavailableError(
                f"the robot sent {said} this session, so it has no Pioneer Arm to command; "
                "connect the arm controller and send ARM_INIT, or do not send arm commands"
            )
        return cals

    def _arm(self, action: ArmCommand) -> Sent:
        sent, ticks = cmds.clamp_arm(action, self._calibration(), self.joint_limits_rad())
        return sent, self._joints({j + 1: t for j, t in enumerate(ticks)})

    def _joints(self, ticks: dict[int, int]) -> Hold | None:
        """Send only joints whose target changed; hold them while the servos settle."""
        resend = self.cfg.send_unchanged_joints
        changed = {j: t for j, t in ticks.items() if resend or self._sent_ticks.get(j) != t}
        self._sent_ticks.update(changed)
        if not self.settled(time.monotonic()):
            self._deferred.update(changed)
            if not self._deferred:
                return None
            if self._hold is None:
                self._hold = Hold()
            return self._hold
        self._submit([cmds.arm_pos(j, t) for j, t in changed.items()])
        return None

    def _gripper(self, action: GripperCommand) -> Sent:
        if self.cfg.gripper == "paddle":
            if self.tracker.has_gripper is False:
                raise GripperUnavailableError(
                    "the robot's CONFIGpac says it has no gripper (HasGripper 0), so the paddle "
                    "gripper (robot.gripper = 'paddle') cannot be commanded; fit one, or set "
                    "robot.gripper = 'arm' to use the Pioneer Arm's fingers"
                )
            sent, frames = cmds.gripper_paddles(action)
            self._submit(frames)
            return sent, None
        self._calibration()
        info = self.tracker.gripper_info
        if info is None:
            raise ArmUnavailableError("ARMINFO has no gripper joint 6")
        sent_g, ticks = cmds.gripper_fingers(action, info)
        return sent_g, self._joints({6: ticks})

    def _arm_mode(self, action: ArmModeCommand) -> ArmModeCommand:
        if action.mode not in _ARM_MODES:
            raise ValueError(f"arm mode must be one of {sorted(_ARM_MODES)}, got {action.mode!r}")
        self._calibration()
        if self._link is not None:
            self._link.cancel("arm")
        # The firmware moves the joints itself now: what was sent before no longer holds.
        self._drop_held(f"arm mode {action.mode!r} was asked before it went out")
        self._sent_ticks.clear()
        self._submit([cmds.Outgoing(command(c, v)) for c, v in _ARM_MODES[action.mode]])
        wait = {"init": ARM_INIT_SECS, "power_on": self.cfg.arm_power_settle_secs}
        if action.mode in wait and self._link is not None:
            # The firmware's timer starts when the command reaches it, not when it was queued.
            self._link.flush(timeout_secs=1.0)
            until = time.monotonic() + wait[action.mode] + SETTLE_MARGIN_SECS
            self._settled_at = max(self._settled_at, until)
        return action

    def _stop(self, action: StopCommand) -> StopCommand:
        link = self._link
        if link is not None:
            link.cancel("base")
            if action.arm:
                link.cancel("arm")
        if action.arm:
            self._drop_held("a stop cancelled it")
            self._sent_ticks.clear()
        self.watchdog.disarm()
        self._submit(cmds.stop(action))
        return action
