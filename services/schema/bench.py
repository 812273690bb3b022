"""Benchmark: our RMRC IK and path tracking against robotics-toolbox-python's C++ ik_LM and ikpy.

Same arm (the Pioneer Arm), same targets, same start configurations, same accuracy: rtb's ``tol``
is set so that its stopping test ``0.5 |e|^2 < tol`` means the same position tolerance as ours;
every solver's answer is checked by our FK. Reported per solver: median time per solve (cold,
from q = 0) and per path waypoint (warm-started from the previous waypoint), success rate,
errors, path smoothness ``sum ||dq||^2`` and the smallest joint-limit margin; plus ratios
ours / rtb. Anchor (measured elsewhere): rtb C++ ik_LM ~58 us per solve, ~20 us per waypoint.

Run: ``python -m services.schema.bench`` (``--quick`` for a short run), or ``imitate bench schema``.
"""

from __future__ import annotations

import json
import math
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import numpy as np

from services.schema.config import IkConfig, PathConfig
from services.schema.description import ArmDescription
from services.schema.ik import solve_ik
from services.schema.kinematics import fk_many
from services.schema.loader import load_description
from services.schema.path import (
    fit_path_to_workspace,
    limit_margin_rad,
    path_smoothness,
    track_path,
)
from services.schema.spatial import FloatArray, axis_angle_matrix, transform
from shared.datasets import data_path, open_text

ANCHOR = {"rtb_ik_LM_us_per_solve": 58.0, "rtb_ik_LM_us_per_waypoint": 20.0}
Solver = Callable[[FloatArray, FloatArray], FloatArray]


def _letter(description: ArmDescription) -> tuple[str, FloatArray]:
    with open_text(data_path("pbdlib_letters")) as handle:
        sample = next(s for s in map(json.loads, handle) if s["label"] == "S")
    return "pbdlib letter S", fit_path_to_workspace(
        description, np.array(sample["points"])
    ).points_m


def _circle(count: int = 200) -> FloatArray:
    t = np.linspace(0.0, 2.0 * math.pi, count)
    return np.column_stack([np.full(count, 0.30), 0.08 * np.cos(t), 0.05 + 0.08 * np.sin(t)])


def _rtb_solver(description: ArmDescription, tol_m: float) -> Solver | None:
    try:
        import roboticstoolbox as rtb
        from spatialmath import SE3
    except ImportError:
        return None
    links = [
        rtb.RevoluteDH(
            a=r.a_m,
            alpha=r.alpha_rad,
            d=r.d_m,
            offset=r.theta_offset_rad,
            qlim=[j.lower_rad, j.upper_rad],
        )
        for r, j in zip(description.dh_rows, description.joints, strict=True)
    ]
    # ik_LM on the ETS: DHRobot.ik_LM with a tool would apply the tool twice.
    ets = rtb.DHRobot(links, tool=SE3(description.flange_from_tool)).ets()
    mask = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    tol = 0.5 * tol_m * tol_m

    def solve(target: FloatArray, q0: FloatArray) -> FloatArray:
        goal = transform(np.eye(3), target)
        return np.asarray(
            ets.ik_LM(goal, q0=q0, mask=mask, tol=tol, joint_limits=True).q, dtype=float
        )

    return solve


def _ikpy_solver(description: ArmDescription) -> Solver | None:
    try:
        from ikpy.chain import Chain
        from ikpy.link import OriginLink, URDFLink
    except ImportError:
        return None
    links: list[Any] = [OriginLink()]
    for joint, link in zip(description.joints, description.links, strict=True):
        origin = link.parent_from_joint @ transform(
            axis_angle_matrix(link.axis, link.offset_rad), np.zeros(3)
        )
        links.append(
            URDFLink(
                joint.name,
                origin[:3, 3],
                _urdf_rpy(origin[:3, :3]),
                rotation=np.asarray(link.axis),
                bounds=(joint.lower_rad, joint.upper_rad),
            )
        )
    tool = description.last_from_flange @ description.flange_from_tool
    links.append(URDFLink("tool", tool[:3, 3], _urdf_rpy(tool[:3, :3]), joint_type="fixed"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = Chain(links, active_links_mask=[False] + [True] * description.n_joints + [False])

    def solve(target: FloatArray, q0: FloatArray) -> FloatArray:
        full = chain.inverse_kinematics(target_position=target, initial_position=[0.0, *q0, 0.0])
        return np.asarray(full[1:-1], dtype=float)

    return solve


def _urdf_rpy(rotation: FloatArray) -> FloatArray:
    """URDF rpy (R = Rz(y) Ry(p) Rx(r)) of a rotation."""
    r = rotation
    return np.array(
        [
            math.atan2(r[2, 1], r[2, 2]),
            math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0])),
            math.atan2(r[1, 0], r[0, 0]),
        ]
    )


def _ours(description: ArmDescription, cfg: IkConfig) -> Solver:
    def solve(target: FloatArray, q0: FloatArray) -> FloatArray:
        return np.array(solve_ik(description, target, seed=q0, cfg=cfg).joints_rad)

    return solve


