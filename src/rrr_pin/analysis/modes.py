"""Assembly and working modes for a `Robot` or bare `RobotParams`.

The closed-form algebra is in the model layer (`rrr_pin.model.assembly`,
`rrr_pin.model.working_modes`) so that `Robot.assembly_modes` and `Robot.working_modes` can use
it; these functions accept either a robot or its parameters, for the grid tools of this package.
"""

from __future__ import annotations

from ..errors import InvalidInput
from ..model import assembly
from ..model import working_modes as branches
from ..model.params import RobotParams
from ..model.robot import Robot


def as_params(robot_or_params) -> RobotParams:
    """Return the `RobotParams` of a `Robot`, or the params themselves.

    Raises:
        InvalidInput: anything else.
    """
    if isinstance(robot_or_params, Robot):
        return robot_or_params.params
    if isinstance(robot_or_params, RobotParams):
        return robot_or_params
    raise InvalidInput("robot", robot_or_params, "a rrr_pin.Robot or rrr_pin.RobotParams")


def assembly_modes(robot_or_params, q_active) -> assembly.AssemblyModes:
    """Return every assembly mode of the actuated angles `q_active` [rad]: poses (n, 3)
    [m, m, rad], n <= 6, the nominal index and the singularity flags (`AssemblyModes`).

    With a `Robot` the nominal mode comes from its compiled forward kinematics; with params,
    from `kinematics.forward_kinematics`; both start at `params.nominal_pose`.
    """
    if isinstance(robot_or_params, Robot):
        return robot_or_params.assembly_modes(q_active)
    return assembly.assembly_modes(as_params(robot_or_params), q_active)


def working_modes(robot_or_params, pose) -> branches.WorkingModes:
    """Return the eight elbow branches of `pose` [m, m, rad] (`WorkingModes`), each with its
    actuated angles [rad] or reported unreachable."""
    return branches.working_modes(as_params(robot_or_params), pose)
