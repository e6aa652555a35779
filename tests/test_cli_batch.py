"""`rrr-pin batch`: the table it writes holds the numbers of single `simulate` runs."""

import pyarrow.csv as pcsv
import pyarrow.parquet as pq
import pytest

from rrr_pin.cli.main import main
from rrr_pin.control import ComputedTorque
from rrr_pin.model.robot import Robot
from rrr_pin.sim import GaussianDisturbance, simulate
from rrr_pin.sim.metrics import metrics
from rrr_pin.sim.trajectory import circle


def test_batch_writes_one_row_per_rollout_with_the_metrics_of_simulate(tmp_path, capsys,
                                                                        paper_robot):
    out = tmp_path / "runs.csv"
    assert main(["batch", "--seeds", "3", "--model-errors", "0,0.2", "--initial-errors",
                 "0,0.01", "--duration", "0.2", "-o", str(out)]) == 0
    table = pcsv.read_csv(out).to_pylist()
    assert len(table) == 12 and all(row["ok"] for row in table)
    printed = capsys.readouterr().out
    assert "| 0.2 | 0.01 | 3/3 |" in printed and f"wrote {out} (12 rows)" in printed
    row = next(r for r in table if (r["seed"], r["model_error"], r["initial_error"])
               == (2, 0.2, 0.01))
    plant = Robot(paper_robot.params.with_inertia_error(0.2))
    one = metrics(simulate(plant, ComputedTorque(paper_robot), circle(), duration=0.2,
                           disturbance=GaussianDisturbance(), seed=2, initial_error=0.01))
    for key in ("rms_joint_error_rad", "max_abs_torque_Nm", "rms_pose_error_m"):
        assert row[key] == pytest.approx(one[key], rel=1e-15)


def test_batch_writes_parquet_and_refuses_other_names(tmp_path, capsys):
    assert main(["batch", "--seeds", "2", "--duration", "0.05", "-o",
                 str(tmp_path / "runs.parquet")]) == 0
    assert pq.read_table(tmp_path / "runs.parquet").num_rows == 2
    assert main(["batch", "--seeds", "2", "-o", str(tmp_path / "runs.txt")]) == 2
    assert ".csv or .parquet" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["batch", "--model-errors", "a,b"])
