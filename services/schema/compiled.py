"""Turn the generated chain text into functions: FK, Jacobians, joint points, the fused step."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from services.schema.codegen import (
    Emitter,
    Expr,
    expand_chain,
    literal,
    position_jacobian_exprs,
    render_body,
)
from services.schema.codegen_step import fused_position_step_text
from services.schema.spatial import FloatArray

if TYPE_CHECKING:
    from services.schema.description import ArmDescription

GeneratedFn = Callable[..., Any]


def _function_text(n_joints: int, body: list[str], outputs: Sequence[Expr]) -> str:
    args = ", ".join(f"q{k}" for k in range(n_joints))
    returned = ", ".join(literal(o) for o in outputs)
    lines = ["def generated(q):", f"    {args}, = q", *body, f"    return ({returned},)"]
    return "\n".join(lines) + "\n"


def _build(text: str, namespace: dict[str, Any]) -> GeneratedFn:
    scope: dict[str, Any] = dict(namespace)
    exec(compile(text, "<schema-chain>", "exec"), scope)  # text generated from numbers
    fn: GeneratedFn = scope["generated"]
    return fn


@dataclass(frozen=True)
class CompiledChain:
    """Generated kinematics of one arm. Scalar functions take a length-n sequence of floats.

    Attributes:
        n_joints: joint count.
        pose: q -> (px, py, pz, r00, r01, ..., r22), tool pose in the base frame.
        position_jacobian: q -> (px, py, pz, J row x (n), J row y (n), J row z (n)).
        full_jacobian: q -> pose (12 values), then J_pos rows (3n), then J_rot rows (3n).
        origins: q -> joint origins base->tip then the tool point, flattened (3 (n + 1)).
        pose_vectorised: like ``pose`` but q is (n, m) and each value is (m,) or a float.
        position_step: the fused RMRC iteration (see ``codegen_step``).
        sources: generated text by function name, for inspection.
    """

    n_joints: int
    pose: GeneratedFn
    position_jacobian: GeneratedFn
    full_jacobian: GeneratedFn
    origins: GeneratedFn
    pose_vectorised: GeneratedFn
    position_step: GeneratedFn
    sources: dict[str, str]

    def joint_points(self, q: Sequence[float]) -> FloatArray:
        """(n + 1, 3) joint origins base->tip, then the tool point, in metres, frame=base."""
        return np.array(self.origins([float(v) for v in q])).reshape(-1, 3)


def _outputs(kind: str, em: Emitter, description: ArmDescription) -> list[Expr]:
    frames = expand_chain(em, description)
    pose = frames.position + [v for row in frames.rotation for v in row]
    if kind == "pose":
        return pose
    if kind == "origins":
        return [v for o in frames.origins for v in o] + frames.position
    jac = [v for row in position_jacobian_exprs(em, frames) for v in row]
    if kind == "position_jacobian":
        return frames.position + jac
    rot_rows = [[w[i] for w in frames.axes] for i in range(3)]
    return pose + jac + [v for row in rot_rows for v in row]


def compile_chain(description: ArmDescription) -> CompiledChain:
    """Generate the FK/Jacobian functions and the fused step for ``description``'s chain."""
    n = description.n_joints
    texts = {}
    for kind in ("pose", "position_jacobian", "full_jacobian", "origins"):
        em = Emitter()
        outputs = _outputs(kind, em, description)
        texts[kind] = _function_text(n, render_body(em, outputs), outputs)
    texts["position_step"] = fused_position_step_text(description)
    scalar = {"cos": math.cos, "sin": math.sin, "sqrt": math.sqrt}
    return CompiledChain(
        n_joints=n,
        pose=_build(texts["pose"], scalar),
        position_jacobian=_build(texts["position_jacobian"], scalar),
        full_jacobian=_build(texts["full_jacobian"], scalar),
        origins=_build(texts["origins"], scalar),
        pose_vectorised=_build(texts["pose"], {"cos": np.cos, "sin": np.sin}),
        position_step=_build(texts["position_step"], scalar),
        sources=texts,
    )
