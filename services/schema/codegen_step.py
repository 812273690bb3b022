"""Generate one fused RMRC position iteration (FK, Jacobian and the eq. 2 step) per arm.

This is the common case of ``solver._iterate_position`` unrolled for the arm's joint count, with
the joint limits and centres as literals: error, task clamp, centre pull with its norm cap,
``J J^T``, one adjugate solve, step bound and clipping, in one call. A joint already on a limit
that would be pushed beyond it is frozen and the step redone once, as ``solver`` does. Near a
singularity it gives up (returns ``[]``) and the caller takes the general path
(``rmrc.position_step``, which damps): that is when ``det(A) / (sum of A's principal 2x2
minors)``, a lower bound on the smallest eigenvalue of ``A = J J^T``, is below the squared
damping threshold. Both paths compute the same step; a test checks it.

Generated signature: ``step(q, tx, ty, tz, k) -> (e2, next_q)``; ``next_q`` is the next
configuration, ``[]`` near a singularity, or ``None`` when the target is within tolerance.
``k = (tol2, task2, task, gain, cap2, cap, thr2, step_max)``: squared position tolerance, squared
and plain task-step bound (m), null-space gain, squared and plain null-step cap (rad), squared
damping threshold (m/rad) and joint-step bound (rad). ``e2`` is the squared position error at q.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from services.schema.codegen import (
    Emitter,
    Expr,
    expand_chain,
    literal,
    position_jacobian_exprs,
    render_body,
)
from services.schema.solver_constants import BARRIER_FLOOR

if TYPE_CHECKING:
    from services.schema.description import ArmDescription


def _dot(pairs: Sequence[tuple[Expr, str]]) -> str:
    """Text of sum(a * b), dropping terms whose first factor is the constant 0."""
    terms = [f"{literal(a)}*{b}" for a, b in pairs if not (isinstance(a, float) and a == 0.0)]
    return " + ".join(terms) if terms else "0.0"


def _scaled(names: Sequence[str], factor: str) -> list[str]:
    return [f"{name} *= {factor}" for name in names]


def _pull_lines(description: ArmDescription) -> list[str]:
    n = description.n_joints
    lines = []
    for k in range(n):
        lo, hi = float(description.lower_rad[k]), float(description.upper_rad[k])
        half2 = (0.5 * (hi - lo)) ** 2
        weight = (3.141592653589793 / (hi - lo)) ** 2
        centre = 0.5 * (lo + hi)
        lines += [
            f"g = ({hi!r} - q{k}) * (q{k} - {lo!r})",
            f"g = {half2!r} / (g if g > {half2 * BARRIER_FLOOR!r} else {half2 * BARRIER_FLOOR!r})",
            f"p{k} = gain * {weight!r} * g * g * ({centre!r} - q{k})",
        ]
    pulls = [f"p{k}" for k in range(n)]
    lines.append("pn = " + " + ".join(f"{p}*{p}" for p in pulls))
    lines.append("if pn > cap2:")
    lines.append("    s = cap / sqrt(pn)")
    lines += ["    " + line for line in _scaled(pulls, "s")]
    return lines


def _masked(jac: list[list[Expr]], n: int) -> tuple[list[list[Expr]], list[str]]:
    """J with column k scaled by ``keep{k}`` (0.0 freezes joint k), and the lines defining it."""
    lines, out = [], []
    for r in range(3):
        row: list[Expr] = []
        for k in range(n):
            if _nonzero(jac[r][k]):
                lines.append(f"u{r}_{k} = {literal(jac[r][k])} * keep{k}")
                row.append(f"u{r}_{k}")
            else:
                row.append(0.0)
        out.append(row)
    return out, lines


def _solve_lines(jac: list[list[Expr]], n: int) -> list[str]:
    lines = []
    for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)):
        terms = [
            f"{literal(jac[i][k])}*{literal(jac[j][k])}"
            for k in range(n)
            if _nonzero(jac[i][k]) and _nonzero(jac[j][k])
        ]
        lines.append(f"a{i}{j} = " + (" + ".join(terms) if terms else "0.0"))
    lines += [
        "c00 = a11*a22 - a12*a12",
        "c01 = a02*a12 - a01*a22",
        "c02 = a01*a12 - a02*a11",
        "c11 = a00*a22 - a02*a02",
        "c12 = a01*a02 - a00*a12",
        "c22 = a00*a11 - a01*a01",
        "det = a00*c00 + a01*c01 + a02*c02",
        "if det <= 0.0 or det < thr2*(c00 + c11 + c22):",
        "    return e2, []",
    ]
    for r, err in enumerate(("ex", "ey", "ez")):
        lines.append(f"b{r} = {err} - ({_dot([(jac[r][k], f'p{k}') for k in range(n)])})")
    lines += [
        "inv = 1.0 / det",
        "y0 = (c00*b0 + c01*b1 + c02*b2) * inv",
        "y1 = (c01*b0 + c11*b1 + c12*b2) * inv",
        "y2 = (c02*b0 + c12*b1 + c22*b2) * inv",
    ]
    for k in range(n):
        lines.append(f"d{k} = {_dot([(jac[r][k], f'y{r}') for r in range(3)])} + p{k}")
    return lines


def _nonzero(value: Expr) -> bool:
    return not (isinstance(value, float) and value == 0.0)


def _apply_lines(description: ArmDescription, *, first: bool) -> list[str]:
    """Bound and clip the step.

    On the first pass a joint on a limit pushed outward is marked frozen (``keep{k} = 0.0``)
    instead, and the step is redone once (the solver's rule).
    """
    n = description.n_joints
    steps = [f"d{k}" for k in range(n)]
    lines = ["m = max(" + ", ".join(f"abs({d})" for d in steps) + (", 0.0)" if n == 1 else ")")]
    lines += [
        "if m > step_max:",
        "    s = step_max / m",
        *["    " + x for x in _scaled(steps, "s")],
    ]
    if first:
        lines.append("frozen = False")
    for k in range(n):
        lo, hi = float(description.lower_rad[k]), float(description.upper_rad[k])
        for bound, outside, sitting in ((lo, "<", "<="), (hi, ">", ">=")):
            lines.append(f"{'if' if bound == lo else 'elif'} q{k} + d{k} {outside} {bound!r}:")
            if first:
                lines += [
                    f"    if q{k} {sitting} {bound!r}:",
                    f"        keep{k} = 0.0",
                    "        frozen = True",
                ]
            lines.append(f"    n{k} = {bound!r}")
        lines += ["else:", f"    n{k} = q{k} + d{k}"]
    done = "return e2, [" + ", ".join(f"n{k}" for k in range(n)) + "]"
    return [*lines, "if not frozen:", "    " + done] if first else [*lines, done]


def fused_position_step_text(description: ArmDescription) -> str:
    """Source of the fused position iteration for ``description`` (see the module docstring)."""
    n = description.n_joints
    em = Emitter()
    frames = expand_chain(em, description)
    jac = position_jacobian_exprs(em, frames)
    body = render_body(em, [*frames.position, *[v for row in jac for v in row]])
    px, py, pz = (literal(v) for v in frames.position)
    masked, masking = _masked(jac, n)
    step = [
        f"ex = tx - {px}",
        f"ey = ty - {py}",
        f"ez = tz - {pz}",
        "e2 = ex*ex + ey*ey + ez*ez",
        "if e2 <= tol2:",
        "    return e2, None",
        "if e2 > task2:",
        "    s = task / sqrt(e2)",
        *["    " + x for x in _scaled(["ex", "ey", "ez"], "s")],
        *_pull_lines(description),
        " = ".join(f"keep{k}" for k in range(n)) + " = 1.0",
        *_solve_lines(jac, n),
        *_apply_lines(description, first=True),
        *masking,
        *_solve_lines(masked, n),
        *_apply_lines(description, first=False),
    ]
    args = ", ".join(f"q{k}" for k in range(n))
    head = [
        "def generated(q, tx, ty, tz, k):",
        f"    {args}, = q",
        "    tol2, task2, task, gain, cap2, cap, thr2, step_max = k",
    ]
    return "\n".join([*head, *body, *["    " + line for line in step]]) + "\n"
