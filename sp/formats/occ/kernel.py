"""The OpenCASCADE bridge's plumbing: whether the extra ``sp[cad]`` is there (:func:`available`,
:func:`require`), OpenCASCADE run in a forked child (:func:`isolated`), its output silenced, the
length units, and the shape queries every part of the bridge uses (bounding box, B-rep volume,
solids, closed solids). The bridge: :mod:`sp.formats.occ`."""

from __future__ import annotations

import numpy as np

from ...errors import SceneError

__all__ = ["available", "require", "silence", "isolated", "label_name", "trsf_matrix", "bounding_box",
           "brep_volume", "solids_of", "count_shapes", "closed_solids", "INSTALL_HINT", "MM_OF_UNIT",
           "STEP_UNIT_NAME"]

INSTALL_HINT = "pip install 'sp-planner[cad]'"
#: The sp unit name of a STEP length unit given in millimetres, and back.
_UNIT_OF_MM = {1.0: "mm", 10.0: "cm", 1000.0: "m", 25.4: "inch"}
MM_OF_UNIT = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "inch": 25.4}
STEP_UNIT_NAME = {"mm": "MM", "cm": "CM", "m": "M", "inch": "INCH"}

_quiet = False


def available() -> bool:
    """Whether OpenCASCADE (``cadquery-ocp``) can be imported."""
    try:
        import OCP  # noqa: F401
        from OCP.STEPCAFControl import STEPCAFControl_Reader  # noqa: F401
    except Exception:  # ImportError, or a broken wheel (missing shared library: OSError)
        return False
    return True


def require(path, what: str) -> None:
    """Raise the one-line :class:`SceneError` of a missing extra unless OpenCASCADE imports."""
    if not available():
        raise SceneError(f"{what} needs OpenCASCADE, which sp uses through the optional extra 'cad' "
                         f"(the cadquery-ocp wheel); install it with: {INSTALL_HINT}", path=str(path))
    silence()


def silence() -> None:
    """OpenCASCADE's translators print progress to stdout (which would break ``--json``): keep only
    failures, and those through sp's log."""
    global _quiet
    if _quiet:
        return
    _quiet = True
    try:
        from OCP.Message import Message, Message_Gravity
        seq = Message.DefaultMessenger_s().Printers()
        for i in range(1, seq.Size() + 1):
            seq.Value(i).SetTraceLevel(Message_Gravity.Message_Fail)
    except Exception:  # pragma: no cover - best effort: the output is cosmetic
        pass


def label_name(label) -> str | None:
    from OCP.TDataStd import TDataStd_Name
    a = TDataStd_Name()
    if label.FindAttribute(TDataStd_Name.GetID_s(), a):
        s = a.Get().ToExtString()
        return s or None
    return None


def trsf_matrix(trsf) -> np.ndarray:
    M = np.eye(4)
    for i in range(3):
        for j in range(4):
            M[i, j] = trsf.Value(i + 1, j + 1)
    return M


# ------------------------------------------------------------------------------------ geometry


def bounding_box(shape):
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    b = Bnd_Box()
    BRepBndLib.Add_s(shape, b)
    if b.IsVoid():
        return None
    lo, hi = b.CornerMin(), b.CornerMax()
    return np.array([lo.X(), lo.Y(), lo.Z()]), np.array([hi.X(), hi.Y(), hi.Z()])


def brep_volume(shape) -> tuple[float, float]:
    """``(volume, surface area)`` of a shape by ``BRepGProp``."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    g = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, g, 1e-7, False)  # adaptive: the plain rule is off by 1 %
    a = GProp_GProps()
    BRepGProp.SurfaceProperties_s(shape, a, 1e-7)
    return float(g.Mass()), float(a.Mass())


def solids_of(shape) -> list:
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer
    out = []
    ex = TopExp_Explorer(shape, TopAbs_SOLID)
    while ex.More():
        out.append(ex.Current())
        ex.Next()
    return out


def count_shapes(shape, kind) -> int:
    from OCP.TopExp import TopExp_Explorer
    n = 0
    ex = TopExp_Explorer(shape, kind)
    while ex.More():
        n += 1
        ex.Next()
    return n


def _free_edges(shape) -> int:
    """The number of free edges (edges of one face only) of a shape's shells; 0 for closed ones."""
    from OCP.BRep import BRep_Tool
    from OCP.ShapeAnalysis import ShapeAnalysis_Shell
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_SHELL
    from OCP.TopExp import TopExp_Explorer
    ex = TopExp_Explorer(shape, TopAbs_SHELL)
    shells = []
    while ex.More():
        shells.append(ex.Current())
        ex.Next()
    if not shells:
        return -1
    if all(BRep_Tool.IsClosed_s(sh) for sh in shells):
        return 0
    sas = ShapeAnalysis_Shell()
    sas.LoadShells(shape)
    sas.CheckOrientedShells(shape, True)
    n = count_shapes(sas.FreeEdges(), TopAbs_EDGE) if sas.HasFreeEdges() else 0
    return max(n, 1)


