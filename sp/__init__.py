"""sp: a strategy planner for robotic assembly, disassembly and repair.

After NASA Goddard's *A Strategy Planner for NASA Robotics Applications* (CR-175319, 1985). The
curated API::

    import sp
    asm = sp.load("scenes/blocks_model.sp")
    plan = sp.plan(asm)                 # disassembly; operation="assembly" or "repair"
    report = sp.check(asm, plan)        # independent re-validation
    plan.save("plan.json")

``import sp`` stays light: fcl, ompl and torch are imported where they are used.
"""

from __future__ import annotations

from .errors import SpError as SpError, SceneError as SceneError, PlanError as PlanError
from .errors import PlanningError as PlanningError
from .model import Assembly as Assembly, Part as Part
from .formats import load as load, save as save

__version__ = "0.1.0"

__all__ = ["load", "save", "plan", "check", "Assembly", "Part", "Plan", "SpError", "SceneError",
           "PlanError", "PlanningError"]


# ``sp.plan`` is both the module sp/plan.py (Plan, Step, Unresolved) and callable as the planner:
# ``sp.plan(assembly, ...)`` runs :func:`sp.search.plan`. ``sp.check`` is the module sp/check.py and,
# called, :func:`sp.check.check`. (A function of the same name would be replaced by the submodule
# as soon as anything imports it.)
import types as _types  # noqa: E402

from . import check as check  # noqa: E402
from . import plan as plan  # noqa: E402


class _PlanModule(_types.ModuleType):
    def __call__(self, assembly, **options):
        """Plan ``assembly``; see :func:`sp.search.plan`."""
        from .search import plan as run
        return run(assembly, **options)


plan.__class__ = _PlanModule

from .plan import Plan as Plan  # noqa: E402
