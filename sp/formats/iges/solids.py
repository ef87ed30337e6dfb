"""Solids (150-168, 162, 164, 180, 184, 308/408, 430): the part of the translator
(:class:`~sp.formats.iges.translate.Translator`) that builds each solid entity once in its own
definition space, bottom-up with an explicit stack (memoised by DE), and folds the reverse-Polish
Boolean trees (180) into :mod:`sp.model` trees."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ... import geometry as g
from ... import model as m
from ...errors import IgesError
from ...mesh import MAX_CSG_DEPTH
from .curves import without_normals
from .entities import (CURVES, MAX_PRIMITIVES, PRIMITIVES, SOLIDS, SP_AXIS, TWO_PI, TYPE_NAMES, Unsupported,
                       unsupported_reason)
from .params import Params, is_identity

__all__ = ["SolidTranslation"]


class SolidTranslation:
    """The solid methods of the translator, a mixin: it uses the translator's ``entries``,
    ``params``, ``check_pointer``, ``placement``, ``place``, ``resolve``, ``name_of``, ``sp_value``,
    ``profile``, ``implied_none``, ``path``, ``warnings`` and the memos ``_local`` and ``_size``."""

    def solid_children(self, de: int) -> list[int]:
        """The solid entities whose local geometry ``de`` needs (no curves)."""
        e = self.entries[de]
        t = e.type
        p = self.params(de)
        if t == 180:
            n = p.count(1, "number of items N", 1)
            out = []
            for k in range(2, 2 + n):
                v = p.int(k, f"item {k - 1}")
                if v < 0:
                    out.append(self.check_pointer(-v, p, k, f"operand (item {k - 1})"))
            return out
        if t == 184:
            n = p.count(1, "number of items N", 2)
            return [p.pointer(k, f"item {k - 1}") for k in range(2, 2 + n)]
        if t == 430:
            return [p.pointer(1, "solid")]
        if t == 408:
            d = p.pointer(1, "subfigure definition")
            if self.entries[d].type != 308:
                raise p.error(f"parameter 1 points to DE {d}, a {TYPE_NAMES.get(self.entries[d].type, '?')}"
                              f" ({self.entries[d].type}), not a 308 subfigure definition", 1)
            return [x for x in self.members(d) if self.entries[x].type in SOLIDS | {186}]
        if t == 308:
            return [x for x in self.members(de) if self.entries[x].type in SOLIDS | {186}]
        return []

    def members(self, d: int) -> list[int]:
        p = self.params(d)
        n = p.count(3, "number of members N", 1, minimum=0)
        return [p.pointer(k, f"member {k - 3}") for k in range(4, 4 + n)]

    def local(self, root: int):
        """The solid of entity ``root`` in its definition space (None: it holds no solid).

        Bottom-up with an explicit stack; results (and Unsupported failures) are memoised."""
        if root in self._local:
            return self._get_local(root)
        stack: list[tuple[int, bool]] = [(root, False)]
        onpath: dict[int, int] = {}
        while stack:
            de, done = stack.pop()
            if de in self._local:
                if done:
                    onpath.pop(de, None)
                continue
            if done:
                try:
                    self._local[de] = self._build(de)
                except Unsupported as u:
                    self._local[de] = u
                onpath.pop(de, None)
                continue
            if de in onpath:
                e = self.entries[de]
                raise IgesError(f"{TYPE_NAMES.get(e.type, e.type)} ({e.type}) contains itself (a "
                                "pointer cycle)", path=self.path, line=e.pd_line, entity=e.where)
            e = self.entries[de]
            if e.type not in SOLIDS | {308}:
                if e.type in CURVES | {124, 116, 406, 0}:
                    raise IgesError(f"a {TYPE_NAMES.get(e.type, e.type)} ({e.type}) is used where a "
                                    "solid is expected", path=self.path, line=e.line, entity=e.where)
                self._local[de] = Unsupported(e.type, de, unsupported_reason(e.type))
                continue
            onpath[de] = 1
            stack.append((de, True))
            for c in self.solid_children(de):
                if c in onpath:
                    ce = self.entries[c]
                    raise IgesError(f"{TYPE_NAMES.get(ce.type, ce.type)} ({ce.type}) at DE {c} "
                                    f"contains itself through DE {de} (a pointer cycle)",
                                    path=self.path, line=e.pd_line, entity=e.where)
                if c not in self._local:
                    stack.append((c, False))
        return self._get_local(root)

    def _get_local(self, de: int):
        v = self._local[de]
        if isinstance(v, Unsupported):
            raise v
        return v

    def _child(self, de: int):
        """A child solid placed in its parent's definition space."""
        node = self._get_local(de)
        return self.place(node, self.placement(de), de)

    def _add_size(self, de: int, *children: int, own: int = 0) -> None:
        n = own + sum(self._size.get(c, 0) for c in children)
        if n > MAX_PRIMITIVES:
            e = self.entries[de]
            raise IgesError(f"{TYPE_NAMES.get(e.type, e.type)} ({e.type}) expands to more than "
                            f"{MAX_PRIMITIVES} primitives (entities referenced many times over)",
                            path=self.path, line=e.pd_line, entity=e.where)
        self._size[de] = n

    def _build(self, de: int):
        e = self.entries[de]
        t = e.type
        p = self.params(de)
        name = self.name_of(de)
        with np.errstate(all="ignore"):
            if t in PRIMITIVES:
                self._add_size(de, own=1)
                return self._primitive(de, p, name)
            if t == 180:
                return self._tree(de, p, name)
            if t == 430:
                ref = p.pointer(1, "solid")
                self._add_size(de, ref)
                node = self._child(ref)
                if node is None:
                    raise p.error(f"the instanced entity DE {ref} holds no solid", 1)
                return node
            if t == 184:
                items = self.assembly_items(de)
                self._add_size(de, *[i for i, _ in items])
                return _union([self.place(self._child(i), M, i) for i, M in items], name)
            if t in (408, 308):
                kids = self.solid_children(de)
                self._add_size(de, *kids)
                S = self.instance_map(p) if t == 408 else None
                solids = [self.place(self._child(c), S, c) for c in kids]
                solids = [s for s in solids if s is not None]
                if not solids:
                    return None
                return _union(solids, None)
        raise AssertionError(t)  # pragma: no cover

    def instance_map(self, p: Params):
        """The scale of a 408 about its definition's origin (None: 1)."""
        s = p.positive(5, "scale S", 1.0)
        return None if s == 1.0 else np.diag([s, s, s, 1.0])

    def assembly_items(self, de: int) -> list[tuple[int, object]]:
        p = self.params(de)
        n = p.count(1, "number of items N", 2)
        out = []
        for k in range(2, 2 + n):
            item = p.pointer(k, f"item {k - 1}")
            mp = p.pointer(2 + n + (k - 2), f"matrix of item {k - 1}", allow_zero=True)
            M = None
            if mp:
                if self.entries[mp].type != 124:
                    raise p.error(f"the matrix of item {k - 1} is DE {mp}, not a 124 transformation "
                                  "matrix", 2 + n + (k - 2))
                M = self.resolve(mp, p.e)
                M = None if is_identity(M) else M
            out.append((item, M))
        return out

    def _tree(self, de: int, p: Params, name):
        depths = self.__dict__.setdefault("_csg_depth", {})  # DE of a tree -> its Boolean depth
        n = p.count(1, "number of items N", 1)
        stack: list = []
        level: list[int] = []  # the Boolean depth of each item on the stack
        kids = []
        for k in range(2, 2 + n):
            v = p.int(k, f"item {k - 1}")
            if v < 0:
                c = self.check_pointer(-v, p, k, f"operand (item {k - 1})")
                node = self._child(c)
                if node is None:
                    raise p.error(f"operand DE {c} holds no solid", k)
                kids.append(c)
                stack.append(node)
                level.append(depths.get(c, 0))
            elif v in (1, 2, 3):
                if len(stack) < 2:
                    raise p.error(f"item {k - 1} (operator {v}) needs two operands, but only "
                                  f"{len(stack)} precede it", k)
                b = stack.pop()
                a = stack.pop()
                stack.append((m.Union, m.Intersection, m.Difference)[v - 1](a, b))
                d = 1 + max(level.pop(), level.pop())
                if d > MAX_CSG_DEPTH:
                    raise p.error(f"item {k - 1}: Boolean operations nest more than {MAX_CSG_DEPTH} deep "
                                  "(through the trees this one references); sp reads trees up to that "
                                  "depth", k)
                level.append(d)
            else:
                raise p.error(f"item {k - 1} is {v}: an operand is a negative DE pointer and an "
                              "operator is 1 (union), 2 (intersection) or 3 (difference)", k)
        if len(stack) != 1:
            raise p.error(f"the postfix list leaves {len(stack)} results instead of one (an "
                          "operator is missing)" if stack else "the postfix list is empty", 1)
        self._add_size(de, *kids)
        depths[de] = level[0]
        node = stack[0]
        if name is not None and isinstance(node, m.Boolean):
            node = replace(node, name=name)
        return node

    def _primitive(self, de: int, p: Params, name):
        t = p.e.type
        Z, X, ORIGIN = (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        if t == 150:
            size = np.array([p.positive(k, "LXYZ"[k]) for k in (1, 2, 3)])
            return m.Block(size, p.vec(4, "corner", ORIGIN), p.direction(7, "local X axis", X),
                           p.direction(10, "local Z axis", Z), name=name)
        if t == 152:
            size = np.array([p.positive(k, "LXYZ"[k]) for k in (1, 2, 3)])
            ltx = p.real(4, "LTX")
            if not 0 <= ltx <= size[0]:
                raise p.error(f"parameter 4 (LTX) must be between 0 and LX = {size[0]!r}, got {ltx!r}", 4)
            return m.Wedge(size, ltx, p.vec(5, "corner", ORIGIN), p.direction(8, "local X axis", X),
                           p.direction(11, "local Z axis", Z), name=name)
        if t == 154:
            return m.Cylinder(p.positive(1, "height H"), p.positive(2, "radius R"),
                              p.vec(3, "face centre", ORIGIN), p.direction(6, "axis", Z), name=name)
        if t == 156:
            h, r1 = p.positive(1, "height H"), p.positive(2, "radius R1")
            r2 = p.real(3, "radius R2", 0.0)
            if not 0 <= r2 <= r1:
                raise p.error(f"parameter 3 (R2) must be between 0 and R1 = {r1!r}, got {r2!r}", 3)
            return m.ConeFrustum(h, r1, r2, p.vec(4, "face centre", ORIGIN), p.direction(7, "axis", Z),
                                 name=name)
        if t == 158:
            return m.Sphere(p.positive(1, "radius R"), p.vec(2, "centre", ORIGIN), name=name)
        if t == 160:
            r1, r2 = p.positive(1, "major radius R1"), p.positive(2, "minor radius R2")
            if not r2 < r1:
                raise p.error(f"the minor radius R2 = {r2!r} must be smaller than R1 = {r1!r}", 2)
            return m.Torus(r1, r2, p.vec(3, "centre", ORIGIN), p.direction(6, "axis", Z), name=name)
        if t == 168:
            L = np.array([p.positive(k, "LXYZ"[k]) for k in (1, 2, 3)])
            return m.Ellipsoid(L, p.vec(4, "centre", ORIGIN), p.direction(7, "local X axis", X),
                               p.direction(10, "local Z axis", Z), name=name)
        if t == 164:
            c = p.pointer(1, "profile curve")
            L = p.positive(2, "length L")
            d = p.direction(3, "direction", Z)
            nd = float(np.linalg.norm(d))
            if abs(nd - 1.0) > 1e-9:
                d = d / nd
            vec = L * d
            if not np.all(np.isfinite(vec)):
                raise p.error("the extrusion vector overflows", 2)
            curve = self._profile_or_fail(c, p)
            curve = self.implied_none(curve, d)
            return m.LexSolid(curve, vec, name=name)
        if t == 162:
            c = p.pointer(1, "profile curve")
            f = p.real(2, "fraction of a turn F", 1.0)
            if not f > 0:
                raise p.error(f"parameter 2 (fraction of a turn) must be greater than 0, got {f!r}", 2)
            if f > 1.0:
                self.warnings.append(f"DE {de}: fraction of a turn {f!r} > 1 is read as a full turn")
                f = 1.0
            a0 = p.vec(3, "axis point", ORIGIN)
            d = p.direction(6, "axis direction", Z)
            dn = g.unit(d)
            end = self.sp_value(de, SP_AXIS)
            if end is not None and float(np.linalg.norm(end - a0)) > 0 and float(
                    np.linalg.norm(g.unit(end - a0) - dn)) < 1e-9:
                axis = m.Line(a0, end)
            else:
                axis = m.Line(a0, a0 + d)

            def to_axis(start, end, tol):
                segs = []
                pe = a0 + np.dot(end - a0, dn) * dn
                ps = a0 + np.dot(start - a0, dn) * dn
                for u, v in ((end, pe), (pe, ps), (ps, start)):
                    if float(np.linalg.norm(v - u)) > tol:
                        segs.append(m.Line(u, v))
                return segs

            closure = to_axis if p.e.form == 0 else None
            curve = self._profile_or_fail(c, p, closure)
            rs = m.RevSolid(axis, curve, 0.0, 0.0 if f == 1.0 else f * TWO_PI, name=name)
            try:
                implied = g.revsolid_plane_normal(replace(rs, curve=without_normals(curve)))
            except ValueError as err:
                raise p.error(f"the profile: {err}", 1) from None
            return replace(rs, curve=self.implied_none(curve, implied))
        raise AssertionError(t)  # pragma: no cover

    def _profile_or_fail(self, c: int, p: Params, closure=None):
        try:
            return self.profile(c, p.e, closure)
        except Unsupported as u:
            raise Unsupported(u.etype, u.de, f"{u.reason} (it is the profile of DE {p.e.de})") from None


def _union(nodes: list, name):
    nodes = [n for n in nodes if n is not None]
    if not nodes:
        return None
    acc = nodes[0]
    for n in nodes[1:]:
        acc = m.Union(acc, n)
    if name is not None and isinstance(acc, m.Boolean):
        acc = replace(acc, name=name)
    return acc

