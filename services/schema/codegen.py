"""Expand a serial chain symbolically into straight-line Python for FK and the Jacobian.

Per-call overhead, not arithmetic, dominates small-arm kinematics in Python: a 5-joint FK through
numpy's 4x4 products costs tens of microseconds, mostly in dispatch. So the chain is expanded
once, symbolically, with every constant folded (DH twists of 0 or +-90 degrees make most matrix
entries exactly 0 or +-1), and emitted as one flat function of scalar arithmetic. The generated
text holds only numeric literals and generated identifiers (never text from the description).
The same code runs on numpy arrays, which gives the vectorised FK for free. ``compiled`` turns
the text into functions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from services.schema.spatial import FloatArray, snap

if TYPE_CHECKING:
    from services.schema.description import ArmDescription

# An expression is a folded constant (float) or the name of an emitted variable (str).
Expr = float | str


class Emitter:
    """Collects assignments `name = expr`; `lin` folds constants before emitting."""

    def __init__(self) -> None:
        self.lines: list[tuple[str, str, frozenset[str]]] = []
        self.named: dict[str, str] = {}

    def assign(self, text: str, deps: frozenset[str]) -> str:
        """Emit ``name = text`` once per distinct text (common subexpressions are shared)."""
        if text not in self.named:
            self.named[text] = f"t{len(self.lines)}"
            self.lines.append((self.named[text], text, deps))
        return self.named[text]

    def lin(self, terms: Sequence[Sequence[Expr]]) -> Expr:
        """Sum of products of factors, with zeros, ones and constant factors folded."""
        constant = 0.0
        parts: list[tuple[float, str]] = []
        for factors in terms:
            coef = 1.0
            syms = []
            for factor in factors:
                if isinstance(factor, float):
                    coef *= factor
                else:
                    syms.append(factor)
            if coef == 0.0:
                continue
            if syms:
                parts.append((coef, "*".join(syms)))
            else:
                constant += coef
        if not parts:
            return constant
        if constant == 0.0 and len(parts) == 1 and parts[0][0] == 1.0 and "*" not in parts[0][1]:
            return parts[0][1]
        return self.assign(_format_sum(constant, parts), _deps(parts))


def _deps(parts: list[tuple[float, str]]) -> frozenset[str]:
    return frozenset(name for _, text in parts for name in text.split("*"))


def _format_sum(constant: float, parts: list[tuple[float, str]]) -> str:
    text = ""
    for coef, sym in parts:
        sign = "-" if coef < 0.0 else "+"
        magnitude = abs(coef)
        body = sym if magnitude == 1.0 else f"{magnitude!r}*{sym}"
        text += f" {sign} {body}"
    if constant != 0.0:
        text += f" {'-' if constant < 0 else '+'} {abs(constant)!r}"
    return text[3:] if text.startswith(" + ") else "-" + text[3:]


Matrix = list[list[Expr]]


def _mat_mul_const(em: Emitter, rot: Matrix, const: FloatArray) -> Matrix:
    return [
        [em.lin([(rot[i][m], float(const[m][j])) for m in range(3)]) for j in range(3)]
        for i in range(3)
    ]


def _rotate(em: Emitter, rot: Matrix, vec: Sequence[float] | FloatArray) -> list[Expr]:
    return [em.lin([(rot[i][m], float(vec[m])) for m in range(3)]) for i in range(3)]


@dataclass
class Frames:
    """Symbolic chain: joint origins and world axes, then the tool pose."""

    origins: list[list[Expr]]
    axes: list[list[Expr]]
    position: list[Expr]
    rotation: Matrix


def expand_chain(em: Emitter, description: ArmDescription) -> Frames:
    """Expand the chain base -> tool symbolically, emitting its assignments into ``em``."""
    rot: Matrix = [[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)]
    pos: list[Expr] = [0.0, 0.0, 0.0]
    origins, axes = [], []
    for k, link in enumerate(description.links):
        fixed = snap(link.parent_from_joint)
        offset = _rotate(em, rot, fixed[:3, 3])
        pos = [em.lin([(pos[i],), (offset[i],)]) for i in range(3)]
        rot = _mat_mul_const(em, rot, fixed[:3, :3])
        axis = snap(np.asarray(link.axis, dtype=float))
        origins.append(pos)
        axes.append(_rotate(em, rot, axis))
        angle = f"q{k}" if link.offset_rad == 0.0 else f"q{k} + {link.offset_rad!r}"
        cos_k = em.assign(f"cos({angle})", frozenset({f"q{k}"}))
        sin_k = em.assign(f"sin({angle})", frozenset({f"q{k}"}))
        # Rodrigues split: Rot(a, t) = a a^T + cos t (I - a a^T) + sin t [a]x.
        outer = np.outer(axis, axis)
        skew = np.array(
            [[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]]
        )
        along = _mat_mul_const(em, rot, snap(outer))
        across = _mat_mul_const(em, rot, snap(np.eye(3) - outer))
        turn = _mat_mul_const(em, rot, snap(skew))
        rot = [
            [em.lin([(along[i][j],), (across[i][j], cos_k), (turn[i][j], sin_k)]) for j in range(3)]
            for i in range(3)
        ]
    end = snap(description.last_from_flange @ description.flange_from_tool)
    offset = _rotate(em, rot, end[:3, 3])
    pos = [em.lin([(pos[i],), (offset[i],)]) for i in range(3)]
    return Frames(origins, axes, pos, _mat_mul_const(em, rot, end[:3, :3]))


def position_jacobian_exprs(em: Emitter, frames: Frames) -> list[list[Expr]]:
    """Rows x, y, z of J_pos; column k = axis_k x (tool - origin_k)."""
    cols = []
    for origin, w in zip(frames.origins, frames.axes, strict=True):
        d = [em.lin([(frames.position[i],), (-1.0, origin[i])]) for i in range(3)]
        cols.append(
            [
                em.lin([(w[1], d[2]), (-1.0, w[2], d[1])]),
                em.lin([(w[2], d[0]), (-1.0, w[0], d[2])]),
                em.lin([(w[0], d[1]), (-1.0, w[1], d[0])]),
            ]
        )
    return [[col[i] for col in cols] for i in range(3)]


def render_body(em: Emitter, outputs: Sequence[Expr]) -> list[str]:
    """The assignments ``outputs`` need, in order, indented for a function body."""
    live = {o for o in outputs if isinstance(o, str)}
    kept = []
    for name, text, deps in reversed(em.lines):
        if name in live:
            kept.append(f"    {name} = {text}")
            live |= deps
    return kept[::-1]


def literal(value: Expr) -> str:
    """Python text of an expression."""
    return value if isinstance(value, str) else repr(value)
