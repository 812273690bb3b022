"""A scripted client for the pure simulator core: commands at chosen times, packets collected."""

from __future__ import annotations

from services.robot.config import SimConfig
from services.robot.protocol.arcos import Cmd, command, pack_two_byte, unframe
from services.robot.protocol.armpac import ArmPacket
from services.robot.protocol.packets import Packet, Sip, decode_packet
from services.robot.sim.controller import SimPioneer


class Script:
    """Drives a `SimPioneer` on its own clock (no real time passes)."""

    def __init__(self, cfg: SimConfig | None = None) -> None:
        self.sim = SimPioneer(cfg or SimConfig())
        self.t = 0.0
        self.packets: list[tuple[float, Packet]] = []

    def _collect(self, bodies: list[bytes]) -> None:
        self.packets += [(self.sim.now_secs, decode_packet(b)) for b in bodies]

    def send(self, cmd: int, value: int | None = None) -> list[Packet]:
        replies = self.sim.receive(unframe(command(cmd, value)), self.t)
        self._collect(replies)
        return [decode_packet(b) for b in replies]

    def pos(self, joint: int, ticks: int) -> None:
        self.send(Cmd.ARM_POS, pack_two_byte(joint, ticks))

    def run(self, secs: float, *, pulse: bool = True) -> None:
        """Advance in physics steps (so packets get their own times), with a PULSE every
        0.5 s like a driver keeping the watchdog happy, unless pulse=False."""
        step = self.sim.cfg.physics_step_secs
        last_pulse = self.t
        for _ in range(round(secs / step)):
            self.t += step
            self._collect(self.sim.advance(self.t))
            if pulse and self.t - last_pulse >= 0.5:
                self.send(Cmd.PULSE)
                last_pulse = self.t

    def open(self, *, enable: bool = True) -> None:
        for step in (0, 1, 2):
            self.send(step)
        self.send(Cmd.OPEN)
        if enable:
            self.send(Cmd.ENABLE, 1)

    def sips(self) -> list[Sip]:
        return [p for _, p in self.packets if isinstance(p, Sip)]

    def last_arm(self) -> ArmPacket:
        return [p for _, p in self.packets if isinstance(p, ArmPacket)][-1]
