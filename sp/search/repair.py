"""Repairs: remove only what must go to free the target(s), then put it all back in reverse order.
A mixin of :class:`sp.search.engine.Search`.
"""

from __future__ import annotations

import numpy as np

from .. import heuristics as h
from ..plan import Unresolved
from .options import Event

__all__ = ["Repair"]


class Repair:
    """Repair planning (mixed into :class:`sp.search.engine.Search`)."""

    def needed(self, target: str) -> list[tuple[str, np.ndarray]] | None:
        """The parts that must leave before ``target`` (and the direction each leaves along), found
        from the complete blockers of straight moves with everything present; removal order."""
        memo: dict[str, tuple | None] = {}
        budget = [4 * len(self.names) * len(self.approaches) + 64]

        def dirs_for(p):
            out = list(self.dirs[p])
            for d in self.approaches:
                if all(h.direction_key(d) != h.direction_key(x) for x in out):
                    out.append(d)
            return out

        def need(p, stack) -> tuple | None:
            if p in memo:
                return memo[p]
            best = None
            for d in dirs_for(p):
                budget[0] -= 1
                if budget[0] < 0:
                    return None
                r = self.try_straight(p, d, geometry_only=True)
                held = frozenset(self.holders(p))
                if r is None:
                    blockers = self.exp.blockers((p, "straight", h.direction_key(d))) | held
                elif r.found and not held:
                    best = (frozenset(), d, ())
                    break
                else:
                    blockers = (frozenset() if r.found else r.blockers) | held
                if blockers & stack:
                    continue
                acc = set(blockers)
                order: list = []
                ok = True
                for b in sorted(blockers, key=self.names.index):
                    nb = need(b, stack | {p})
                    if nb is None:
                        ok = False
                        break
                    acc |= nb[0]
                    for item in nb[2]:
                        if item[0] not in [o[0] for o in order]:
                            order.append(item)
                    if b not in [o[0] for o in order]:
                        order.append((b, nb[1]))
                if ok and (best is None or len(acc) < len(best[0])):
                    best = (frozenset(acc), d, tuple(order))
            memo[p] = best
            return best

        res = need(target, frozenset())
        if res is None:
            return None
        return list(res[2]) + [(target, res[1])]

    def repair(self, targets: tuple[str, ...]) -> tuple[list[Unresolved], bool]:
        self.unreachable = {}
        self.progress(Event("start", total=len(self.names)))
        seq: list[tuple[str, np.ndarray]] = []
        for t in targets:
            if not self.world.present_mask[self.world.index[t]]:
                continue
            got = self.needed(t)
            if got is None:
                seq = []
                break
            for item in got:
                if item[0] not in [s[0] for s in seq]:
                    seq.append(item)
        ok = bool(seq)
        if ok:
            for p, d in seq:
                r = self.try_straight(p, d)
                if r is None or not r.found or not self.reach_ok(p, r):
                    ok = False
                    break
                self.remove(p, r, d)
        if not ok:
            # reset and fall back to the general search, stopping when the targets are out
            for s in self.steps:
                for p in s.parts:
                    self.world.add(p)
            self.steps.clear()
            self.exp = h.Experience(enabled=self.opts.use_experience)
            unresolved = self.disassemble(stop_when_removed=frozenset(targets))
            if unresolved:
                return unresolved, False
        removed = list(self.steps)
        for s in reversed(removed):
            self.steps.append(s.reversed())
            for p in s.parts:
                self.world.add(p)
        return [], True
