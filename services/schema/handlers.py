"""The schema's query handlers: contract requests in, contract replies out (no Zenoh here).

Each handler validates beyond what the message types check (joint count and limits of the arm in
use), calls the pure kinematics, and returns a typed reply; a bad request raises
``RequestError("bad_request", ...)`` which the runtime turns into ``reply_err``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import msgspec

from services.schema.config import SchemaConfig
from services.schema.description import ArmDescription
from services.schema.ik import IkResult, solve_ik, validate_joints
from services.schema.info import describe
from services.schema.kinematics import fk, joint_points
from services.schema.path import PathResult, track_path
from shared.codec import BAD_REQUEST, RequestError
from shared.messages import (
    Empty,
    FkReply,
    FkRequest,
    IkReply,
    IkRequest,
    InfoReply,
    PathReply,
    PathRequest,
)


@dataclass
class SchemaHandlers:
    """The four queryables of the body schema over one arm description."""

    description: ArmDescription
    cfg: SchemaConfig

    def __post_init__(self) -> None:
        self._info = msgspec.convert(describe(self.description), InfoReply)

    def info(self, _request: Empty) -> InfoReply:
        """``schema/info``."""
        return self._info

    def fk(self, request: FkRequest) -> FkReply:
        """``schema/fk``: pose and joint origins of one configuration."""
        self._check_joints(request.joints, "joints")
        points = joint_points(self.description, request.joints)
        return FkReply(pose=fk(self.description, request.joints).as_list(), points=points.tolist())

    def ik(self, request: IkRequest) -> IkReply:
        """``schema/ik``: RMRC to one target; unreachable is a normal reply, reached false."""
        if request.seed is not None:
            self._check_joints(request.seed, "seed")
        result = solve_ik(self.description, request.target, request.seed, cfg=self.cfg.ik)
        self._reject_invalid(result.reason, result.message)
        return ik_reply(result)

    def path(self, request: PathRequest) -> PathReply:
        """``schema/path``: warm-started RMRC along a continuous path."""
        if request.seed is not None:
            self._check_joints(request.seed, "seed")
        result = track_path(self.description, request.path, request.seed, cfg=self.cfg.path)
        self._reject_invalid(result.reason, result.message)
        return path_reply(result)

    def _check_joints(self, joints: Sequence[float], field: str) -> None:
        problem = validate_joints(self.description, joints)
        if problem:
            raise RequestError(BAD_REQUEST, f"{field}: {problem}")

    @staticmethod
    def _reject_invalid(reason: str, message: str) -> None:
        if reason.startswith("invalid"):
            raise RequestError(BAD_REQUEST, message or reason)


def ik_reply(result: IkResult) -> IkReply:
    """The contract reply of one IK result."""
    return msgspec.convert(result.as_reply(), IkReply)


def path_reply(result: PathResult) -> PathReply:
    """The contract reply of one path result."""
    return msgspec.convert(result.as_reply(), PathReply)
