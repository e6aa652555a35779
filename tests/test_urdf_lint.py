"""URDF linter: clean on our files, and each defect other tools trip over is named."""

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rrr_pin import InvalidInput, profile
from rrr_pin.cli import main
from rrr_pin.interop.urdf_lint import Finding, check_urdf
from rrr_pin.model.urdf import urdf_string

ROOT = Path(__file__).resolve().parents[1]
CLEAN = urdf_string(profile("paper"))
LOOP_JOINT = (
    '  <joint name="loop_1" type="fixed"><parent link="vertex_1"/><child link="tip_1"/>'
    "</joint>\n</robot>"
)
"""Closing limb 1 the way URDF cannot: tip_1 becomes the child of a second joint."""


def _codes(findings):
    return sorted({f.code for f in findings})


def _in_joint(text, joint, old, new):
    """Replace `old` by `new` inside the <joint name=joint> element only."""
    pattern = re.compile(rf'(<joint name="{joint}".*?</joint>)', re.S)
    block = pattern.search(text).group(1)
    assert old in block
    return text.replace(block, block.replace(old, new, 1))


def _in_link(text, link, old, new):
    pattern = re.compile(rf'(<link name="{link}">.*?</link>)', re.S)
    block = pattern.search(text).group(1)
    assert old in block
    return text.replace(block, block.replace(old, new, 1))


@pytest.mark.parametrize("name", ["paper", "prototype"])
def test_committed_urdfs_are_clean(name):
    assert check_urdf(ROOT / "urdf" / f"rrr_{name}.urdf") == []
    assert main(["check-urdf", str(ROOT / "urdf" / f"rrr_{name}.urdf")]) == 0


@pytest.mark.requires("mujoco")
def test_multiple_parents_is_named_where_other_tools_fail_obscurely(tmp_path):
    bad = CLEAN.replace("</robot>", LOOP_JOINT)
    findings = check_urdf(bad)
    assert [(f.code, f.element) for f in findings] == [("multiple-parents", "link 'tip_1'")]
    assert "'tip_1_fixed'" in findings[0].message and "'loop_1'" in findings[0].message
    # what the others say about the same file (documented in docs/interop.md)
    path = tmp_path / "loop.urdf"
    path.write_text(bad)
    with pytest.raises(ValueError, match="does not have any body named"):
        pin.buildModelFromUrdf(str(path))
    import yourdfpy

    with pytest.raises(ValueError, match="list.remove"):
        yourdfpy.URDF.load(str(path))
    import mujoco

    with pytest.raises(ValueError, match="multiple parents"):
        mujoco.MjModel.from_xml_path(str(path))


def test_closure_naming_a_missing_frame():
    bad = CLEAN.replace('frame2="vertex_3"', 'frame2="vertex_9"')
    findings = check_urdf(bad)
    assert [(f.code, f.element) for f in findings] == [
        ("closure-frame", "loop_closure 'closure_3'")
    ]
    assert "vertex_9" in findings[0].message


def test_closure_with_bad_axes():
    bad = CLEAN.replace('frame2="vertex_2" axes="x y"', 'frame2="vertex_2" axes="x w"')
    assert _codes(check_urdf(bad)) == ["closure-frame"]


@pytest.mark.parametrize(
    "old, new, code",
    [
        ('<mass value="0.468"/>', '<mass value="0.0"/>', "mass"),
        ('<mass value="0.468"/>', '<mass value="-1.0"/>', "mass"),
        ('izz="0.002438"', 'izz="-0.002438"', "inertia"),
        ('ixx="0.002438"', 'ixx="0.0"', "inertia"),
        ('ixy="0"', 'ixy="0.01"', "inertia"),  # |ixy| > ixx: indefinite
        ('izz="0.002438"', 'izz="0.006"', "inertia"),  # 0.0024 + 0.0024 < 0.006
        ('<mass value="0.468"/>', '<mass value="nan"/>', "bad-number"),
        ('izz="0.002438"', 'izz="1e999"', "bad-number"),
    ],
)
def test_inertial_defects(old, new, code):
    findings = check_urdf(_in_link(CLEAN, "active_1", old, new))
    assert [(f.code, f.element) for f in findings] == [(code, "link 'active_1'")]


def test_triangle_inequality_message():
    bad = _in_link(CLEAN, "distal_2", 'izz="0.000722"', 'izz="0.002"')
    (finding,) = check_urdf(bad)
    assert "triangle inequality" in finding.message


def test_revolute_axis_not_normal_to_the_plane():
    bad = _in_joint(CLEAN, "theta_2", '<axis xyz="0 0 1"/>', '<axis xyz="0 1 0"/>')
    findings = check_urdf(bad)
    assert [(f.code, f.element) for f in findings] == [("axis", "joint 'theta_2'")]


def test_tilted_origin_tilts_every_axis_below_it():
    bad = _in_joint(CLEAN, "theta_1", 'rpy="0 0 0"', 'rpy="0.1 0 0"')
    assert [f.element for f in check_urdf(bad)] == ["joint 'theta_1'", "joint 'beta_1'"]
    # a rotation about the normal keeps every axis normal
    turned = _in_joint(CLEAN, "theta_1", 'rpy="0 0 0"', 'rpy="0 0 0.7"')
    assert check_urdf(turned) == []


def test_prismatic_axis_leaving_the_plane():
    bad = _in_joint(CLEAN, "platform_y", '<axis xyz="0 1 0"/>', '<axis xyz="0 1 0.2"/>')
    assert [(f.code, f.element) for f in check_urdf(bad)] == [("axis", "joint 'platform_y'")]


