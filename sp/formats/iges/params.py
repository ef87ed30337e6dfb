"""Typed access to one IGES entity's parameters (:class:`Params`) and the 4x4 map helpers of the
translator (None stands for the identity)."""

from __future__ import annotations

import numpy as np

from ...errors import IgesError
from .entities import TYPE_NAMES
from .layout import DirectoryEntry, Hollerith, P_WIDTH, parse_int, parse_real

__all__ = ["Params", "REQUIRED", "is_identity", "mul", "pt", "scale_of", "unitish"]


REQUIRED = object()


def is_identity(M) -> bool:
    return M is None or bool(np.array_equal(M, np.eye(4)))


def mul(A, B):
    """``A @ B`` for 4x4 maps where None means identity."""
    if A is None:
        return B
    if B is None:
        return A
    return A @ B


def pt(M, p) -> np.ndarray:
    p = np.asarray(p, dtype=np.float64)
    if M is None:
        return p
    return M[:3, :3] @ p + M[:3, 3]


def scale_of(M) -> float:
    """The uniform scale of a similarity; exactly 1.0 when it is 1 to rounding."""
    s = abs(float(np.linalg.det(M[:3, :3]))) ** (1.0 / 3.0)
    return 1.0 if abs(s - 1.0) < 1e-12 else s


def unitish(v) -> np.ndarray:
    """``v`` as a unit vector; a vector already unit to rounding is kept as it is (bit for bit)."""
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if abs(n - 1.0) <= 4e-16:
        return v
    return v / n


class Params:
    """Typed access to one entity's parameters, with errors that name the DE and the P line."""

    def __init__(self, tr, e: DirectoryEntry, tokens, offsets):
        self.tr, self.e, self.tokens, self.offsets = tr, e, tokens, offsets

    def __len__(self) -> int:
        return len(self.tokens)

    def line(self, k: int | None) -> int:
        if k is not None and 0 <= k < len(self.offsets):
            return self.e.pd_line + self.offsets[k] // P_WIDTH
        return self.e.pd_line

    def error(self, msg: str, k: int | None = None) -> IgesError:
        return IgesError(f"{TYPE_NAMES.get(self.e.type, 'entity')} ({self.e.type}): {msg}",
                         path=self.tr.path, line=self.line(k), entity=self.e.where)

    def raw(self, k: int) -> str:
        return self.tokens[k] if 0 <= k < len(self.tokens) else ""

    def real(self, k: int, what: str, default=REQUIRED) -> float:
        t = self.raw(k)
        if t == "" and not isinstance(t, Hollerith):
            if default is REQUIRED:
                raise self.error(f"parameter {k} ({what}) is missing", k)
            return default
        v = parse_real(t)
        if v is None:
            raise self.error(f"parameter {k} ({what}) must be a finite real number, not {str(t)!r}", k)
        return v

    def positive(self, k: int, what: str, default=REQUIRED) -> float:
        v = self.real(k, what, default)
        if not v > 0:
            raise self.error(f"parameter {k} ({what}) must be greater than 0, got {v!r}", k)
        return v

    def vec(self, k: int, what: str, default) -> np.ndarray:
        return np.array([self.real(k + j, f"{what} {'xyz'[j]}", default[j]) for j in range(3)])

    def direction(self, k: int, what: str, default) -> np.ndarray:
        v = self.vec(k, what, default)
        if not float(np.linalg.norm(v)) > 0:
            raise self.error(f"parameters {k}-{k + 2} ({what}) are a zero vector", k)
        return v

    def int(self, k: int, what: str, default=REQUIRED) -> int:
        t = self.raw(k)
        if t == "" and not isinstance(t, Hollerith):
            if default is REQUIRED:
                raise self.error(f"parameter {k} ({what}) is missing", k)
            return default
        v = parse_int(t)
        if v is None:
            raise self.error(f"parameter {k} ({what}) must be an integer, not {str(t)!r}", k)
        return v

    def count(self, k: int, what: str, per_item: int, minimum: int = 1) -> int:
        n = self.int(k, what)
        avail = len(self.tokens) - k - 1
        if n < minimum:
            raise self.error(f"parameter {k} ({what}) is {n}; at least {minimum} needed", k)
        if n * per_item > avail:
            raise self.error(f"parameter {k} ({what}) says {n}, but only {max(avail, 0)} parameter(s) "
                             f"follow (the record is short or the count is wrong)", k)
        return n

    def pointer(self, k: int, what: str, allow_zero: bool = False) -> int:
        v = self.int(k, what, 0 if allow_zero else REQUIRED)
        if v == 0 and allow_zero:
            return 0
        return self.tr.check_pointer(v, self, k, what)

    def string(self, k: int, default: str | None = None) -> str | None:
        t = self.raw(k)
        if isinstance(t, Hollerith):
            return str(t)
        return t or default

