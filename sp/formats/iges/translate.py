"""IGES entities to :mod:`sp.model`: the seed's "ingest" step.

Every curve and primitive of the subset is translated, every part is named, every transformation
matrix (chains of 124, 408 placements, 184 item matrices, the Global unit and model-space scale)
is applied so that the assembly lives in one frame, and the reverse-Polish Boolean trees (180) are
folded into :class:`~sp.model.Union`, :class:`~sp.model.Intersection` and
:class:`~sp.model.Difference` trees.

How it works: a solid entity's geometry is built once in its own definition space (memoised by DE,
bottom-up with an explicit stack, so deep trees and pointer cycles give errors, never a
``RecursionError``); a parent places a child by the child's own 124 chain. Curves are built
directly in the space of the solid that uses them. Entities outside the subset are never guessed
at: they are listed in the report, and a part that depends on one (a B-rep solid, a NURBS surface)
is an error that names it.

The round-trip rules that :mod:`sp.formats.iges.writer` relies on (so that ``.sp -> .igs -> .sp``
gives an equal model):

- a circle or conic that a 164 extrudes gets ``normal=None`` when its plane normal points along the
  extrusion direction (the ``.sp`` rule for a missing normal); inside a 162 when its normal is the
  one that the plane through the axis implies (:func:`sp.geometry.revsolid_plane_normal`).
  Otherwise the normal is explicit. A curve that carries an ``sp_normal`` property (406 form 27,
  generic data, which the writer attaches to every curve with an explicit normal) keeps that exact
  normal, provided it points the way the curve's plane does; so explicit normals survive a round
  trip even where they equal the implied one;
- a 162 that carries an ``sp_axis`` property (the exact end point of the model's axis line, along
  the written unit direction) gets that axis line;
- a 102 of only lines is a :class:`~sp.model.Polygon`, anything else a
  :class:`~sp.model.Composite`; a 100 with start = end is a :class:`~sp.model.Circle`, a 100 arc an
  ellipse :class:`~sp.model.Conic` with ``A = C``;
- numbers are used as written: a 124 rotation that is exactly a plane frame leaves conic
  coefficients as they are, a near-unit direction is not normalised, a 162 axis is the line from
  its point to point + direction (or to its ``sp_axis`` end), a 164 vector is ``L * direction``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ... import geometry as g
from ... import model as m
from ...errors import IgesError
from .curves import CurveTranslation, as_curve
from .entities import (CURVES, MAX_CHAIN, MAX_PLACEMENTS, PART_KIND, SOLIDS, SP_AXIS, SP_NORMAL, TYPE_NAMES,
                       UNIT_FLAGS, UNIT_NAMES, UNITLESS, IgesContents, IgesReport, Placed, SkippedEntity,
                       Unreadable, Unsupported, skip_reason)
from .layout import DirectoryEntry, IgesFile, parse_int
from .params import Params, is_identity, mul
from .solids import SolidTranslation

__all__ = ["translate", "Translator"]


# -------------------------------------------------------------------------------------- translator


class Translator(SolidTranslation, CurveTranslation):
    """One file's translation (:func:`translate`): the entities, parameters, properties, units and
    transformation matrices here; curves in :class:`CurveTranslation`, solids in
    :class:`SolidTranslation`."""

    def __init__(self, f: IgesFile):
        self.f = f
        self.path = f.path
        self.entries = f.entries
        self.warnings: list[str] = list(f.warnings)
        self._params: dict[int, Params] = {}
        self._own124: dict[int, np.ndarray] = {}
        self._resolved: dict[int, np.ndarray] = {}
        self._local: dict[int, object] = {}
        self._size: dict[int, int] = {}
        self._prop_des: dict[int, list[int]] = {}
        self._explicit: set[int] = set()      # ids of curves whose normal an sp_normal property gave
        self._props: dict[int, tuple[str | None, tuple[m.Attribute, ...]]] = {}
        self._units()
        size = max(1.0, abs(f.header.max_coordinate or 0.0) * self.factor)
        res = (f.header.resolution or 0.0) * self.factor
        #: how far apart two points may be and still join (Global field 19, within reason)
        self.tol = max(1e-9 * size, min(res, 1e-3 * size)) if res > 0 else 1e-9 * size

    # --- units

    def _units(self) -> None:
        h = self.f.header
        flag = h.units_flag
        name = (h.units_name or "").strip().upper()
        file_units: str | None
        if flag == 3 or flag not in UNIT_FLAGS:
            if flag == 3 and name == UNITLESS:
                self.units, self.file_units, factor = None, None, 1.0
            elif name in UNIT_NAMES:
                if flag != 3:
                    self.warnings.append(f"units flag {flag} is not an IGES unit; using the units "
                                         f"name {h.units_name!r}")
                file_units, self.units, factor = UNIT_FLAGS[UNIT_NAMES[name]]
                self.file_units = file_units
            else:
                self.warnings.append(f"units flag {flag} with name {h.units_name!r} is no unit sp "
                                     "knows: the model is read without units")
                self.units, self.file_units, factor = None, (h.units_name or None), 1.0
        else:
            self.file_units, self.units, factor = UNIT_FLAGS[flag]
            if name and name in UNIT_NAMES and UNIT_NAMES[name] != flag:
                self.warnings.append(f"units flag {flag} ({self.file_units}) disagrees with the units "
                                     f"name {h.units_name!r}; the flag is used")
            if factor != 1.0:
                self.warnings.append(f"the file is in {self.file_units}; lengths are converted to "
                                     f"{self.units} (x {factor:g})")
        scale = h.scale
        if not (scale > 0 and math.isfinite(scale)):
            self.warnings.append(f"model space scale {scale!r} is not positive; 1.0 is used")
            scale = 1.0
        if scale != 1.0:
            self.warnings.append(f"model space scale {scale:g}: lengths are divided by it")
        self.factor = factor / scale
        self.root_map = None if self.factor == 1.0 else np.diag([self.factor] * 3 + [1.0])

    # --- entities and parameters

    def params(self, de: int) -> Params:
        p = self._params.get(de)
        if p is None:
            e = self.entries[de]
            rec = self.f.record(e)
            if not rec.terminated:
                raise IgesError(f"entity {e.type}: the parameter record does not end with "
                                f"{self.f.header.record_delim!r} (the parameter line count "
                                f"{e.pd_count} may be too small)", path=self.path,
                                line=e.pd_line + e.pd_count - 1, entity=e.where)
            first = parse_int(rec.tokens[0]) if rec.tokens else None
            if first != e.type:
                raise IgesError(f"the parameter record starts with {rec.tokens[0] if rec.tokens else ''!r}"
                                f", not the entity type {e.type}", path=self.path, line=e.pd_line,
                                entity=e.where)
            p = Params(self, e, rec.tokens, rec.offsets)
            self._params[de] = p
        return p

    def check_pointer(self, v: int, p: Params, k: int, what: str) -> int:
        if v <= 0 or v not in self.entries:
            raise p.error(f"parameter {k} ({what}) is {v}, which is not the DE number of an entity "
                          "(DE numbers are the odd sequence numbers of the D section)", k)
        return v

    # --- properties: names (406 form 15) and attributes (406 form 27)

    _FIXED = {100: 7, 104: 11, 110: 6, 124: 12, 150: 12, 152: 13, 154: 8, 156: 9, 158: 4, 160: 8,
              162: 8, 164: 5, 168: 12, 430: 1, 408: 5}

    def _fixed_count(self, de: int, p: Params) -> int | None:
        t = self.entries[de].type
        if t in self._FIXED:
            return self._FIXED[t]
        try:
            if t == 102 or t == 180:
                return 1 + p.int(1, "N")
            if t == 184:
                return 1 + 2 * p.int(1, "N")
            if t == 308:
                return 3 + p.int(3, "N")
            if t == 106:
                ip, n = p.int(1, "IP"), p.int(2, "N")
                return 2 + {1: 1 + 2 * n, 2: 3 * n, 3: 6 * n}.get(ip, 0)
        except IgesError:
            return None
        return None

    def props(self, de: int) -> tuple[str | None, tuple[m.Attribute, ...]]:
        """The name (406 form 15) and attributes (406 form 27) attached to an entity by its NP
        pointer group; lenient: a malformed group is ignored."""
        got = self._props.get(de)
        if got is not None:
            return got
        name: str | None = None
        attrs: list[m.Attribute] = []
        p = self.params(de)
        k = self._fixed_count(de, p)
        if k is not None and len(p) > k + 1:
            nv = parse_int(p.raw(k + 1))
            if nv is not None and nv >= 0 and k + 2 + nv < len(p):
                npr = parse_int(p.raw(k + 2 + nv))
                base = k + 3 + nv
                if npr is not None and 0 <= npr <= len(p) - base:
                    for j in range(npr):
                        q = parse_int(p.raw(base + j))
                        if q is None or q not in self.entries or self.entries[q].type != 406:
                            continue
                        try:
                            nm, at = self._property(q)
                        except IgesError as e:
                            self.warnings.append(f"property DE {q} ignored: {e}")
                            continue
                        self._prop_des.setdefault(de, []).append(q)
                        if nm is not None and name is None:
                            name = nm
                        if at is not None:
                            attrs.append(at)
        got = (name, tuple(attrs))
        self._props[de] = got
        return got

    def _property(self, q: int):
        e = self.entries[q]
        p = self.params(q)
        if e.form == 15:
            return p.string(2), None
        if e.form == 27:
            nm = m.plain_name(p.string(2))
            n = p.int(3, "number of type/value pairs")
            if nm is None or n < 0 or 4 + 2 * n > len(p):
                return None, None
            args: list[str | float] = []
            for j in range(n):
                typ = p.int(4 + 2 * j, "type")
                if typ == 3:
                    args.append(p.string(5 + 2 * j, ""))
                elif typ in (1, 2):
                    args.append(p.real(5 + 2 * j, "value"))
            return None, m.Attribute(nm, tuple(args))
        return None, None

    def attributes(self, de: int) -> tuple[m.Attribute, ...]:
        """A part's attributes: the generic-data properties of its top entity but sp's own."""
        return tuple(a for a in self.props(de)[1] if a.name not in (SP_NORMAL, SP_AXIS))

    def name_of(self, de: int) -> str | None:
        try:
            return self.props(de)[0]
        except IgesError:
            return None

    # --- transformation matrices

    def own124(self, de: int) -> np.ndarray:
        M = self._own124.get(de)
        if M is not None:
            return M
        e = self.entries[de]
        p = self.params(de)
        v = [p.real(k, f"matrix element {k}") for k in range(1, 13)]
        M = np.eye(4)
        M[:3, :] = np.array(v).reshape(3, 4)
        A = M[:3, :3]
        s2 = float(np.mean(np.sum(A * A, axis=0)))
        if not s2 > 0 or not np.allclose(A.T @ A, s2 * np.eye(3), atol=1e-6 * s2):
            raise p.error("the matrix is not a rotation (or reflection) with uniform scale; sp "
                          "cannot apply shear or non-uniform scale", 1)
        if e.form not in (0, 1):
            self.warnings.append(f"DE {de}: transformation matrix form {e.form} (a coordinate system "
                                 "for finite elements) is applied as a plain matrix")
        self._own124[de] = M
        return M

    def resolve(self, t: int, who: DirectoryEntry) -> np.ndarray:
        """The map of the 124 at ``t`` followed by the 124s its own DE field 7 chains to."""
        got = self._resolved.get(t)
        if got is not None:
            return got
        seen: list[int] = []
        cur = t
        M = None
        while cur:
            if cur in seen:
                raise IgesError(f"the transformation matrices chain in a cycle: "
                                f"{' -> '.join(f'DE {x}' for x in seen + [cur])}", path=self.path,
                                line=self.entries[cur].line, entity=f"DE {cur}")
            if len(seen) >= MAX_CHAIN:
                raise IgesError(f"the chain of transformation matrices from DE {t} is longer than "
                                f"{MAX_CHAIN}", path=self.path, line=who.line, entity=who.where)
            e = self.entries.get(cur)
            if e is None or e.type != 124:
                owner = self.entries[seen[-1]] if seen else who
                got_t = "no entity" if e is None else f"a {TYPE_NAMES.get(e.type, e.type)} ({e.type})"
                raise IgesError(f"directory field 7 (transformation matrix) is {cur}, which is "
                                f"{got_t}, not a 124 transformation matrix", path=self.path,
                                line=owner.line, entity=owner.where)
            seen.append(cur)
            M = self.own124(cur) if M is None else self.own124(cur) @ M
            cur = e.transform
        if not np.all(np.isfinite(M)):
            raise IgesError("the chained transformation matrices overflow", path=self.path,
                            line=self.entries[t].line, entity=f"DE {t}")
        self._resolved[t] = M
        return M

    def chain(self, de: int):
        """The map from the entity's definition space to its parent's (None: identity)."""
        e = self.entries[de]
        if e.transform == 0:
            return None
        if e.transform < 0:
            raise IgesError(f"directory field 7 (transformation matrix) is negative ({e.transform})",
                            path=self.path, line=e.line, entity=e.where)
        M = self.resolve(e.transform, e)
        return None if is_identity(M) else M

    def placement(self, de: int):
        """The map from ``de``'s definition space to its parent's: its 124 chain and, for a 408,
        the instance translation after it (the scale is applied inside the instance).

        A 408 is ``x -> M_408(S x) + (X, Y, Z)``: the translation is not turned by the 408's own
        matrix. The reference page gives ``M_408(S x + (X, Y, Z))``, but the WiZ-Worx test file
        ``408_x/f408x.igs`` (its instance origins are marked by points at (X, Y)) and OpenCASCADE's
        reader both put the instance origin at (X, Y, Z); the file wins."""
        M = self.chain(de)
        if self.entries[de].type == 408:
            p = self.params(de)
            t = (p.real(2, "X", 0.0), p.real(3, "Y", 0.0), p.real(4, "Z", 0.0))
            if t != (0.0, 0.0, 0.0):
                T = np.eye(4)
                T[:3, 3] = t
                M = mul(T, M)
        return M

    def place(self, node, M, de: int):
        """``node`` moved by ``M`` (None: as it is)."""
        if node is None or is_identity(M):
            return node
        try:
            with np.errstate(all="ignore"):
                return g.transformed(node, M)
        except ValueError as e:
            en = self.entries[de]
            raise IgesError(f"cannot place {TYPE_NAMES.get(en.type, en.type)}: {e}", path=self.path,
                            line=en.line, entity=en.where) from None

    # ---------------------------------------------------------------------------------- the file

    def run(self) -> IgesContents:
        entries = self.entries
        referenced: set[int] = set()
        for de, e in entries.items():
            if e.type in (102, 162, 164, 180, 184, 430, 308, 408):
                referenced.update(self._references(de))
        parts: list[tuple[str | None, int, object, tuple]] = []   # (name, de, solid, attrs)
        self._ok_roots: list[int] = []
        unreadable: list[Unreadable] = []
        curves: list[Placed] = []
        curve_fail: dict[int, str] = {}

        for de, e in entries.items():
            t = e.type
            if de in referenced:
                continue
            if t in SOLIDS or t == 186:
                if t == 184:
                    self._assembly_parts(de, parts, unreadable)
                    continue
                try:
                    node = self.place(self.local(de), mul(self.root_map, self.placement(de)), de)
                except Unsupported as u:
                    unreadable.append(Unreadable(self._part_name(de), de, u.describe(de), u.etype, u.de))
                    continue
                if t == 408:
                    self._collect_curves(de, curves, curve_fail)
                self._ok_roots.append(de)
                if node is None:
                    continue
                parts.append((self._part_name(de), de, node, self.attributes(de)))
            elif t in CURVES and e.subordinate == 0:
                try:
                    segs = self.curve(de, self.root_map)
                except Unsupported as u:
                    curve_fail[de] = u.reason if u.de == de else u.describe().replace("it uses", "uses")
                    continue
                except IgesError as err:
                    curve_fail[de] = f"cannot be translated: {err.message}"
                    self.warnings.append(str(err))
                    continue
                curves.append(Placed((de,), t, as_curve(segs, self.name_of(de))))
                self._ok_roots.append(de)
            elif t == 308:
                self.warnings.append(f"subfigure definition DE {de} is never instanced")

        # solids that nothing outside a pointer cycle reaches: evaluating them reports the cycle
        reached = self._reach([d for d in entries if d not in referenced])
        for de, e in entries.items():
            if e.type in SOLIDS and de not in reached:
                try:
                    self.local(de)
                except Unsupported:
                    pass
        out_parts = []
        taken: set[str] = set()
        bad = []
        for u in unreadable:
            cand, k = u.name, 1
            while cand in taken:
                k += 1
                cand = f"{u.name}_{k}"
            taken.add(cand)
            bad.append(replace(u, name=cand, des=tuple(sorted(self._reach([u.de])))))
        unreadable = bad
        for de in [d for d, e in entries.items() if e.type == 184 and d not in referenced]:
            self._ok_roots.append(de)
        for nm, de, node, attrs in parts:
            self._check_finite(node, de)
            cand, k = nm, 1
            while cand in taken:
                k += 1
                cand = f"{nm}_{k}"
            taken.add(cand)
            out_parts.append(m.Part(cand, solid=node, attributes=attrs))
        failed = {u.de: u.name for u in unreadable}
        report = IgesReport(self.path, self.units, self.file_units, self.factor,
                            self._skipped(curve_fail, failed), tuple(dict.fromkeys(self.warnings)))
        return IgesContents(tuple(out_parts), tuple(curves), tuple(unreadable), report)

    def _references(self, de: int) -> list[int]:
        e = self.entries[de]
        p = self.params(de)
        t = e.type
        if t == 102:
            n = p.count(1, "number of constituents", 1)
            return [p.pointer(k, f"constituent {k - 1}") for k in range(2, 2 + n)]
        if t in (162, 164):
            return [p.pointer(1, "profile curve")]
        if t == 180:
            return self.solid_children(de)
        if t == 184:
            n = p.count(1, "number of items N", 2)
            return [p.pointer(k, f"item {k - 1}") for k in range(2, 2 + n)]
        if t == 430:
            return [p.pointer(1, "solid")]
        if t == 308:
            return self.members(de)
        if t == 408:
            return [p.pointer(1, "subfigure definition")]
        return []

    def _assembly_parts(self, de: int, parts: list, unreadable: list) -> None:
        top = mul(self.root_map, self.chain(de))
        base = self._part_name(de)
        for j, (item, M) in enumerate(self.assembly_items(de), 1):
            nm = self._part_name(item, fallback=f"{base}_{j}")
            try:
                node = self.local(item)
                node = self.place(node, mul(top, mul(M, self.placement(item))), item)
            except Unsupported as u:
                unreadable.append(Unreadable(nm, item, u.describe(item), u.etype, u.de))
                continue
            self._ok_roots.append(item)
            if node is not None:
                parts.append((nm, item, node, self.attributes(item) or self.attributes(de)))

    def _part_name(self, de: int, fallback: str | None = None) -> str:
        e = self.entries[de]
        cands: list[str | None] = []
        if e.type == 408:
            try:
                d = self.params(de).pointer(1, "subfigure definition")
                cands.append(self.params(d).string(2))
            except IgesError:
                pass
        cands.append(self.name_of(de))
        if e.label:
            cands.append(f"{e.label}_{e.subscript}" if e.subscript else e.label)
        if e.type == 430:
            try:
                ref = self.params(de).pointer(1, "solid")
                cands.append(self.name_of(ref))
            except IgesError:
                pass
        cands.append(fallback)
        # the entity's own name property (406 form 15, which sp writes for a part whose name is not a
        # plain .sp name) is kept as it is: .sp quotes any name, so names round-trip (issue 16). The
        # subfigure's name, the 8-column DE label and the fallbacks become plain .sp names, as before.
        own = self.name_of(de)
        if own and own.strip() and own.isprintable():
            return own.strip()
        for c in cands:
            a = m.plain_name(c)
            if a:
                return a
        return f"{PART_KIND.get(e.type, 'entity')}_{de}"

    def _collect_curves(self, root: int, curves: list, fails: dict) -> None:
        """The curves inside subfigure instances (nested ones too), placed in the model frame."""
        stack = [(root, self.root_map, (root,))]
        count = 0
        while stack:
            de, M, path = stack.pop()
            count += 1
            if count > MAX_PLACEMENTS:
                self.warnings.append(f"DE {root}: more than {MAX_PLACEMENTS} nested subfigure "
                                     "placements; the rest of the curves are not listed")
                return
            p = self.params(de)
            d = p.pointer(1, "subfigure definition")
            Mi = mul(mul(M, self.placement(de)), self.instance_map(p))
            for mem in reversed(self.members(d)):
                t = self.entries[mem].type
                if t == 408:
                    if len(path) > 64:
                        raise p.error("subfigure instances nested more than 64 deep (a cycle?)")
                    stack.append((mem, Mi, path + (mem,)))
                elif t in CURVES:
                    try:
                        segs = self.curve(mem, Mi)
                    except Unsupported as u:
                        fails[mem] = u.reason if u.de == mem else u.describe().replace("it uses", "uses")
                        continue
                    curves.append(Placed(path + (mem,), t, as_curve(segs, self.name_of(mem))))
        curves.sort(key=lambda c: c.path)

    def _check_finite(self, node, de: int) -> None:
        for n in m.walk(node):
            if isinstance(n, m.Boolean):
                continue
            vals = []
            for v in vars(n).values():
                if isinstance(v, np.ndarray):
                    vals.append(v)
                elif isinstance(v, float):
                    vals.append(np.array([v]))
                elif isinstance(v, m.Line):
                    vals.extend((v.start, v.end))
            c = getattr(n, "curve", None)
            if c is not None:
                for s in _curve_parts(c):
                    vals.extend(x for x in vars(s).values() if isinstance(x, np.ndarray))
            if any(not np.all(np.isfinite(v)) for v in vals):
                e = self.entries[de]
                raise IgesError("the geometry overflows (a scale or coordinate too large)",
                                path=self.path, line=e.line, entity=e.where)

    def _deps(self, de: int) -> list[int]:
        """The entities that ``de`` uses: its parameter-data references, its 124 and its
        properties (lenient: what cannot be read adds nothing)."""
        e = self.entries[de]
        out = list(self._prop_des.get(de, ()))
        if e.transform > 0 and e.transform in self.entries:
            out.append(e.transform)
        try:
            if e.type == 184:
                p = self.params(de)
                n = p.count(1, "number of items N", 2)
                out += [p.pointer(k, "item") for k in range(2, 2 + 2 * n) if p.int(k, "item") != 0]
            elif e.type in (102, 162, 164, 180, 430, 308, 408):
                out += self._references(de)
        except IgesError:
            pass
        return out

    def _reach(self, roots) -> set[int]:
        seen: set[int] = set()
        stack = list(roots)
        while stack:
            de = stack.pop()
            if de in seen or de not in self.entries:
                continue
            seen.add(de)
            stack.extend(self._deps(de))
        return seen

    def _skipped(self, curve_fail: dict[int, str], failed: dict[int, str]) -> tuple[SkippedEntity, ...]:
        used = self._reach(self._ok_roots)
        in_failed: dict[int, str] = {}
        for root, name in failed.items():
            for de in self._reach([root]):
                in_failed.setdefault(de, name)
        groups: dict[int, dict[str, list[int]]] = {}
        for de, e in self.entries.items():
            if de in used:
                continue
            if de in curve_fail:
                reason = curve_fail[de]
            elif de in in_failed and (e.type in SOLIDS or e.type in CURVES or e.type in (124, 308, 406)):
                reason = "in a part that cannot be read"
            elif e.type in CURVES:
                reason = "curve that no solid uses and that is not independent"
            elif e.type in SOLIDS:
                reason = "solid entity that no part uses"
            elif e.type == 124:
                reason = "transformation matrix that no translated entity uses"
            else:
                reason = skip_reason(e.type)
            groups.setdefault(e.type, {}).setdefault(reason, []).append(de)
        out = []
        for t, by_reason in sorted(groups.items()):
            des = sorted(d for v in by_reason.values() for d in v)
            reasons = sorted(by_reason, key=lambda r: -len(by_reason[r]))
            reason = "; ".join(reasons[:3]) + ("; ..." if len(reasons) > 3 else "")
            out.append(SkippedEntity(t, des[0], len(des), reason, tuple(des)))
        return tuple(out)


def _curve_parts(c):
    if isinstance(c, m.Polygon):
        return c.lines
    if isinstance(c, m.Composite):
        return c.curves
    return (c,)


def translate(f: IgesFile) -> IgesContents:
    """Translate a parsed file (see the module docstring)."""
    return Translator(f).run()
