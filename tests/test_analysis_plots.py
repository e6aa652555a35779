"""The analysis figures and the workspace maps written to disk."""

import numpy as np
import pytest

from rrr_pin import Robot
from rrr_pin.analysis import constant_orientation_workspace
from rrr_pin.analysis.plots import plot_assembly_modes, write_workspace_maps
from rrr_pin.sim.trajectory import circle


@pytest.fixture(scope="module")
def robot():
    return Robot.from_profile("paper")


def test_write_workspace_maps_writes_pngs_and_an_npz_atomically(robot, tmp_path):
    poses = circle()(np.linspace(0, 6.3, 50))[0]
    written = write_workspace_maps(robot, 0.0, "+++", tmp_path / "maps", paths={"circle": poses},
                                   resolution=120, map_resolution=60)
    assert set(written) == {"workspace", "singularity", "condition", "npz"}
    for name in ("workspace", "singularity", "condition"):
        assert written[name].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in (tmp_path / "maps").iterdir()) == [
        "condition.png", "maps.npz", "singularity.png", "workspace.png"]  # no temporary left
    data = np.load(written["npz"])
    assert str(data["mode"]) == "+++" and data["reach_margin"].shape == (len(data["y"]),
                                                                         len(data["x"]))
    assert float(data["area"]) == pytest.approx(
        constant_orientation_workspace(robot, 0.0, resolution=120).area)
    offsets = data["type2_offsets"]
    assert offsets[0] == 0 and offsets[-1] == len(data["type2_points"])
    assert not np.any(np.isnan(data["condition"]))


def test_a_failed_write_leaves_the_previous_file_and_no_temporary(robot, tmp_path, monkeypatch):
    write_workspace_maps(robot, 0.0, None, tmp_path, resolution=60, map_resolution=30)
    before = (tmp_path / "maps.npz").read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", broken)
    with pytest.raises(OSError, match="disk full"):
        write_workspace_maps(robot, 0.3, None, tmp_path, resolution=60, map_resolution=30)
    assert (tmp_path / "maps.npz").read_bytes() == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_assembly_modes_figure_has_one_panel_per_mode(robot):
    modes = robot.assembly_modes(robot.inverse_kinematics([0.22, 0.17, 0.4]))
    fig = plot_assembly_modes(robot, modes)
    assert len(fig.axes) == modes.count >= 2
    assert "(nominal)" in fig.axes[modes.nominal_index].get_title()