def test_vertical_mounting_with_its_own_normal():
    """A robot whose plane is XZ: clean with plane_normal (0, 1, 0), not with Z."""
    text = CLEAN
    for joint in ("theta_1", "beta_1", "theta_2", "beta_2", "theta_3", "beta_3",
                  "platform_phi"):
        text = _in_joint(text, joint, '<axis xyz="0 0 1"/>', '<axis xyz="0 1 0"/>')
    text = _in_joint(text, "platform_y", '<axis xyz="0 1 0"/>', '<axis xyz="0 0 1"/>')
    assert check_urdf(text, plane_normal=(0, 1, 0)) == []
    assert len(check_urdf(text)) == 8  # 7 revolute axes + platform_y leave the XY plane


def test_structure_defects():
    missing = CLEAN.replace('<parent link="active_3"/>', '<parent link="active_7"/>')
    assert _codes(check_urdf(missing)) == ["missing-link", "root"]
    twice = CLEAN.replace('<link name="tip_2"/>', '<link name="tip_2"/>\n  <link name="tip_2"/>')
    assert _codes(check_urdf(twice)) == ["duplicate-name"]
    orphan = CLEAN.replace("</robot>", '  <link name="stray"/>\n</robot>')
    assert [f.code for f in check_urdf(orphan)] == ["root"]


@pytest.mark.parametrize(
    "text",
    [CLEAN[: len(CLEAN) // 2], "<robot", "<?xml version='1.0'?><mujoco/>", "<<<>>>", "<a>\x00</a>"],
)
def test_garbage_is_one_xml_finding(text):
    (finding,) = check_urdf(text)
    assert finding.code == "xml"


def test_bytes_and_paths(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_text(CLEAN)
    assert check_urdf(str(path)) == check_urdf(CLEAN.encode()) == []
    with pytest.raises(InvalidInput, match="readable file"):
        check_urdf(tmp_path / "missing.urdf")
    with pytest.raises(InvalidInput, match="path_or_text"):
        check_urdf(42)
    with pytest.raises(InvalidInput, match="plane_normal"):
        check_urdf(CLEAN, plane_normal=(0, 0, 0))


def test_cli_exit_status_and_report(tmp_path, capsys):
    path = tmp_path / "loop.urdf"
    path.write_text(CLEAN.replace("</robot>", LOOP_JOINT))
    assert main(["check-urdf", str(path)]) == 1
    out = capsys.readouterr().out
    assert f"{path}: [multiple-parents] link 'tip_1'" in out
    assert main(["check-urdf", str(tmp_path / "nothing.urdf")]) == 2
    assert "readable file" in capsys.readouterr().err


def test_finding_reads_as_one_line():
    finding = Finding("mass", "link 'x'", "mass 0 kg: must be positive")
    assert str(finding) == "[mass] link 'x': mass 0 kg: must be positive"


def _tilt_and_back(angle: float) -> str:
    """Two fixed joints that tilt by `angle` [rad] about x and back, then a revolute about z."""
    fixed = ('<joint name="{0}" type="fixed"><parent link="{1}"/><child link="{2}"/>'
             '<origin xyz="0 0 0" rpy="{3!r} 0 0"/></joint>')
    return ('<robot name="tilt">'
            '<link name="base"/><link name="a"/><link name="b"/><link name="c"/>'
            + fixed.format("tilt", "base", "a", angle) + fixed.format("back", "a", "b", -angle)
            + '<joint name="spin" type="revolute"><parent link="b"/><child link="c"/>'
            '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
            "</robot>")


def test_an_axis_tilted_and_tilted_back_is_normal():
    """Rounding leaves |sin| ~1e-16, which sqrt(1 - cos^2) would inflate to ~1e-8."""
    for angle in np.linspace(0.1, 3.0, 30):
        assert check_urdf(_tilt_and_back(float(angle))) == [], angle
    # a real tilt is still found, printed without negative zeros
    (finding,) = check_urdf(_tilt_and_back(0.3).replace('rpy="-0.3 0 0"', 'rpy="0 0 0"'))
    assert finding.code == "axis" and "-0.0" not in finding.message


@pytest.mark.parametrize(("joint", "old", "new"), [
    ("theta_1", 'xyz="0.0 0.0 0.0"', 'xyz="nan 0.0 0.0"'),
    ("beta_2", 'xyz="0.25 0.0 0.0"', 'xyz="0.25 inf 0.0"'),
    ("theta_3", 'upper="6.283185307179586"', 'upper="nan"'),
    ("theta_3", 'effort="100"', 'effort="lots"'),
    ("platform_x", 'rpy="0 0 0"', 'rpy="0 nan 0"'),
])
def test_non_finite_origin_or_limit_is_a_bad_number(joint, old, new):
    findings = check_urdf(_in_joint(CLEAN, joint, old, new))
    assert [(f.code, f.element) for f in findings] == [("bad-number", f"joint {joint!r}")]


def test_a_cycle_detached_from_the_root_is_not_a_tree(tmp_path):
    """a -> b -> a has no parentless link, so one root is found; the links the root does not
    reach are reported (Pinocchio would build a model without them)."""
    cycle = CLEAN.replace("</robot>", """  <link name="a"/>
  <link name="b"/>
  <joint name="a_to_b" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="b_to_a" type="fixed"><parent link="b"/><child link="a"/></joint>
</robot>""")
    findings = check_urdf(cycle)
    assert _codes(findings) == ["not-a-tree"]
    assert "not reachable from the root" in str(findings[0]) and "['a', 'b']" in str(findings[0])
    path = tmp_path / "cycle.urdf"
    path.write_text(cycle)
    assert main(["check-urdf", str(path)]) == 1
