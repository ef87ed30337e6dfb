"""Robots and tools: the arm models (URDF, pytorch-kinematics chains), tools and grasps, batched
inverse kinematics, and the per-step reach check that the planner and ``sp check`` use."""

from __future__ import annotations

from .reach import *  # noqa: F401,F403
from .reach import __all__ as __all__  # noqa: F401
