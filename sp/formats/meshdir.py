"""Assemblies given as meshes: a folder with one mesh per part, or a manifest.

Three inputs are read by :func:`read`:

- a **folder** of mesh files (``.obj .stl .ply .glb .gltf .off``), one part per file, the part
  named by the file's stem and given in its assembled pose; parts are in sorted file-name order.
  A folder that holds a ``scene.toml`` or ``scene.json`` is read through that manifest instead;
- a **manifest** ``scene.toml`` / ``scene.json`` (any ``.toml`` or ``.json`` name) that names, per
  part, the mesh file, its pose and its attributes (the layout is in :data:`MANIFEST_EXAMPLE`);
- a single **mesh file**: one part, or one part per named geometry of a ``.glb``/``.gltf`` scene.

Every mesh is checked and repaired where trimesh can: duplicate vertices merged, degenerate and
duplicate faces dropped, zero-volume slivers (flat components that make edges non-manifold)
dropped, small holes filled, windings made consistent and outward. A mesh that is still not a
closed manifold, or that encloses no volume, is rejected with a :class:`~sp.errors.SceneError`
that names the file and says what is wrong. Repairs are logged at INFO.

:func:`import_ata` writes a manifest for one two-part assembly of the Assemble-Them-All rotational
data set (``../shared/data/ata-rotational/<kind>/<id>/``); the manifest points at the data's OBJ
files, which are not copied.
"""

from __future__ import annotations

import json
import logging
import math
import reprlib
from pathlib import Path

import numpy as np

from .. import geometry as g
from .. import model as m
from ..errors import SceneError, SpError

__all__ = ["read", "read_manifest", "read_folder", "load_mesh", "write_manifest", "import_ata",
           "MESH_SUFFIXES", "MANIFEST_NAMES", "MANIFEST_EXAMPLE"]

log = logging.getLogger("sp")

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")
MANIFEST_NAMES = ("scene.toml", "scene.json")

#: The manifest layout (TOML; JSON holds the same keys). Paths are relative to the manifest.
MANIFEST_EXAMPLE = """\
format = "sp-meshes"           # optional
units = "mm"                   # optional: mm, cm, m, inch; none = unitless

[[parts]]
name = "bracket"               # default: the mesh file's stem
mesh = "meshes/bracket.stl"
translation = [0.0, 0.0, 0.0]  # the pose that puts the file's geometry in the assembled state:
euler_xyz = [0.0, 0.0, 0.0]    #   extrinsic x-y-z Euler angles (radians), or
# quaternion = [1, 0, 0, 0]    #   a quaternion [w, x, y, z], or
# pose = [tx, ty, tz, qw, qx, qy, qz]
scale = 1.0                    # optional, applied before the pose
attributes = ["fastener", "tool(socket_10)"]
"""

_PART_KEYS = {"name", "mesh", "translation", "euler_xyz", "quaternion", "pose", "scale", "attributes"}
_TOP_KEYS = {"format", "units", "parts", "source", "notes"}

_MAX_COORDINATE = 1e50
"""The largest vertex coordinate (absolute value) a mesh may have, in the file and once placed:
trimesh's volume and moment integrals take up to the fifth power of the coordinates, which must
stay within float64."""

_PLACE_PRECISION = 1e-6
"""How far (relative to the mesh's size) a vertex may move through float64 rounding when the mesh
is scaled and posed; beyond it the mesh has lost its shape (a tiny part posed very far away)."""

_brief_repr = reprlib.Repr()
_brief_repr.maxlevel, _brief_repr.maxlist, _brief_repr.maxtuple, _brief_repr.maxdict = 3, 8, 8, 4
_brief_repr.maxstring, _brief_repr.maxother, _brief_repr.maxlong = 60, 60, 40


def _brief(v) -> str:
    """``repr(v)`` cut short (depth, length), for error messages about manifest values."""
    return _brief_repr.repr(v)


# ------------------------------------------------------------------------------------ entry


def read(path) -> m.Assembly:
    """Read a mesh folder, a manifest or a single mesh file as an :class:`~sp.model.Assembly`."""
    p = Path(path)
    if p.is_dir():
        for name in MANIFEST_NAMES:
            if (p / name).is_file():
                return read_manifest(p / name)
        return read_folder(p)
    suf = p.suffix.lower()
    if suf in (".toml", ".json"):
        return read_manifest(p)
    if suf in MESH_SUFFIXES:
        return _read_single(p)
    raise SceneError(f"not a mesh folder, manifest or mesh file ({suf or 'no suffix'}); mesh files are "
                     f"{', '.join(MESH_SUFFIXES)}", path=str(p))


