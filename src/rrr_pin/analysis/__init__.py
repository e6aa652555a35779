"""Mechanism analysis: assembly and working modes, singularity loci, workspaces, index maps."""

from .modes import as_params, assembly_modes, working_modes

__all__ = ["as_params", "assembly_modes", "working_modes"]
