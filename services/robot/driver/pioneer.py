"""`PioneerRobot`: the ARCOS driver over a pyserial URL (serial port, socket://, pty, loop://)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol

from services.robot.config import PioneerConfig
from services.robot.driver.arcos_robot import ArcosRobot
from services.robot.driver.link import Link, SerialLink

if TYPE_CHECKING:
    # Types only: the driver does not import the simulator.
    from services.robot.sim.world import Pose2, World


class Closeable(Protocol):
    """Anything the robot owns and closes with it (e.g. an embedded simulator)."""

    def close(self) -> None:
        """Release it."""


class WorldSource(Protocol):
    """An embedded simulator whose world a simulated camera can look at."""

    def camera_world(self) -> tuple[World, Pose2]:
        """The world and the base's true pose."""


class PioneerRobot(ArcosRobot):
    """Pioneer 2-DX + Pioneer Arm over `serial.serial_for_url(url)`."""

    def __init__(
        self,
        cfg: PioneerConfig,
        *,
        url: str | None = None,
        owned: Sequence[Closeable] = (),
        world: WorldSource | None = None,
    ) -> None:
        """Configure the driver; nothing is opened until `connect()`.

        Args:
            cfg: driver configuration; `cfg.port_url` is the link unless `url` is given.
            url: pyserial URL overriding `cfg.port_url` (e.g. an embedded simulator's).
            owned: objects closed by `close()` after disconnecting.
            world: the embedded simulator at the other end of the link, if any.
        """
        super().__init__(cfg, name="pioneer")
        self.url = url or cfg.port_url
        self._owned = list(owned)
        self._world = world

    def camera_world(self) -> tuple[World, Pose2] | None:
        """The embedded simulator's world; None for a real robot or an external simulator."""
        return None if self._world is None else self._world.camera_world()

    def _make_link(self) -> Link:
        pace = self.cfg.pace_fraction * self.cfg.baud / 10 if self.cfg.pace_to_baud else None
        return SerialLink(self.url, baud=self.cfg.baud, pace_bytes_per_sec=pace)

    def close(self) -> None:
        """Disconnect, then close what the robot owns (an embedded simulator)."""
        self.disconnect()
        while self._owned:
            self._owned.pop().close()
