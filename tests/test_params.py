import math

import pytest

from rrr_pin import InvalidInput, LinkParams, PlatformParams, Robot, RobotParams, profile
from rrr_pin.errors import InvalidType


def test_paper_profile_is_table_1():
    p = profile("paper")
    assert (p.base_side, p.active.length, p.distal.length) == (0.5, 0.25, 0.1667)
    assert (p.active.mass, p.distal.mass, p.platform.mass) == (0.468, 0.312, 0.234)
    assert p.platform.inertia_z == pytest.approx(p.platform.mass * 0.125**2 / 2, rel=1e-4)
    # the links are uniform rods: I_z = m l^2 / 12 (Table 1 to its printed precision)
    for link in (p.active, p.distal):
        assert link.inertia_z == pytest.approx(link.mass * link.length**2 / 12, rel=1e-3)


def test_prototype_is_geometrically_similar_at_0_7():
    paper, proto = profile("paper"), profile("prototype")
    assert proto.base_side == pytest.approx(0.35)
    assert proto.active.length == pytest.approx(0.7 * paper.active.length)
    assert proto.platform.mass == pytest.approx(0.343 * paper.platform.mass)
    assert proto.distal.inertia_z == pytest.approx(0.7**5 * paper.distal.inertia_z)
    # P1 of the servo experiment is the prototype base centroid
    assert proto.base_joints.mean(axis=0) == pytest.approx([0.175, 0.175 / math.sqrt(3)])


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: LinkParams(-0.1, 1.0, 1.0), r"link\.length: expected a finite number > 0 \[m\]"),
        (lambda: LinkParams(0.1, float("nan"), 1.0), r"link\.mass: .* got nan"),
        (lambda: PlatformParams(0.1, 1.0, 0.0), r"platform\.inertia_z: .*> 0 \[kg m\^2\]"),
        (lambda: RobotParams(base_side=0.0), r"base_side"),
        (lambda: RobotParams(working_mode=(1, 0, 1)), r"working_mode: expected three values"),
        (lambda: RobotParams(gravity=(0, 0)), r"gravity: expected three finite"),
        (lambda: RobotParams(gravity=(0, 0, "x")), r"gravity\[2\]: expected a finite number"),
        (lambda: RobotParams(platform=PlatformParams(0.4, 1, 1)), r"below base_side/sqrt\(3\)"),
        (lambda: profile("huge"), r"profile: expected one of paper, prototype, got 'huge'"),
        (lambda: RobotParams().scaled(0), r"factor: expected a finite number in \(0, 1000\)"),
        (lambda: RobotParams().with_inertia_error(-1.5), r"in \(-1, 100\]"),
    ],
)
def test_invalid_params_name_field_and_range(build, match):
    with pytest.raises(InvalidInput, match=match):
        build()


def test_a_wrong_type_is_an_invalid_type():
    with pytest.raises(InvalidType, match=r"params\.active: expected a LinkParams"):
        RobotParams(active=PlatformParams(0.1, 1.0, 1.0))
    with pytest.raises(InvalidType, match=r"params: expected a RobotParams"):
        Robot({"base_side": 0.5})
    with pytest.raises(TypeError):  # still a TypeError for whoever catches that
        Robot("paper")


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_save_load_round_trip(tmp_path, suffix):
    params = profile("prototype").with_inertia_error(0.2)
    path = tmp_path / f"p{suffix}"
    params.save(path)
    assert RobotParams.load(path) == params


def test_load_rejects_bad_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("base_side = [")
    with pytest.raises(InvalidInput, match="params file: expected valid TOML or JSON"):
        RobotParams.load(bad)
    extra = tmp_path / "extra.json"
    extra.write_text('{"base_side": 0.5, "colour": "red"}')
    with pytest.raises(InvalidInput, match=r"params fields: expected fields among .*, "
                       r"got \['colour'\]"):
        RobotParams.load(extra)
    partial = tmp_path / "partial.json"
    partial.write_text('{"active": {"length": 0.2}}')
    with pytest.raises(InvalidInput, match=r"params\.active: expected exactly the fields"):
        RobotParams.load(partial)
    negative = tmp_path / "negative.json"
    negative.write_text('{"distal": {"length": 0.2, "mass": -1, "inertia_z": 1e-3}}')
    with pytest.raises(InvalidInput, match=r"params\.distal\.mass: expected a finite number > 0"):
        RobotParams.load(negative)
    with pytest.raises(InvalidInput, match=r"\.toml or \.json"):
        RobotParams.load(tmp_path / "p.yaml")
    with pytest.raises(InvalidInput, match=r"params file: expected a readable file"):
        RobotParams.load(tmp_path / "missing.toml")
