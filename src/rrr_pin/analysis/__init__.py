"""Mechanism analysis: assembly and working modes, singularity loci, workspaces, index maps."""

from .indices import INDICES, IndexMap, index_map, index_values
from .margins import TrajectoryMargins, margins_report, trajectory_margins
from .modes import as_params, assembly_modes, working_modes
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
    "total_orientation_workspace",
    "trace_type1_locus",
    "trace_type2_locus",
    "trajectory_margins",
    "working_modes",
    "write_workspace_maps",
]
