"""Mechanism analysis: assembly and working modes, singularity loci, workspaces, index maps.

Layer 3 (docs/design.md): imports errors, conventions and model only. The closed-form direct
and inverse kinematics behind `assembly_modes` and `working_modes` live in the model layer
(`rrr_pin.model.assembly`, `rrr_pin.model.working_modes`) so that `Robot` offers them too.

>>> from rrr_pin import Robot, analysis
>>> robot = Robot.from_profile("paper")
>>> modes = robot.assembly_modes(robot.inverse_kinematics([0.21, 0.21, 0.0]))
>>> modes.count, modes.nominal_index, modes.near_singular
(4, 0, False)
>>> round(analysis.constant_orientation_workspace(robot, 0.0).area, 4)  # [m^2]
0.1675
"""

from .indices import INDICES, IndexMap, index_map, index_values
from .margins import TrajectoryMargins, margins_report, trajectory_margins
from .modes import as_params, assembly_modes, modes_table, working_modes
from .plots import write_workspace_maps
from .singularity import (
    SingularityLocus,
    distance_to_singularity,
    trace_type1_locus,
    trace_type2_locus,
)
from .workspace import (
    Workspace,
    constant_orientation_workspace,
    dexterous_workspace,
    total_orientation_workspace,
)

__all__ = [
    "INDICES",
    "IndexMap",
    "SingularityLocus",
    "TrajectoryMargins",
    "Workspace",
    "as_params",
    "assembly_modes",
    "constant_orientation_workspace",
    "dexterous_workspace",
    "distance_to_singularity",
    "index_map",
    "index_values",
    "margins_report",
    "modes_table",
    "total_orientation_workspace",
    "trace_type1_locus",
    "trace_type2_locus",
    "trajectory_margins",
    "working_modes",
    "write_workspace_maps",
]
