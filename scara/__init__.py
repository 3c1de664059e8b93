"""scara: a cross-checked model of the course report's 3RP SCARA arm.

SI units inside (m, rad, kg, kg m^2, N, N m); joint vector q = (theta1, theta2,
theta3, d4). The parameter file ``scara/data/scara.toml`` is the single source of truth.
"""

from scara.dynamics import EquationsOfMotion, equations_of_motion
from scara.errors import (
    InputError,
    JointLimitError,
    OrientationError,
    ParameterError,
    ScaraError,
    UnreachableError,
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
from scara.newton_euler import NewtonEulerResult
from scara.params import RobotParams, default_params, load_params
from scara.simulation import Simulation, simulate
from scara.trajectory import QuinticTrajectory, between_poses, branch_switch, trajectory_torques
from scara.urdf import generate_urdf, write_urdf

__version__ = "0.1.0"

__all__ = [
    "EquationsOfMotion",
    "IKBatch",
    "IKSolution",
    "InputError",
    "JointLimitError",
    "NewtonEulerResult",
    "OrientationError",
    "ParameterError",
    "QuinticTrajectory",
    "Robot",
    "RobotParams",
    "ScaraError",
    "ScaraGeometry",
    "Simulation",
    "UnreachableError",
    "__version__",
    "between_poses",
    "branch_switch",
    "default_params",
    "equations_of_motion",
    "forward_kinematics",
    "generate_urdf",
    "inverse_kinematics",
    "inverse_kinematics_batch",
    "load_params",
    "matrix_from_pose",
    "pose_from_matrix",
    "scara_geometry",
    "simulate",
    "trajectory_torques",
    "write_urdf",
]
