"""CSG trees to manifold3d solids: the limits on trees, and their evaluation (iterative, chains of
one operator at once)."""

from __future__ import annotations

from .. import model as m
from ..errors import SceneError
from .kernel import manifold3d_module, manifold_errors
from .primitives import primitive_manifold
from .tessellation import DEFAULT_TESSELLATION, Tessellation

__all__ = ["MAX_CSG_DEPTH", "MAX_CSG_PRIMITIVES", "tree_depth", "check_tree", "operands", "solid_manifold"]


#: The largest CSG tree sp meshes: Boolean operations nested at most this deep in one part ...
MAX_CSG_DEPTH = 10_000
#: ... and at most this many primitives in one part (each distinct primitive once per polarity, as
#: :func:`sp.model.primitives` counts them). Beyond either, reading (``.sp``, IGES) and meshing give a
#: SceneError. Within them, time depends on the geometry: manifold3d unites 10,000 disjoint boxes in
#: about 2 s on a 2-core machine, but cuts 10,000 pockets into one plate in minutes.
MAX_CSG_PRIMITIVES = 10_000


def tree_depth(node) -> int:
    """How deep Boolean operations nest in a tree (0 for a primitive); iterative, and linear in the
    number of distinct nodes (a shared subtree is measured once)."""
    depth: dict[int, int] = {}
    stack: list[tuple[object, bool]] = [(node, False)]
    while stack:
        n, done = stack.pop()
        if id(n) in depth:
            continue
        if not isinstance(n, m.Boolean):
            depth[id(n)] = 0
        elif done:
            depth[id(n)] = 1 + max(depth[id(n.a)], depth[id(n.b)])
        else:
            stack.append((n, True))
            stack.append((n.b, False))
            stack.append((n.a, False))
    return depth[id(node)]


def check_tree(node, what: str = "the solid") -> None:
    """A SceneError where a tree is beyond :data:`MAX_CSG_DEPTH` or :data:`MAX_CSG_PRIMITIVES`."""
    if isinstance(node, m.Boolean):
        d = tree_depth(node)
        if d > MAX_CSG_DEPTH:
            raise SceneError(f"{what} nests Boolean operations {d} deep; sp meshes trees up to "
                             f"{MAX_CSG_DEPTH} deep")
        k = len(m.primitives(node))
        if k > MAX_CSG_PRIMITIVES:
            raise SceneError(f"{what} has {k} primitives; sp meshes up to {MAX_CSG_PRIMITIVES} per part")


def operands(n) -> tuple[str, object, list]:
    """An n-ary view of a Boolean node: ``("add", None, [ops])`` for a union chain,
    ``("intersect", None, [ops])`` for an intersection chain, ``("subtract", first, [cavities])``
    for a left-deep chain of differences ``((a - b1) - b2) - ...``. Union and intersection are
    idempotent, so an operand that occurs more than once in a chain (the same node) is taken once:
    manifold3d's batch of n copies of one solid costs about n^2, and a chain over shared subtrees
    (``s1 = s0 + s0``, ``s2 = s1 + s1``, ...) would otherwise expand exponentially."""
    if isinstance(n, m.Difference):
        cavities = []
        x = n
        while isinstance(x, m.Difference):
            cavities.append(x.b)
            x = x.a
        cavities.reverse()
        return "subtract", x, cavities
    kind = m.Union if isinstance(n, m.Union) else m.Intersection
    ops, stack, seen = [], [n], set()
    while stack:
        x = stack.pop()
        if id(x) in seen:
            continue
        seen.add(id(x))
        if isinstance(x, kind):
            stack.append(x.b)
            stack.append(x.a)
        else:
            ops.append(x)
    return ("add" if kind is m.Union else "intersect"), None, ops


def solid_manifold(node, *, erosion: float = 0.0, tess: Tessellation = DEFAULT_TESSELLATION):
    """The manifold3d solid of a CSG tree (iterative: deep trees are fine).

    Chains of the same operator are evaluated at once (``batch_boolean``): a plate minus a
    thousand holes is one union of the holes and one subtraction, not a thousand subtractions.
    ``erosion`` shrinks material and grows cavities by that distance (>= 0).
    """
    mf = manifold3d_module()
    if erosion < 0:
        raise ValueError("erosion must be >= 0")
    check_tree(node)
    out: dict[tuple, object] = {}
    stack: list[tuple[object, int, bool]] = [(node, 1, False)]
    while stack:
        n, sign, done = stack.pop()
        key = (id(n), sign)
        if key in out:
            continue
        if isinstance(n, m.Boolean):
            kind, first, ops = operands(n)
            if not done:
                stack.append((n, sign, True))
                if kind == "subtract":
                    stack.extend((c, -sign, False) for c in reversed(ops))
                    stack.append((first, sign, False))
                else:
                    stack.extend((c, sign, False) for c in reversed(ops))
                continue
            if kind == "subtract":
                holes = [out[(id(c), -sign)] for c in ops]
                cut = holes[0] if len(holes) == 1 else mf.Manifold.batch_boolean(holes, mf.OpType.Add)
                out[key] = out[(id(first), sign)] - cut
            else:
                parts = [out[(id(c), sign)] for c in ops]
                op = mf.OpType.Add if kind == "add" else mf.OpType.Intersect
                out[key] = parts[0] if len(parts) == 1 else mf.Manifold.batch_boolean(parts, op)
        else:
            try:
                out[key] = primitive_manifold(n, sign, erosion, tess)
            except ValueError as ex:
                raise SceneError(f"cannot mesh {type(n).__name__}: {ex}", entity=getattr(n, "name", None)) \
                    from None
            except manifold_errors(mf) as ex:
                # manifold3d's own checks (Clipper2's "Values exceed permitted range"): no entity, so
                # that part_manifold names the part
                name = getattr(n, "name", None)
                raise SceneError(f"cannot mesh {type(n).__name__}{f' {name!r}' if name else ''}: {ex}") \
                    from None
    result = out[(id(node), 1)]
    if result.status() != mf.Error.NoError:
        raise SceneError(f"CSG failed: {result.status()}")
    return result