def read_folder(folder) -> m.Assembly:
    """One part per mesh file of ``folder`` (name = file stem, assembled pose), sorted by name."""
    folder = Path(folder)
    files = sorted(f for f in folder.iterdir() if f.is_file() and f.suffix.lower() in MESH_SUFFIXES)
    if not files:
        raise SceneError(f"the folder holds no mesh file ({', '.join(MESH_SUFFIXES)}) and no "
                         f"{' or '.join(MANIFEST_NAMES)}", path=str(folder))
    stems: dict[str, Path] = {}
    for f in files:
        if f.stem in stems:
            raise SceneError(f"two mesh files give part '{f.stem}': {stems[f.stem].name} and {f.name}; "
                             "rename one or write a scene.toml", path=str(folder))
        stems[f.stem] = f
    parts = tuple(m.Part(f.stem, mesh=load_mesh(f)) for f in files)
    return m.Assembly(parts, None, source=str(folder))


def _read_single(path: Path) -> m.Assembly:
    if path.suffix.lower() in (".glb", ".gltf"):
        parts = _scene_parts(path)
        return m.Assembly(parts, None, source=str(path))
    return m.Assembly((m.Part(path.stem, mesh=load_mesh(path)),), None, source=str(path))


# ------------------------------------------------------------------------------------ manifest


def read_manifest(path) -> m.Assembly:
    """Read a ``scene.toml`` / ``scene.json`` manifest (layout: :data:`MANIFEST_EXAMPLE`)."""
    path = Path(path)
    if not path.is_file():
        raise SceneError("no such manifest", path=str(path))
    doc = _parse_manifest(path)
    if not isinstance(doc, dict):
        raise SceneError("a manifest is a table with a 'parts' list", path=str(path))
    unknown = sorted(set(doc) - _TOP_KEYS)
    if unknown:
        raise SceneError(f"unknown key(s) {', '.join(unknown)}; a manifest has "
                         f"{', '.join(sorted(_TOP_KEYS))}", path=str(path))
    fmt = doc.get("format", "sp-meshes")
    if fmt != "sp-meshes":
        raise SceneError(f"format is {fmt!r}, expected 'sp-meshes'", path=str(path))
    units = doc.get("units")
    if units is not None and not isinstance(units, str):
        raise SceneError(f"'units' must be one of {', '.join(m.UNIT_METRES)} (a string), not {_brief(units)}",
                         path=str(path))
    if units is not None and units not in m.UNIT_METRES:
        raise SceneError(f"unknown unit {units!r}; use one of {', '.join(m.UNIT_METRES)}", path=str(path))
    entries = doc.get("parts")
    if not isinstance(entries, list) or not entries:
        raise SceneError("the manifest lists no parts ([[parts]] entries with a 'mesh' each)",
                         path=str(path))
    parts = []
    seen: set[str] = set()
    for k, e in enumerate(entries, 1):
        where = f"part {k}"
        if not isinstance(e, dict):
            raise SceneError(f"{where}: each part is a table with a 'mesh' key", path=str(path))
        bad = sorted(set(e) - _PART_KEYS)
        if bad:
            raise SceneError(f"{where}: unknown key(s) {', '.join(bad)}; a part has "
                             f"{', '.join(sorted(_PART_KEYS))}", path=str(path))
        if "mesh" not in e or not isinstance(e["mesh"], str):
            raise SceneError(f"{where}: 'mesh' (the mesh file, relative to the manifest) is missing",
                             path=str(path))
        mesh_path = Path(e["mesh"])
        if not mesh_path.is_absolute():
            mesh_path = path.parent / mesh_path
        name = e.get("name", mesh_path.stem)
        if not isinstance(name, str) or not name:
            raise SceneError(f"{where}: 'name' must be a non-empty string", path=str(path))
        if name in seen:
            raise SceneError(f"{where}: part name '{name}' is used twice", path=str(path), entity=name)
        seen.add(name)
        pose = _manifest_pose(e, path, name)
        scale = e.get("scale", 1.0)
        try:
            scale_ok = isinstance(scale, (int, float)) and scale > 0 and math.isfinite(scale)
        except OverflowError:  # an integer beyond float64
            scale_ok = False
        if not scale_ok:
            raise SceneError(f"'scale' must be a positive number, not {_brief(scale)}", path=str(path),
                             entity=name)
        attrs = e.get("attributes", [])
        if not isinstance(attrs, list):
            raise SceneError("'attributes' must be a list of strings such as [\"fastener\", "
                             f"\"tool(socket_10)\"], not {_brief(attrs)}", path=str(path), entity=name)
        attrs = tuple(_attribute(a, path, name) for a in attrs)
        if not mesh_path.is_file():
            raise SceneError(f"mesh file {e['mesh']!r} not found (looked for {mesh_path})",
                             path=str(path), entity=name)
        v, f = _load_repaired(mesh_path)
        v = _place(v, scale=float(scale), pose=pose, path=str(path), entity=name,
                   how=f"'scale' {float(scale)!r} and the part's pose" if "scale" in e else "the part's pose")
        parts.append(m.Part(name, mesh=m.MeshData(v, f, source=str(mesh_path)), attributes=attrs))
    return m.Assembly(tuple(parts), units, source=str(path))