def closed_solids(shape, where: str, name: str):
    """The closed solids of ``shape`` as one shape: kept as they are when every solid is closed,
    else every face sewn into shells that are made solids. Returns ``(shape, note)``; ``note`` says
    what was done (None: nothing)."""
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL
    solids = solids_of(shape)
    if solids and all(_free_edges(s) == 0 for s in solids):
        return _compound(solids) if len(solids) > 1 else solids[0], None
    nfaces = count_shapes(shape, TopAbs_FACE)
    if nfaces == 0:
        raise SceneError("the B-rep holds no face", path=where, entity=name)
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
    from OCP.ShapeFix import ShapeFix_Solid
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS
    lo_hi = bounding_box(shape)
    size = float(np.linalg.norm(lo_hi[1] - lo_hi[0])) if lo_hi else 1.0
    sew = BRepBuilderAPI_Sewing(1e-6 * size)
    ex = TopExp_Explorer(shape, TopAbs_FACE)
    while ex.More():
        sew.Add(ex.Current())
        ex.Next()
    sew.Perform()
    sewn = sew.SewedShape()
    free = _free_edges(sewn)
    if free:
        raise SceneError(f"the B-rep is not closed: its {nfaces} faces, sewn, leave {free} free edges "
                         "(edges of one face only); sp plans closed solids", path=where, entity=name)
    out = []
    ex = TopExp_Explorer(sewn, TopAbs_SHELL)
    while ex.More():
        ms = BRepBuilderAPI_MakeSolid(TopoDS.Shell(ex.Current()))
        fix = ShapeFix_Solid(ms.Solid())
        fix.Perform()
        out.append(fix.Solid())
        ex.Next()
    note = (f"{len(solids)} open solid(s) of {nfaces} faces sewn into {len(out)} closed solid(s)"
            if solids else f"{nfaces} faces sewn into {len(out)} closed solid(s)")
    return (_compound(out) if len(out) > 1 else out[0]), note


def _compound(shapes):
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound
    c = TopoDS_Compound()
    b = BRep_Builder()
    b.MakeCompound(c)
    for s in shapes:
        b.Add(c, s)
    return c

# ------------------------------------------------------------------------------------ STEP in


def _child(conn, fn, args, kwargs) -> None:  # pragma: no cover - runs in the forked child
    import faulthandler
    import os
    # a crash here is expected on a damaged file and reported by the parent: no traceback dump
    # from a fault handler inherited from the parent (pytest's, a user's)
    faulthandler.disable()
    try:  # OpenCASCADE's parsers print to the C++ stdout, which is sp's output (--json): drop it
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.close(null)
    except OSError:
        pass
    try:
        out = ("ok", fn(*args, **kwargs))
    except SceneError as e:
        out = ("err", (e.message, e.path, e.line, e.column, e.entity))
    except Exception as e:
        out = ("exc", f"{type(e).__name__}: {e}")
    try:
        conn.send(out)
    finally:
        conn.close()


def isolated(fn, *args, where: str, **kwargs):
    """``fn(*args, **kwargs)`` in a forked child process: OpenCASCADE can crash (a segmentation
    fault on a damaged file) where Python cannot catch it; a crash becomes a :class:`SceneError`
    that names the file. ``SP_OCC_INPROCESS=1`` runs it in this process (for profiling)."""
    import multiprocessing as mp
    import os
    if os.environ.get("SP_OCC_INPROCESS") == "1":
        return fn(*args, **kwargs)
    ctx = mp.get_context("fork")
    r, w = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(w, fn, args, kwargs), daemon=True)
    proc.start()
    w.close()
    try:
        try:
            kind, val = r.recv()
        except EOFError:
            proc.join()
            raise SceneError(f"OpenCASCADE stopped while reading the file (the reader crashed: exit "
                             f"code {proc.exitcode}); the file is damaged or uses B-rep data "
                             "OpenCASCADE cannot read", path=where) from None
    finally:
        r.close()
    proc.join()
    if kind == "ok":
        return val
    if kind == "err":
        msg, path, line, column, entity = val
        raise SceneError(msg, path=path, line=line, column=column, entity=entity)
    raise SceneError(f"OpenCASCADE failed: {val}", path=where)

