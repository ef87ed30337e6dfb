"""What is left when the search stops, and why (plan-format.md, "unresolved"): ``inseparable``
only where it is shown (every small motion of every member collides), ``blocked`` for a fastening
that deadlocks with the geometry (with its cycle), ``not-found`` for everything else. A mixin of
:class:`sp.search.engine.Search`.
"""

from __future__ import annotations

import numpy as np

from .. import geometry as g
from .. import heuristics as h
from ..plan import Reason, Unresolved

__all__ = ["Outcomes", "sink_components"]


class Outcomes:
    """The unresolved entries of a search (mixed into :class:`sp.search.engine.Search`)."""

    def entry(self, parts, reason: Reason, blocked_by=(), cycle=()) -> Unresolved:
        """An unresolved entry with what was tried on its parts: the labels of the tries, the
        planners that ran, their seconds and collision checks."""
        parts = tuple(parts)
        tried = tuple(dict.fromkeys(t for p in parts for t in self.tried[p]))
        planners = tuple(dict.fromkeys(n for p in parts for n in self.work[p]["planners"]))
        seconds = 0.0 if self.opts.reproducible else sum(self.work[p]["seconds"] for p in parts)
        checks = sum(self.work[p]["checks"] for p in parts)
        return Unresolved(parts, reason, tuple(blocked_by), tried, planners, round(seconds, 6), checks,
                          tuple(cycle))

    def unresolved(self, present, stop_when_removed) -> list[Unresolved]:
        """What is left, and why (plan-format.md). "inseparable" only where it is shown: every
        part of the set is locked (:meth:`locked`: each small motion of it collides) and the set
        is all that is left or a set no straight move of its own parts leaves. A fastening that
        deadlocks with the geometry is "blocked", with the cycle. Everything else is "not-found":
        not found within the budget by the planners tried, which proves nothing."""
        out: list[Unresolved] = []
        if not present:
            return out
        ps = frozenset(present)
        if self.timed_out:
            return [self.entry((p,), Reason.TIMEOUT) for p in present]
        seen: set[str] = set()
        free_somewhere = {k[0] for k in self.free}
        for p in present:
            # free to leave along some direction, but the robot could not do it
            if p in self.unreachable and (p in free_somewhere or not self.blockers_of(p, ps)):
                out.append(self.entry((p,), Reason.UNREACHABLE))
                seen.add(p)
        union_graph = {p: self.blockers_of(p, ps) for p in present}
        cycles = self.fastening_cycles(present)
        rest = [p for p in present if p not in seen]
        locked = {p for p in rest if p not in cycles and self.locked(p)}
        if len(rest) >= 2 and set(rest) <= locked:
            out.append(self.entry(rest, Reason.INSEPARABLE))
            return out
        for comp in sink_components(union_graph, rest):
            members = tuple(p for p in rest if p in comp)
            if len(members) >= 2 and set(members) <= locked:
                out.append(self.entry(members, Reason.INSEPARABLE, sorted(
                    set().union(*(union_graph[p] for p in members)) - set(members))))
                seen |= set(members)
        for p in present:
            if p in seen:
                continue
            if p in cycles:
                out.append(self.entry((p,), Reason.BLOCKED, sorted(union_graph[p] | set(self.holders(p))),
                                      cycles[p]))
            else:
                reason = Reason.UNREACHABLE if p in self.unreachable else Reason.NOT_FOUND
                out.append(self.entry((p,), reason, sorted(union_graph[p])))
        return out

    def locked(self, part: str) -> bool:
        """Whether every small motion of ``part`` collides with the present parts: translations
        by twice the tolerance along 26 directions (the cube's faces, edges and corners) and turns
        both ways about the three world axes through its centre by the angle that moves a point at
        half its smallest extent from the centre by four times the tolerance. A part that only
        touches its neighbours is never locked (it can leave the contact); one caged on every side
        is."""
        w = self.world
        step = 2.0 * w.tolerance
        box = w.part_box(part)
        c = box.center
        radius = max(0.25 * float(np.min(box.size)), 1e-300)  # step / radius: the angle
        dirs = [np.array([x, y, z], dtype=float) for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)
                if (x, y, z) != (0, 0, 0)]
        for d in dirs:
            if w.is_valid(part, g.pose(step * g.unit(d))):
                return False
        for k in range(3):
            for sgn in (1.0, -1.0):
                q = g.quat_from_axis_angle(np.eye(3)[k], sgn * step / radius)
                t = c - g.quat_matrix(q) @ c
                if w.is_valid(part, g.pose(t, q)):
                    return False
        return True

    def fastening_cycles(self, present) -> dict[str, tuple[str, ...]]:
        """Parts on a deadlock between a fastening and the geometry (a held part blocks its own
        fastener): part -> the links of its cycle, e.g. ``("lid held by bolt1", "bolt1 blocked by
        lid")`` (:func:`sp.heuristics.fastening_cycles`, from each present part's complete
        straight-move blockers, one set per direction tried)."""
        ps = frozenset(present)
        held = {p: self.holders(p) for p in present if self.holders(p)}
        if not held:
            return {}
        moves = {p: [self.exp.failures[k].blockers & ps for k in self.exp.of_part(p)
                     if k[1] == "straight" and self.exp.failures[k].complete] for p in present}
        out: dict[str, tuple[str, ...]] = {}
        for cyc in h.fastening_cycles(held, moves):
            links = tuple(f"{a} {rel} {b}" for a, rel, b in cyc)
            for a, _, _ in cyc:
                out.setdefault(a, links)
        return out

    def blockers_of(self, p, present) -> frozenset[str]:
        b: set[str] = set()
        for key in self.exp.of_part(p):
            b |= self.exp.failures[key].blockers & present
        return frozenset(b)


def sink_components(graph: dict[str, frozenset[str]], order: list[str]) -> list[set[str]]:
    """Strongly connected components of ``graph`` (edges p -> its blockers) that no edge leaves
    (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on: set[str] = set()
    stack: list[str] = []
    comps: list[set[str]] = []
    counter = [0]
    for root in order:
        if root in index:
            continue
        work = [(root, iter(sorted(graph.get(root, ()), key=order.index)))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            advanced = False
            for w in it:
                if w not in graph:
                    continue
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph.get(w, ()), key=order.index))))
                    advanced = True
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = set()
                while True:
                    x = stack.pop()
                    on.discard(x)
                    comp.add(x)
                    if x == v:
                        break
                comps.append(comp)
    sinks = []
    for c in comps:
        if all(graph.get(p, frozenset()) <= c for p in c):
            sinks.append(c)
    return sinks