def _parse_manifest(path: Path):
    try:
        text = path.read_bytes()
    except OSError as e:
        raise SceneError(f"cannot read the manifest: {e.strerror or e}", path=str(path)) from None
    if path.suffix.lower() == ".json":
        try:
            return json.loads(text)  # UTF-8, or UTF-16/32 (json detects which)
        except json.JSONDecodeError as e:
            raise SceneError(f"bad JSON: {e.msg}", path=str(path), line=e.lineno, column=e.colno) from None
        except UnicodeDecodeError as e:
            raise SceneError(f"a manifest must be UTF-8 text (byte {e.start} is not {e.encoding}: "
                             f"{e.reason})", path=str(path)) from None
        except RecursionError:
            raise SceneError("bad JSON: arrays or objects nested too deeply", path=str(path)) from None
        except ValueError as e:  # e.g. an integer of more than 4300 digits
            raise SceneError(f"bad JSON: {str(e).split(';')[0]}", path=str(path)) from None
    import tomllib
    try:
        return tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise SceneError("a manifest must be UTF-8 text", path=str(path)) from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"bad TOML: {e}", path=str(path)) from None
    except RecursionError:
        raise SceneError("bad TOML: arrays or tables nested too deeply", path=str(path)) from None
    except ValueError as e:  # e.g. an integer of more than 4300 digits
        raise SceneError(f"bad TOML: {str(e).split(';')[0]}", path=str(path)) from None


def _vector(v, n: int, what: str, path: Path, name: str) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError, OverflowError, RecursionError):
        a = None
    if a is None or a.shape != (n,) or not np.all(np.isfinite(a)):
        raise SceneError(f"'{what}' must be {n} finite numbers, not {_brief(v)}", path=str(path), entity=name)
    return a


def _quaternion(q: np.ndarray, what: str, zero: str, path: Path, name: str) -> np.ndarray:
    with np.errstate(over="ignore"):
        n = float(np.linalg.norm(q))
    if not math.isfinite(n):
        raise SceneError(f"'{what}' is too large (its norm overflows); give a unit quaternion [w, x, y, z]",
                         path=str(path), entity=name)
    if n < 1e-12:
        raise SceneError(zero, path=str(path), entity=name)
    return q


def _manifest_pose(e: dict, path: Path, name: str) -> np.ndarray:
    if "pose" in e:
        if any(k in e for k in ("translation", "euler_xyz", "quaternion")):
            raise SceneError("give either 'pose' or 'translation' with 'euler_xyz'/'quaternion', not both",
                             path=str(path), entity=name)
        p = _vector(e["pose"], 7, "pose", path, name)
        _quaternion(p[3:], "pose", "the pose's quaternion is zero", path, name)
        return g.pose(p[:3], p[3:])
    t = _vector(e.get("translation", (0.0, 0.0, 0.0)), 3, "translation", path, name)
    if "euler_xyz" in e and "quaternion" in e:
        raise SceneError("give either 'euler_xyz' or 'quaternion', not both", path=str(path), entity=name)
    if "quaternion" in e:
        q = _vector(e["quaternion"], 4, "quaternion", path, name)
        _quaternion(q, "quaternion", "the quaternion is zero", path, name)
    else:
        r = _vector(e.get("euler_xyz", (0.0, 0.0, 0.0)), 3, "euler_xyz", path, name)
        q = g.quat_from_euler_xyz(*r)
    return g.pose(t, q)


