"""scara: a cross-checked model of the course report's 3RP SCARA arm.

SI units inside (m, rad, kg, kg m^2, N, N m); joint vector q = (theta1, theta2,
theta3, d4). The parameter file ``scara/data/scara.toml`` is the single source of truth.
"""

from scara.errors import (
    InputError,
    JointLimitError,
    OrientationError,
    ParameterError,
    PortInUseError,
    ScaraError,
    UnreachableError,
    ViewerError,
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
from scara.params import RobotParams, default_params, load_params
from scara.urdf import generate_urdf, write_urdf

__version__ = "0.1.0"

__all__ = [
    "IKBatch",
    "IKSolution",
    "InputError",
    "JointLimitError",
    "OrientationError",
    "ParameterError",
    "PortInUseError",
    "Robot",
    "RobotParams",
    "ScaraError",
    "ScaraGeometry",
    "UnreachableError",
    "ViewerError",
    "__version__",
    "default_params",
    "forward_kinematics",
    "generate_urdf",
    "inverse_kinematics",
    "inverse_kinematics_batch",
    "load_params",
    "matrix_from_pose",
    "pose_from_matrix",
    "scara_geometry",
    "write_urdf",
]
