"""Removal-path planners behind one protocol (:class:`sp.query.RemovalPlanner`).

- ``straight`` (:mod:`planners.straight`): straight moves along the part's principal axes.
- ``axis-path`` (:mod:`planners.axis_path`): multi-segment moves along principal axes.
- ``follow`` (:mod:`planners.follow`): along the centreline of a rod, or round an arc.
- ``hinge`` (:mod:`planners.hinge`): slide along a pin and swing about a hinge on it, or turn about
  it (a screw).
- ``ompl-se3`` / ``ompl-r3`` and named OMPL planners (:mod:`planners.ompl_se3`): sampling-based
  SE(3) and translation-only queries.

What they all need (the time budget, the refusals, the motion check of a path at the fine
resolution, shortcuts, straight exits) is :mod:`planners.kit`; each module above holds only its own
idea. ``docs/example_planner.py`` is a small planner written with the kit alone.

They register under the ``sp.planners`` entry-point group in ``pyproject.toml``; the search gets
planner objects and never imports this package.
"""