def _attribute(a, path: Path, name: str) -> m.Attribute:
    """``"fastener"`` or ``"tool(socket_10)"`` or ``"mass(0.2)"``."""
    if not isinstance(a, str) or not a.strip():
        raise SceneError(f"an attribute is a string such as 'fastener' or 'tool(socket_10)', not {_brief(a)}",
                         path=str(path), entity=name)
    s = a.strip()
    if "(" not in s:
        return m.Attribute(s)
    if not s.endswith(")"):
        raise SceneError(f"attribute {a!r} is missing its closing ')'", path=str(path), entity=name)
    head, body = s[:-1].split("(", 1)
    args: list[str | float] = []
    for x in body.split(","):
        x = x.strip()
        if not x:
            raise SceneError(f"attribute {a!r} has an empty argument", path=str(path), entity=name)
        try:
            args.append(float(x))
        except ValueError:
            args.append(x)
    return m.Attribute(head.strip(), tuple(args))


def write_manifest(path, parts: list[dict], *, units: str | None = None, notes: str | None = None) -> Path:
    """Write a ``scene.toml`` manifest. Each entry of ``parts`` holds the keys of a manifest part
    (``mesh`` is written as given: relative to the manifest or absolute)."""
    from . import _atomic_write
    path = Path(path)
    lines = []
    if notes:
        lines += [f"# {ln}" for ln in notes.splitlines()]
    lines.append('format = "sp-meshes"')
    if units is not None:
        lines.append(f"units = {json.dumps(units)}")
    for e in parts:
        bad = set(e) - _PART_KEYS
        if bad:
            raise ValueError(f"unknown part keys {sorted(bad)}")
        lines.append("")
        lines.append("[[parts]]")
        for k in ("name", "mesh", "translation", "euler_xyz", "quaternion", "pose", "scale", "attributes"):
            if k not in e:
                continue
            v = e[k]
            if isinstance(v, str):
                lines.append(f"{k} = {json.dumps(v)}")
            elif isinstance(v, (int, float)):
                lines.append(f"{k} = {float(v)!r}")
            elif k == "attributes":
                lines.append(f"{k} = [{', '.join(json.dumps(str(x)) for x in v)}]")
            else:
                lines.append(f"{k} = [{', '.join(repr(float(x)) for x in v)}]")
    _atomic_write(path, ("\n".join(lines) + "\n").encode())
    return path


# ------------------------------------------------------------------------------------ meshes


def load_mesh(path, *, pose=None, scale: float = 1.0) -> m.MeshData:
    """One mesh file as a closed, outward-oriented :class:`~sp.model.MeshData`, placed by ``pose``
    ``(7,)`` after scaling by ``scale``; repaired where trimesh can, else a SceneError. The file's
    coordinates and the placed ones must be finite and at most :data:`_MAX_COORDINATE`, and placing
    must not lose the mesh's shape to rounding."""
    path = Path(path)
    try:
        scale_ok = math.isfinite(float(scale)) and float(scale) > 0
    except (TypeError, ValueError, OverflowError):
        scale_ok = False
    if not scale_ok:
        raise SceneError(f"the scale must be a positive number, not {_brief(scale)}", path=str(path))
    v, f = _load_repaired(path)
    how = " and ".join(([f"scale {scale!r}"] if scale != 1.0 else [])
                       + (["the pose"] if pose is not None else []))
    v = _place(v, scale=scale, pose=pose, path=str(path), how=how)
    return m.MeshData(v, f, source=str(path))


