"""Read a serial arm from URDF (revolute, continuous and fixed joints), with xml.etree.

The chain runs from the root link (or ``base_link``) to the single leaf (or ``tip_link``).
Fixed joints fold into the next joint's origin; fixed joints after the last moving joint become
``last_from_flange``, so the tool frame is the tip link's frame. Continuous joints get the
limits [-pi, pi]. Prismatic, planar, floating joints and mimic joints are refused with a message.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET  # the conventional alias

import numpy as np

from services.schema.description import ArmDescription, ChainLink, DescriptionError, JointSpec
from services.schema.spatial import FloatArray, rotation_from_urdf_rpy, transform

_MOVING = ("revolute", "continuous")


def _vector(element: ET.Element | None, key: str, *, default: str, where: str) -> FloatArray:
    text = default if element is None else element.get(key, default)
    try:
        values = np.array([float(v) for v in text.split()], dtype=float)
    except ValueError as exc:
        raise DescriptionError(f"{where}: {key}={text!r} is not three numbers") from exc
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise DescriptionError(f"{where}: {key}={text!r} is not three finite numbers")
    return values


def _origin(joint: ET.Element, where: str) -> FloatArray:
    origin = joint.find("origin")
    xyz = _vector(origin, "xyz", default="0 0 0", where=where)
    rpy = _vector(origin, "rpy", default="0 0 0", where=where)
    return transform(rotation_from_urdf_rpy(rpy), xyz)


def _limits(joint: ET.Element, kind: str, where: str) -> tuple[float, float]:
    if kind == "continuous":
        return -math.pi, math.pi
    limit = joint.find("limit")
    if limit is None:
        raise DescriptionError(f"{where}: a revolute joint needs <limit lower=.. upper=..>")
    try:
        return float(limit.get("lower", "0")), float(limit.get("upper", "0"))
    except ValueError as exc:
        raise DescriptionError(f"{where}: limit lower/upper must be numbers") from exc


def _leaf_below(children: dict[str, list[str]], base: str) -> str:
    cursor = base
    while below := children.get(cursor):
        if len(below) > 1:
            raise DescriptionError(f"URDF branches at link {cursor!r}; pass tip_link")
        cursor = below[0]
    if cursor == base:
        raise DescriptionError(f"URDF link {base!r} has no child joints")
    return cursor


def _chain_path(
    joints: list[ET.Element], base_link: str | None, tip_link: str | None
) -> list[ET.Element]:
    """Joints from the base link to the tip link, in order."""
    by_child: dict[str, ET.Element] = {}
    children: dict[str, list[str]] = {}
    for j in joints:
        child, parent = j.find("child"), j.find("parent")
        if child is None or parent is None:
            raise DescriptionError(f"joint {j.get('name')!r}: needs <parent link> and <child link>")
        by_child[child.get("link", "")] = j
        children.setdefault(parent.get("link", ""), []).append(child.get("link", ""))
    roots = [link for link in children if link not in by_child]
    base = base_link or (roots[0] if len(roots) == 1 else None)
    if base is None:
        raise DescriptionError(f"URDF has {len(roots)} root links {roots}; pass base_link")
    tip = tip_link or _leaf_below(children, base)
    path = []
    cursor = tip
    while cursor != base:
        joint = by_child.get(cursor)
        if joint is None:
            raise DescriptionError(f"link {tip!r} is not below link {base!r}")
        path.append(joint)
        parent = joint.find("parent")
        cursor = "" if parent is None else parent.get("link", "")
    return path[::-1]


def _moving_joint(joint: ET.Element, carry: FloatArray, where: str) -> tuple[JointSpec, ChainLink]:
    kind = joint.get("type", "")
    if kind not in _MOVING:
        raise DescriptionError(f"{where}: joint type {kind!r} is not supported (revolute only)")
    if joint.find("mimic") is not None:
        raise DescriptionError(f"{where}: mimic joints are not supported")
    axis = _vector(joint.find("axis"), "xyz", default="1 0 0", where=where)
    norm = float(np.linalg.norm(axis))
    if norm < 1e-12:
        raise DescriptionError(f"{where}: the axis must not be zero")
    lower, upper = _limits(joint, kind, where)
    spec = JointSpec(name=joint.get("name", ""), lower_rad=lower, upper_rad=upper)
    return spec, ChainLink(parent_from_joint=carry, axis=axis / norm)


def _moving_joints(
    path: list[ET.Element], source: str
) -> tuple[list[JointSpec], list[ChainLink], FloatArray]:
    """Joint specs and chain links along ``path``, folding fixed joints into the next origin."""
    specs, links = [], []
    carry = np.eye(4)
    for joint in path:
        where = f"{source}: joint {joint.get('name', '')!r}"
        carry = carry @ _origin(joint, where)
        if joint.get("type", "") != "fixed":
            spec, link = _moving_joint(joint, carry, where)
            specs.append(spec)
            links.append(link)
            carry = np.eye(4)
    return specs, links, carry


def description_from_urdf(
    text: str,
    *,
    source: str = "urdf",
    base_link: str | None = None,
    tip_link: str | None = None,
) -> ArmDescription:
    """Parse a URDF document into an arm description.

    Args:
        text: the URDF XML.
        source: where it came from, kept in the description.
        base_link: the chain's first link; default the unique root link.
        tip_link: the chain's last link (tool frame); default the unique leaf.

    Raises:
        DescriptionError: on malformed XML, a branching tree without ``tip_link``, or an
            unsupported joint type.
    """
    try:
        robot = ET.fromstring(text)
    except ET.ParseError as exc:
        raise DescriptionError(f"{source}: not valid XML: {exc}") from exc
    if robot.tag != "robot":
        raise DescriptionError(f"{source}: the root element must be <robot>, got <{robot.tag}>")
    path = _chain_path(robot.findall("joint"), base_link, tip_link)
    specs, links, carry = _moving_joints(path, source)
    return ArmDescription(
        name=robot.get("name", "urdf_arm"),
        joints=tuple(specs),
        links=tuple(links),
        last_from_flange=carry,
        source=source,
    )