def _score(
    description: ArmDescription, joints: FloatArray, targets: FloatArray, *, tol_m: float
) -> dict[str, float]:
    positions, _ = fk_many(description, joints)
    errors = np.linalg.norm(positions - targets, axis=1)
    lower, upper = description.lower_rad - 1e-9, description.upper_rad + 1e-9
    inside = np.all((joints >= lower) & (joints <= upper), axis=1)
    return {
        "success": float(np.mean((errors <= tol_m) & inside)),
        "median_error_m": float(np.median(errors)),
        "max_error_m": float(np.max(errors)),
        "limit_margin_rad": limit_margin_rad(description, joints),
    }


def _solves(
    description: ArmDescription, solve: Solver, targets: FloatArray, *, tol_m: float
) -> dict[str, float]:
    times, joints = [], []
    zero = np.zeros(description.n_joints)
    for target in targets:
        start = time.perf_counter()
        joints.append(solve(target, zero))
        times.append(time.perf_counter() - start)
    score = _score(description, np.array(joints), targets, tol_m=tol_m)
    return {"median_us_per_solve": 1e6 * float(np.median(times)), "solves": len(targets), **score}


def _warm_loop(solve: Solver, path: FloatArray, n_joints: int) -> FloatArray:
    q = np.zeros(n_joints)
    joints = []
    for target in path:
        q = solve(target, q)
        joints.append(q)
    return np.array(joints)


def _tracking(
    description: ArmDescription,
    track: Callable[[], FloatArray],
    path: FloatArray,
    *,
    tol_m: float,
    repeats: int,
) -> dict[str, float]:
    """Time ``track`` (one whole path) ``repeats`` times; median time per waypoint."""
    elapsed = []
    for _ in range(repeats):
        start = time.perf_counter()
        joints = track()
        elapsed.append(time.perf_counter() - start)
    return {
        "us_per_waypoint": 1e6 * float(np.median(elapsed)) / len(path),
        "smoothness_rad2": path_smoothness(joints),
        **_score(description, joints, path, tol_m=tol_m),
    }


def _trackers(
    description: ArmDescription, solvers: dict[str, Solver | None], path: FloatArray
) -> dict[str, Callable[[], FloatArray]]:
    zero = np.zeros(description.n_joints)

    def ours() -> FloatArray:
        return track_path(description, path, seed=zero, cfg=PathConfig()).joints_rad

    out: dict[str, Callable[[], FloatArray]] = {"ours": ours}
    for name, solve in solvers.items():
        if name != "ours" and solve is not None:
            out[name] = partial(_warm_loop, solve, path, description.n_joints)
    return out


def _ratio(ours: dict[str, Any], other: dict[str, Any] | None, key: str) -> float | None:
    if other is None or not other.get(key):
        return None
    return float(ours[key]) / float(other[key])


def run(*, quick: bool = False) -> dict[str, Any]:
    """Measure ours, rtb ik_LM and ikpy side by side. Returns a JSON-ready dict."""
    description = load_description()
    tol = IkConfig().position_tolerance_m
    rng = np.random.default_rng(0)
    count = 200 if quick else 1000
    configurations = rng.uniform(description.lower_rad, description.upper_rad, (count, 5))
    targets, _ = fk_many(description, configurations)
    solvers = {
        "ours": _ours(description, IkConfig()),
        "rtb_ik_LM": _rtb_solver(description, tol),
        "ikpy": _ikpy_solver(description),
    }
    letter_name, letter = _letter(description)
    paths = {"circle_200": _circle(), "letter": letter}
    out: dict[str, Any] = {"arm": description.name, "tolerance_m": tol, "anchor": ANCHOR}
    out["letter_source"] = letter_name
    out["solve_from_zero"] = {
        name: _solves(
            description, solve, targets[: count if name != "ikpy" else count // 5], tol_m=tol
        )
        for name, solve in solvers.items()
        if solve is not None
    }
    for label, path in paths.items():
        out[label] = {
            name: _tracking(
                description,
                track,
                path,
                tol_m=tol,
                repeats=1 if name == "ikpy" else (3 if quick else 7),
            )
            for name, track in _trackers(description, solvers, path).items()
        }
    rtb_solve = out["solve_from_zero"].get("rtb_ik_LM")
    ratios = {"per_solve": _ratio(out["solve_from_zero"]["ours"], rtb_solve, "median_us_per_solve")}
    for label in paths:
        ratios[f"per_waypoint_{label}"] = _ratio(
            out[label]["ours"], out[label].get("rtb_ik_LM"), "us_per_waypoint"
        )
    out["ratios_ours_over_rtb"] = ratios
    return out


def main(argv: Sequence[str] | None = None) -> None:
    """Print ``run()`` as JSON; ``--quick`` for a short run."""
    args = sys.argv[1:] if argv is None else list(argv)
    print(json.dumps(run(quick="--quick" in args), indent=2))


if __name__ == "__main__":
    main()
