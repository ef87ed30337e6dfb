"""manifold3d, across its versions 3.x and 4.x: the module itself, fill rules, revolve divisions,
exceptions, tolerances, and a manifold of a triangle mesh."""

from __future__ import annotations

import numpy as np

__all__ = ["manifold3d_module", "fill", "divisions", "manifold_errors", "placed", "manifold_of"]


def manifold3d_module():
    import manifold3d
    return manifold3d


def fill(mf, contours, rule: str):
    """A CrossSection of ``contours`` read by the fill ``rule`` (``"NonZero"`` or ``"Positive"``):
    manifold3d 3.x takes the rule as an argument (``FillRule``), 4.x has a constructor per rule
    (``CrossSection.non_zero``; the plain constructor is the positive rule)."""
    fill = getattr(mf, "FillRule", None)
    if fill is not None:
        return mf.CrossSection(contours, getattr(fill, rule))
    if rule == "NonZero":
        return mf.CrossSection.non_zero(contours)
    return mf.CrossSection(contours)


def divisions(mf, n: int, degrees: float):
    """The quality argument of ``Manifold.revolve`` that divides a revolve of ``degrees`` into
    exactly ``n`` chords: 3.x takes the count itself, 4.x takes a count per full circle (a partial
    revolve gets its fraction, rounded up) unless given ``CircularQuality.for_divisions``."""
    q = getattr(mf, "CircularQuality", None)
    if q is not None and hasattr(q, "for_divisions"):
        return q.for_divisions(int(n), float(degrees))
    return int(n)


def manifold_errors(mf) -> tuple[type[BaseException], ...]:
    """What manifold3d raises on input it refuses: RuntimeError (3.x: Clipper2's range checks,
    Boolean failures), ManifoldError (4.x: an evaluated Manifold with an error status)."""
    extra = getattr(mf, "ManifoldError", None)
    return (RuntimeError,) if extra is None else (RuntimeError, extra)


def placed(solid, M, s: float):
    """``solid``, built in a frame scaled down by ``s``, transformed by ``M`` (which scales it back):
    with the tolerance it would have had if built at full size (manifold3d keeps a solid's
    tolerance through a transform, and a tolerance of the scaled frame would merge the small
    features of a tiny part, or split hairs on a huge one). That is manifold3d 3.x, whose
    tolerance is a length; 4.x has a precision relative to the solid's size, which a transform
    keeps, so that nothing needs setting."""
    out = solid.transform(M)
    if s != 1.0 and hasattr(out, "set_tolerance"):
        out = out.set_tolerance(solid.get_tolerance() * s)
    return out


def manifold_of(vertices, faces):
    """``(manifold, None)`` of a triangle mesh, or ``(None, why)`` where manifold3d refuses it (not
    closed, not manifold: 3.x returns an error status, 4.x raises). The arrays are copied
    (manifold3d's constructor refuses read-only ones, such as a MeshData's)."""
    mf = manifold3d_module()
    mesh = mf.Mesh64(vert_properties=np.array(vertices, dtype=np.float64, order="C"),
                     tri_verts=np.array(faces, dtype=np.uint64, order="C"))
    try:
        man = mf.Manifold(mesh)
        status = man.status()
    except manifold_errors(mf) as ex:
        return None, str(ex)
    if status != mf.Error.NoError:
        return None, getattr(status, "name", str(status))
    return man, None