def _load_repaired(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The repaired ``(vertices, faces)`` of one mesh file, as the file gives them (not placed)."""
    import trimesh
    try:
        loaded = trimesh.load(str(path), process=False, force="mesh")
    except Exception as e:  # trimesh raises many kinds for a bad file
        raise SceneError(f"cannot read the mesh: {type(e).__name__}: {e}", path=str(path)) from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise SceneError("the file holds no triangles", path=str(path))
    return repair(np.asarray(loaded.vertices), np.asarray(loaded.faces), str(path))


def _place(v: np.ndarray, *, scale: float = 1.0, pose=None, path: str, entity: str | None = None,
           how: str) -> np.ndarray:
    """``v`` scaled by ``scale``, then moved by ``pose`` ``(7,)``; a SceneError (naming ``path``,
    ``entity`` and ``how`` the mesh was placed) where the placed coordinates overflow, are too large
    or have lost the mesh's shape to rounding."""
    if scale == 1.0 and pose is None:
        return v
    out = v
    with np.errstate(over="ignore", invalid="ignore"):  # checked below
        if scale != 1.0:
            out = out * scale
        if pose is not None:
            out = g.transform_points(pose, out)

    def back(x):
        if pose is not None:
            p = np.asarray(pose, dtype=np.float64)
            x = (x - p[:3]) @ g.quat_matrix(p[3:7])
        return x / scale

    _check_placed(v, out, back, path, entity, how)
    return out


def _check_placed(v: np.ndarray, out: np.ndarray, back, path: str, entity: str | None, how: str) -> None:
    """``out``, the vertices ``v`` placed, must be finite, within :data:`_MAX_COORDINATE`, and
    ``back(out)`` (the placement undone) within :data:`_PLACE_PRECISION` of ``v``."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        _check_coordinates(out, path, entity=entity, what=f"placed by {how}, the mesh's coordinates")
        try:
            err = float(np.max(np.abs(back(out) - v)))
        except np.linalg.LinAlgError:
            raise SceneError(f"{how} is singular (it flattens the mesh)", path=path, entity=entity) from None
        size = float(np.max(np.ptp(v, axis=0)))
    if not err <= _PLACE_PRECISION * size:
        raise SceneError(f"placed by {how}, the mesh loses its shape to float64 rounding (its vertices "
                         f"move by up to {err:.3g} where it is {size:.3g} across); place it nearer the "
                         "origin or scale it less", path=path, entity=entity)


def _check_coordinates(v: np.ndarray, where: str, *, entity: str | None = None,
                       what: str | None = None) -> None:
    """Vertex coordinates must be finite and at most :data:`_MAX_COORDINATE` in absolute value;
    ``what`` names them in the message (default: the mesh file's coordinates)."""
    if not np.all(np.isfinite(v)):
        raise SceneError("the mesh has non-finite vertex coordinates" if what is None else
                         f"{what} are not finite (they overflow float64)", path=where, entity=entity)
    big = float(np.max(np.abs(v))) if v.size else 0.0
    if big > _MAX_COORDINATE:
        what = what or "the mesh's coordinates"
        raise SceneError(f"{what} are too large (up to {big:.3g}; at most "
                         f"{_MAX_COORDINATE:.0e} is accepted): rescale the mesh", path=where, entity=entity)


def _scene_parts(path: Path) -> tuple[m.Part, ...]:
    import trimesh
    try:
        scene = trimesh.load(str(path), process=False, force="scene")
    except Exception as e:
        raise SceneError(f"cannot read the mesh: {type(e).__name__}: {e}", path=str(path)) from None
    parts = []
    names: set[str] = set()
    for node in scene.graph.nodes_geometry:
        T, gname = scene.graph[node]
        geom = scene.geometry[gname]
        if not hasattr(geom, "faces") or len(geom.faces) == 0:
            continue
        name = str(node)
        if name in names:
            raise SceneError(f"two nodes named '{name}'", path=str(path))
        names.add(name)
        v0, f = repair(np.asarray(geom.vertices), np.asarray(geom.faces), f"{path}:{name}")
        T = np.asarray(T, dtype=np.float64)
        with np.errstate(over="ignore", invalid="ignore"):
            v = v0 @ T[:3, :3].T + T[:3, 3]
        _check_placed(v0, v, lambda x: np.linalg.solve(T[:3, :3], (x - T[:3, 3]).T).T, str(path), name,
                      "the node's transform")
        if np.linalg.det(T[:3, :3]) < 0:
            f = f[:, ::-1].copy()
        parts.append(m.Part(name, mesh=m.MeshData(v, f, source=f"{path}:{name}")))
    if not parts:
        raise SceneError("the scene holds no triangle mesh", path=str(path))
    return tuple(parts)


def repair(vertices: np.ndarray, faces: np.ndarray, where: str = "<mesh>") -> tuple[np.ndarray, np.ndarray]:
    """A closed, consistently outward-wound triangle mesh from ``vertices`` ``(n, 3)`` and ``faces``
    ``(m, 3)``: what trimesh can repair is repaired (and logged), what it cannot raises SceneError."""
    vertices, faces = _mesh_arrays(vertices, faces, where)
    try:
        with np.errstate(invalid="ignore", divide="ignore"):  # trimesh divides by a flat mesh's volume
            return _repair(vertices, faces, where)
    except SpError:
        raise
    except Exception as e:  # trimesh and manifold3d raise many kinds for a malformed mesh
        raise SceneError(f"the mesh cannot be processed ({type(e).__name__}: {e}); it is malformed",
                         path=where) from e


def _mesh_arrays(vertices, faces, where: str) -> tuple[np.ndarray, np.ndarray]:
    """``vertices`` as float64 ``(n, 3)``, finite and not too large, ``faces`` as int64 ``(m, 3)``
    vertex indices (integers, or floats that are whole numbers), in range; else a SceneError."""
    vertices, faces = np.asarray(vertices), np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise SceneError("not a triangle mesh", path=where)
    if vertices.dtype.kind not in "iuf":
        raise SceneError(f"the vertex coordinates are not numbers ({vertices.dtype})", path=where)
    vertices = vertices.astype(np.float64, copy=False)
    _check_coordinates(vertices, where)
    if faces.dtype.kind == "f":
        if not (np.all(np.isfinite(faces)) and np.all(faces == np.floor(faces))):
            raise SceneError("a face's vertex index is not a whole number", path=where)
    elif faces.dtype.kind not in "iu":
        raise SceneError(f"the faces' vertex indices are not integers ({faces.dtype})", path=where)
    if len(faces) and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise SceneError("a face refers to a vertex that does not exist", path=where)
    return vertices, faces.astype(np.int64, copy=False)


def _repair(vertices: np.ndarray, faces: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray]:
    import trimesh
    mesh = trimesh.Trimesh(vertices, faces, process=True, validate=False)  # merges duplicate vertices
    size = float(np.max(mesh.extents)) if len(mesh.vertices) else 0.0
    if not size > 0:
        raise SceneError("the mesh is degenerate (all its vertices coincide)", path=where)
    fixes = []
    n0 = len(mesh.faces)
    mesh.update_faces(mesh.nondegenerate_faces(height=1e-12 * size))
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) == 0:
        raise SceneError(f"the mesh is degenerate (all its {n0} faces have zero area)", path=where)
    if len(mesh.faces) < n0:
        fixes.append(f"dropped {n0 - len(mesh.faces)} degenerate or duplicate faces")
    if not mesh.is_watertight:
        # slivers: tiny closed components (flat or inside-out tetrahedra, typically) glued onto the
        # body along shared edges, which makes those edges non-manifold
        comps = mesh.split(only_watertight=False)
        vols = np.array([abs(float(c.volume)) for c in comps])
        closed = np.array([c.is_watertight for c in comps], dtype=bool)
        small = closed & (vols < 1e-3 * float(vols.sum()))
        keep = [c for c, s in zip(comps, small) if not s]
        if 0 < len(keep) < len(comps):
            fixes.append(f"dropped {len(comps) - len(keep)} sliver components (under 0.1 % of the volume)")
            mesh = trimesh.util.concatenate(keep) if len(keep) > 1 else keep[0]
            mesh.merge_vertices()
    if not mesh.is_watertight:
        trimesh.repair.fill_holes(mesh)
        if mesh.is_watertight:
            fixes.append("filled holes")
    if not mesh.is_watertight:
        # edges shared by four faces (two sheets that touch along an edge): manifold3d's merge
        # keeps such an edge split where the faces were given with separate vertices
        tri = np.asarray(mesh.vertices)[np.asarray(mesh.faces)].reshape(-1, 3)
        got = _manifold_merge(tri, np.arange(len(tri)).reshape(-1, 3))
        if got is not None:
            fixes.append("closed by manifold3d's merge (edges where two sheets touch kept apart)")
            log.info("%s: repaired the mesh: %s", where, "; ".join(fixes))
            return got
        edges = mesh.edges_sorted
        open_edges = len(trimesh.grouping.group_rows(edges, require_count=1))
        _, counts = np.unique(edges, axis=0, return_counts=True)
        nonmanifold = int(np.sum(counts > 2))
        raise SceneError(f"the mesh is not closed and could not be repaired ({open_edges} open edges, "
                         f"{nonmanifold} edges shared by more than two faces); close it in a mesh editor "
                         "(a part must be a solid)", path=where)
    if not mesh.is_winding_consistent:
        trimesh.repair.fix_winding(mesh)
        fixes.append("made the windings consistent")
        if not mesh.is_winding_consistent:
            raise SceneError("the mesh's faces cannot be oriented consistently (a non-orientable "
                             "surface)", path=where)
    if mesh.volume < 0:
        mesh.invert()
        fixes.append("turned the faces outward")
    if not mesh.volume > 1e-12 * size ** 3:
        raise SceneError("the mesh encloses no volume (a flat or inside-out surface)", path=where)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    _check_manifold(v, f, where)
    if fixes:
        log.info("%s: repaired the mesh: %s", where, "; ".join(fixes))
    return v, f


def _manifold_merge(vertices: np.ndarray, faces: np.ndarray):
    """``(vertices, faces)`` of the closed manifold that manifold3d makes of the raw triangles, or
    None where it cannot."""
    import manifold3d as mf
    from ..mesh import manifold_errors
    mesh = mf.Mesh64(vert_properties=np.ascontiguousarray(vertices, dtype=np.float64),
                     tri_verts=np.ascontiguousarray(faces, dtype=np.uint64))
    mesh.merge()
    try:
        man = mf.Manifold(mesh)
        if man.status() != mf.Error.NoError or not man.volume() > 0:
            return None
    except manifold_errors(mf):  # manifold3d 4 raises where 3 returned an error status
        return None
    out = man.to_mesh64()
    return (np.array(out.vert_properties, dtype=np.float64)[:, :3],
            np.array(out.tri_verts, dtype=np.int64))


def _check_manifold(v: np.ndarray, f: np.ndarray, where: str) -> None:
    from ..mesh import manifold_of
    man, why = manifold_of(v, f)
    if man is None:
        raise SceneError(f"the mesh is not a closed manifold ({why}) and could not be repaired", path=where)


# ------------------------------------------------------------------------------------ importers


def import_ata(folder, out_dir) -> Path:
    """Write ``out_dir/scene.toml`` for one assembly of the Assemble-Them-All rotational data set.

    ``folder`` holds ``0.obj`` (the fixed part), ``1.obj`` (the moving part) and
    ``properties.json``, whose poses are ``[x, y, z, rx, ry, rz]`` (translation, then extrinsic
    x-y-z Euler angles in radians): ``q1`` places ``0.obj`` and ``q2_start`` places ``1.obj`` in the
    assembled state. The manifest names the parts ``"1"`` and ``"0"``, the moving part first, and
    points at the OBJ files by absolute path (they are not copied). Returns the manifest's path.
    """
    folder = Path(folder).resolve()
    props = folder / "properties.json"
    if not props.is_file():
        raise SceneError("not an ATA assembly folder: properties.json is missing", path=str(folder))
    try:
        doc = json.loads(props.read_text())
    except json.JSONDecodeError as e:
        raise SceneError(f"bad JSON: {e.msg}", path=str(props), line=e.lineno) from None
    parts = []
    # the moving part first: the search tries the parts in the scene's order when no approach
    # direction has been chosen yet, and the data set defines part 1 as the one that moves
    for name, key in (("1", "q2_start"), ("0", "q1")):
        mesh = folder / f"{name}.obj"
        if not mesh.is_file():
            raise SceneError(f"{name}.obj is missing", path=str(folder))
        q = doc.get(key)
        if not isinstance(q, list) or len(q) != 6:
            raise SceneError(f"'{key}' must be [x, y, z, rx, ry, rz]", path=str(props))
        parts.append({"name": name, "mesh": str(mesh), "translation": [float(x) for x in q[:3]],
                      "euler_xyz": [float(x) for x in q[3:]]})
    out = Path(out_dir) / "scene.toml"
    notes = (f"Imported from {folder} by sp.formats.meshdir.import_ata.\n"
             "Part 1 is the moving part (pose q2_start), part 0 the fixed part (pose q1), both\n"
             "[x, y, z, rx, ry, rz] with extrinsic x-y-z Euler angles in radians.")
    return write_manifest(out, parts, notes=notes)
