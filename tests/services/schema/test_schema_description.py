from __future__ import annotations

import json
import math

import numpy as np
import pytest

from services.schema import (
    DescriptionError,
    description_from_mapping,
    description_from_urdf,
    fk,
    load_description,
    radians_to_ticks,
    ticks_to_radians,
)


def test_default_is_the_pioneer_arm(pioneer):
    assert pioneer.name == "pioneer_arm"
    assert [j.name for j in pioneer.joints] == [
        "base_yaw",
        "shoulder_pitch",
        "elbow_pitch",
        "wrist_roll",
        "wrist_pitch",
    ]
    assert pioneer.dh_convention == "standard"
    assert [r.a_m for r in pioneer.dh_rows] == [0.06875, 0.16, 0.0, 0.0, 0.0]
    assert pioneer.dh_rows[3].d_m == 0.13775
    np.testing.assert_allclose(pioneer.flange_from_tool[:3, 3], [0.11321, 0.0, 0.0])
    np.testing.assert_allclose(pioneer.robot_from_base[:3, 3], [0.105, 0.0, 0.3185])
    np.testing.assert_allclose(pioneer.lower_rad, -math.pi / 2)
    np.testing.assert_allclose(pioneer.upper_rad, math.pi / 2)
    assert pioneer.reach_m == pytest.approx(0.06875 + 0.16 + 0.13775 + 0.11321, abs=1e-12)


def test_ticks_follow_the_spec_signs_and_clamp(pioneer):
    # docs/arcos.md §6.2: q1 = +(t1 - c) k, q2..q5 = -(t - c) k, k = (pi/2) / ticks_per_90.
    q = ticks_to_radians(pioneer, [227, 227, 27, 127, 127])
    k = (math.pi / 2) / 127
    assert q == pytest.approx([100 * k, -100 * k, 100 * k, 0.0, 0.0])
    assert radians_to_ticks(pioneer, q) == [227, 227, 27, 127, 127]
    assert radians_to_ticks(pioneer, [10.0, 10.0, -10.0, 0.0, 0.0]) == [255, 0, 255, 127, 127]


def test_ticks_need_a_calibration(artifacts):
    urdf_arm = load_description(artifacts / "six_axis_arm.urdf")
    with pytest.raises(DescriptionError, match="no tick calibration"):
        radians_to_ticks(urdf_arm, [0.0] * 6)


def test_modified_dh_file_in_degrees_loads(artifacts):
    arm = load_description(artifacts / "anthropomorphic_3dof_modified.toml")
    assert arm.dh_convention == "modified"
    assert arm.upper_rad[0] == pytest.approx(math.radians(170))
    # Closed form of the anthropomorphic arm: r = a2 c2 + t c23, z = d1 + a2 s2 + t s23.
    q1, q2, q3 = 0.4, 0.3, -0.7
    r = 0.3 * math.cos(q2) + 0.25 * math.cos(q2 + q3)
    z = 0.2 + 0.3 * math.sin(q2) + 0.25 * math.sin(q2 + q3)
    expected = (r * math.cos(q1), r * math.sin(q1), z)
    assert fk(arm, [q1, q2, q3]).position_m == pytest.approx(expected, abs=1e-12)


def test_json_format_loads_the_same_arm(tmp_path, pioneer):
    import tomllib
    from importlib import resources

    data = tomllib.loads(
        resources.files("services.schema").joinpath("pioneer_arm.toml").read_text()
    )
    path = tmp_path / "arm.json"
    path.write_text(json.dumps(data))
    arm = load_description(path)
    q = [0.1, -0.4, 0.7, 0.2, -0.3]
    np.testing.assert_allclose(fk(arm, q).position_m, fk(pioneer, q).position_m, atol=1e-15)


def _minimal(**joint):
    row = {
        "name": "j",
        "a_m": 0.1,
        "alpha_rad": 0.0,
        "d_m": 0.0,
        "lower_rad": -1.0,
        "upper_rad": 1.0,
    }
    row.update(joint)
    return {"format": "imitate-arm/1", "joints": [row]}


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"format": "other/2", "joints": []}, "format must be"),
        ({"joints": []}, "non-empty list"),
        (_minimal(a_m="long"), "'a_m' must be a number"),
        (_minimal(lower_rad=2.0), "lower_rad < upper_rad"),
        (_minimal(d_m=float("nan")), "must be finite"),
        ({**_minimal(), "convention": "sideways"}, "convention"),
        ({**_minimal(), "tool": {"rotation": [[2, 0, 0], [0, 1, 0], [0, 0, 1]]}}, "orthonormal"),
        ({**_minimal(), "mount": {"translation_m": [1, 2]}}, "translation_m"),
        (_minimal(ticks={"center": 127, "per_90": 0}), "ticks_per_90"),
    ],
)
def test_malformed_descriptions_say_what_is_wrong(data, message):
    with pytest.raises(DescriptionError, match=message):
        description_from_mapping(data)


def test_duplicate_joint_names_are_refused():
    data = _minimal()
    data["joints"].append(dict(data["joints"][0]))
    with pytest.raises(DescriptionError, match="unique"):
        description_from_mapping(data)


def test_missing_and_broken_files_raise_description_errors(tmp_path):
    with pytest.raises(DescriptionError, match="cannot read"):
        load_description(tmp_path / "absent.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("joints = [")
    with pytest.raises(DescriptionError, match="not valid"):
        load_description(bad)


URDF_HEAD = '<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (
            '<joint name="p" type="prismatic"><parent link="a"/><child link="b"/></joint>',
            "not supported",
        ),
        (
            '<joint name="x" type="revolute"><parent link="a"/><child link="b"/></joint>',
            "needs <limit",
        ),
        (
            '<joint name="x" type="fixed"><parent link="a"/><child link="b"/></joint>'
            '<joint name="y" type="fixed"><parent link="a"/><child link="c"/></joint>',
            "branches",
        ),
        (
            '<joint name="x" type="revolute"><parent link="a"/><child link="b"/>'
            '<axis xyz="0 0 0"/><limit lower="-1" upper="1"/></joint>',
            "must not be zero",
        ),
        (
            '<joint name="x" type="revolute"><parent link="a"/><child link="b"/>'
            '<origin xyz="0 0"/><limit lower="-1" upper="1"/></joint>',
            "three",
        ),
    ],
)
def test_unsupported_urdf_is_refused_with_a_reason(body, message):
    with pytest.raises(DescriptionError, match=message):
        description_from_urdf(URDF_HEAD + body + "</robot>")


def test_urdf_tip_link_selects_a_branch_and_bad_xml_is_refused():
    body = (
        '<joint name="x" type="revolute"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>'
        '<joint name="y" type="continuous"><parent link="a"/><child link="c"/>'
        '<origin xyz="0.5 0 0"/></joint>'
    )
    arm = description_from_urdf(URDF_HEAD + body + "</robot>", tip_link="c")
    assert [j.name for j in arm.joints] == ["y"]
    assert arm.upper_rad[0] == pytest.approx(math.pi)
    with pytest.raises(DescriptionError, match="not valid XML"):
        description_from_urdf("<robot>")
