"""scara: a cross-checked model of the course report's 3RP SCARA arm.

SI units inside (m, rad, kg, kg m^2, N, N m); joint vector q = (theta1, theta2,
theta3, d4). The parameter file ``scara/data/scara.toml`` is the single source of truth.
"""

from scara.errors import (
    InputError,
    JointLimitError,
    MissingDependencyError,
    OrientationError,
    ParameterError,
    PortInUseError,
    ScaraError,
    UnreachableError,
    ViewerError,
)
from scara.jacobian import (  # issue 3
    Singularity,
    condition_number,
    geometric_jacobian,
    jacobian_derivative,
    manipulability,
    singularity,
    task_determinant,
    task_jacobian,
    task_jacobian_derivative,
    tool_jacobian,
    tool_jacobian_derivative,
)
from scara.kinematics import (
    IKBatch,
    IKSolution,
    ScaraGeometry,
    forward_kinematics,
    inverse_kinematics,
    inverse_kinematics_batch,
    matrix_from_pose,
    pose_from_matrix,
    scara_geometry,
)
from scara.model import Robot
from scara.numerical_ik import NumericalIKBatch, NumericalIKResult  # issue 3
from scara.params import RobotParams, default_params, load_params
from scara.urdf import generate_urdf, write_urdf
from scara.workspace import Workspace, draw_workspace, workspace  # issue 3

__version__ = "0.1.0"

__all__ = [
    "IKBatch",
    "IKSolution",
    "InputError",
    "JointLimitError",
    "MissingDependencyError",
    "NumericalIKBatch",
    "NumericalIKResult",
    "OrientationError",
    "ParameterError",
    "PortInUseError",
    "Robot",
    "RobotParams",
    "ScaraError",
    "ScaraGeometry",
    "Singularity",
    "UnreachableError",
    "ViewerError",
    "Workspace",
    "__version__",
    "condition_number",
    "default_params",
    "draw_workspace",
    "forward_kinematics",
    "generate_urdf",
    "geometric_jacobian",
    "inverse_kinematics",
    "inverse_kinematics_batch",
    "jacobian_derivative",
    "load_params",
    "manipulability",
    "matrix_from_pose",
    "pose_from_matrix",
    "scara_geometry",
    "singularity",
    "task_determinant",
    "task_jacobian",
    "task_jacobian_derivative",
    "tool_jacobian",
    "tool_jacobian_derivative",
    "workspace",
    "write_urdf",
]
