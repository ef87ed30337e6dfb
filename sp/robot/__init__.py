"""Robots and tools: the arm models (URDF, pytorch-kinematics chains), tools and grasps, batched
inverse kinematics, and the per-step reach check that the planner and ``sp check`` use.

The submodules, each on the ones before it:

- :mod:`sp.robot.model`: robots (URDF loading, pytorch-kinematics chains, link shapes, the built-in
  robots) and the conversions between model units and metres;
- :mod:`sp.robot.tool`: tools (gripper, socket, suction), grasps and grasp candidates;
- :mod:`sp.robot.ik`: batched inverse kinematics, for one pose and along a path;
- :mod:`sp.robot.collide`: the arm and the tool against a :class:`sp.world.World`;
- :mod:`sp.robot.reach`: the per-step reach check (:class:`ReachChecker`), the base placement and
  the check of a plan's joint values (:func:`check_step_robot`).

This package re-exports their public names (``from sp.robot import ReachChecker``). torch and
pytorch-kinematics are imported by this package only; ``import sp`` does not import them.
"""

from __future__ import annotations

from .model import ROBOT_DIRS, LinkShape, Robot, random_configurations
from .tool import (TOOL_DIRS, Grasp, GripperSpec, PartGeometry, SocketSpec, SuctionSpec, Tool, default_tools,
                   grasp_candidates, part_geometry)
from .ik import IKResult, IKSettings, PathIK, flange_targets, solve_ik, solve_path_ik
from .collide import ArmCollider
from .reach import (POS_TOL, ROT_TOL, BasePlacement, ReachChecker, ReachOptions, ReachResult, base_pose,
                    check_step_robot, parse_pose, reach_checker, verify_robot_step)

__all__ = [
    "Robot", "LinkShape", "Tool", "GripperSpec", "SocketSpec", "SuctionSpec", "Grasp", "default_tools",
    "PartGeometry", "part_geometry", "grasp_candidates", "BasePlacement", "base_pose", "parse_pose",
    "IKSettings", "IKResult", "PathIK", "solve_ik", "solve_path_ik", "flange_targets", "random_configurations",
    "ArmCollider", "ReachChecker", "ReachResult", "ReachOptions", "reach_checker", "check_step_robot",
    "verify_robot_step", "POS_TOL", "ROT_TOL", "ROBOT_DIRS", "TOOL_DIRS",
]
