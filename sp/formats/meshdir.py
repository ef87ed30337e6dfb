"""Assemblies given as meshes: a folder with one mesh per part, or a manifest.

Three inputs are read by :func:`read`:

- a **folder** of mesh files (``.obj .stl .ply .glb .gltf .off``), one part per file, the part
  named by the file's stem and placed by the folder's pose file where it has one (see below), else
  taken as stored, in its assembled pose, in sorted file-name order. A folder that holds a
  ``scene.toml`` or ``scene.json`` is read through that manifest instead;
- a **manifest** ``scene.toml`` / ``scene.json`` (any ``.toml`` or ``.json`` name) that names, per
  part, the mesh file, its pose and its attributes (the layout is in :data:`MANIFEST_EXAMPLE`);
- a single **mesh file**: one part, or one part per named geometry of a ``.glb``/``.gltf`` scene.

Every mesh is checked and repaired where trimesh can: duplicate vertices merged, degenerate and
duplicate faces dropped, zero-volume slivers (flat components that make edges non-manifold)
dropped, small holes filled, windings made consistent and outward. Repairs are logged at INFO. A
file that cannot be read, or holds no usable triangle, is rejected with a
:class:`~sp.errors.SceneError` that names the file and says what is wrong.

A folder that holds a data set's pose file is placed by it (:func:`read_folder`,
:data:`POSE_FILES`): Assemble-Them-All's ``properties.json`` (``0.obj``, ``1.obj``) or
``translation.json``, and ASAP's ``config.json`` (``final_state``). So ``sp plan`` reads
``../shared/data/asap-beam`` and ``../shared/data/ata-rotational/general/11019`` as they are.

A mesh that stays open, non-manifold or non-orientable after repair, or whose closed shells
overlap, is accepted as a *surface* with a warning (``MeshData.closed`` False): collisions use its
triangles (FCL), its volume comes from a stated approximation (:func:`sp.mesh.mesh_approximation`:
the union of its shells, a copy with its holes capped, or its convex hull), and its principal axes
and envelope come from its triangles as they are. :func:`repair` itself stays strict.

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

__all__ = ["read", "read_manifest", "read_folder", "folder_parts", "load_mesh", "write_manifest",
           "import_ata", "repair", "repair_mesh", "MESH_SUFFIXES", "MANIFEST_NAMES", "MANIFEST_EXAMPLE",
           "POSE_FILES"]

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
    """Read a mesh folder, a manifest or a single mesh file as an :class:`~sp.model.Assembly`.

    A folder is read through its manifest (``scene.toml``/``scene.json``) where it has one, else
    by :func:`read_folder`, which places the meshes by the folder's own pose file where it has one
    (Assemble-Them-All's ``properties.json`` or ``translation.json``, ASAP's ``config.json``). One
    of those pose files given as the path reads its folder that way."""
    p = Path(path)
    if p.is_dir():
        for name in MANIFEST_NAMES:
            if (p / name).is_file():
                others = [f for f in POSE_FILES if (p / f).is_file()]
                if others:
                    log.warning("%s: read through its %s; %s ignored", p, name, " and ".join(others))
                return read_manifest(p / name)
        return read_folder(p)
    suf = p.suffix.lower()
    if p.name.lower() in POSE_FILES and p.is_file():
        doc = _read_json(p)
        if not (isinstance(doc, dict) and "parts" in doc):  # a manifest may have any .json name
            return read_folder(p.parent, pose_file=p.name)
    if suf in (".toml", ".json"):
        return read_manifest(p)
    if suf in MESH_SUFFIXES:
        return _read_single(p)
    raise SceneError(f"not a mesh folder, manifest or mesh file ({suf or 'no suffix'}); mesh files are "
                     f"{', '.join(MESH_SUFFIXES)}", path=str(p))


def read_folder(folder, *, pose_file: str | None = None) -> m.Assembly:
    """One part per mesh file of ``folder``, named by the file's stem.

    Where the folder holds a data set's pose file, the parts are placed by it (see
    :data:`POSE_FILES` and :func:`folder_parts`); else each mesh is taken as stored, in its
    assembled pose, and the parts are in sorted file-name order. ``pose_file`` picks one of the
    pose files by name. The reading used is logged (INFO; WARNING where the folder holds more
    than one pose file, or meshes that its pose file leaves out) and kept on each part's mesh as
    ``placement`` (``sp info`` shows it)."""
    folder = Path(folder)
    entries = folder_parts(folder, pose_file=pose_file)
    parts = tuple(m.Part(name, mesh=load_mesh(mesh, pose=pose, placement=placement))
                  for name, mesh, pose, placement in entries)
    return m.Assembly(parts, None, source=str(folder))


# ------------------------------------------------------------------------------------ data-set folders

POSE_FILES = ("properties.json", "config.json", "translation.json")
"""The pose files of the anchors' data sets, in the order in which they are preferred when a
folder holds more than one:

- ``properties.json`` (Assemble-Them-All's rotational two-part set, as tr-rrt ships it): ``q1``
  places ``0.obj`` (the fixed part) and ``q2_start`` places ``1.obj`` (the moving part) in the
  assembled state, each ``[x, y, z, a, b, c]``: a translation and tr-rrt's roll-pitch-yaw angles
  in radians, ``R = Rx(c) Ry(b) Rz(a)`` (see :func:`_rotation`; not the x-y-z Euler reading, which
  leaves puzzle/az overlapping); ``q2_end`` (a pose far away) is not used. The parts are named
  ``"1"`` and ``"0"``, the moving part first;
- ``config.json`` (ASAP): per part (the key is the mesh file's stem), ``final_state`` is the
  assembled pose ``[x, y, z, rx, ry, rz]`` (extrinsic x-y-z Euler angles in radians, as ASAP's
  scipy ``from_euler("xyz")``) or ``[x, y, z]``; ``initial_state`` (laid out on a table) is not
  used. The parts are in the file's order;
- ``translation.json`` (Assemble-Them-All's multi-part set): per part (``"<id>"`` for
  ``<id>.obj``), the translation ``[x, y, z]`` that assembles it. The parts are in numeric order.
"""

_DATASET = {"properties.json": "Assemble-Them-All", "config.json": "ASAP",
            "translation.json": "Assemble-Them-All"}


def _read_json(path: Path):
    try:
        text = path.read_bytes()
    except OSError as e:
        raise SceneError(f"cannot read the file: {e.strerror or e}", path=str(path)) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise SceneError(f"bad JSON: {e.msg}", path=str(path), line=e.lineno, column=e.colno) from None
    except (UnicodeDecodeError, RecursionError, ValueError) as e:
        raise SceneError(f"bad JSON: {type(e).__name__}: {str(e).split(';')[0]}", path=str(path)) from None


def _pose_doc_kind(name: str, doc) -> str | None:
    """Whether ``doc`` (the parsed ``name``) is laid out as its data set's pose file: the reason
    it is not, or None where it is."""
    if not isinstance(doc, dict) or not doc:
        return "it is not a JSON object with one entry per part"
    if name == "properties.json":
        if "q1" not in doc and "q2_start" not in doc:
            return "it has neither 'q1' nor 'q2_start'"
    elif name == "config.json":
        if not all(isinstance(v, dict) for v in doc.values()) or \
                not any("final_state" in v for v in doc.values()):
            return "it has no per-part 'final_state'"
    elif name == "translation.json":
        if not all(isinstance(v, list) for v in doc.values()):
            return "its values are not [x, y, z] lists"
    return None


def _rotation(r, convention: str) -> np.ndarray:
    """The quaternion of a data set's three angles (radians) ``r``.

    ``"euler_xyz"`` (ASAP, scipy's ``from_euler("xyz", r)``): about world x by ``r[0]``, then world y
    by ``r[1]``, then world z by ``r[2]``: ``R = Rz(r2) Ry(r1) Rx(r0)``.

    ``"rpy_xyz"`` (tr-rrt's ``properties.json``: spatialmath's ``SE3.RPY(r, order="xyz")``):
    ``R = Rx(r2) Ry(r1) Rz(r0)``, that is about world z by ``r[0]``, then world y by ``r[1]``, then
    world x by ``r[2]`` (scipy's ``from_euler("zyx", r)``). Checked on the data: puzzle/az, the one
    assembly whose ``q2_start`` rotates, fits (the parts' overlap is 0.00 % of the moving part's
    volume) where the x-y-z reading leaves 4.4 % of it inside the fixed part."""
    if convention == "euler_xyz":
        return g.quat_from_euler_xyz(*r)
    if convention != "rpy_xyz":
        raise ValueError(f"unknown angle convention {convention!r}")
    rx, ry, rz = (g.quat_matrix(g.quat_from_axis_angle(a, t))
                  for a, t in (((1.0, 0.0, 0.0), r[2]), ((0.0, 1.0, 0.0), r[1]), ((0.0, 0.0, 1.0), r[0])))
    return g.matrix_quat(rx @ ry @ rz)


def _state_pose(q, what: str, path: Path, name: str, convention: str = "euler_xyz") -> np.ndarray:
    """The pose ``(7,)`` of a data set's state ``[x, y, z]`` or ``[x, y, z, a, b, c]`` (angles in
    radians, in the data set's ``convention``: see :func:`_rotation`)."""
    try:
        a = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError, OverflowError, RecursionError):
        a = None
    if a is None or a.ndim != 1 or len(a) not in (3, 6) or not np.all(np.isfinite(a)):
        raise SceneError(f"'{what}' must be [x, y, z, rx, ry, rz] (or [x, y, z]) of finite numbers, "
                         f"not {_brief(q)}", path=str(path), entity=name)
    r = a[3:] if len(a) == 6 else np.zeros(3)
    return g.pose(a[:3], _rotation(r, convention))


def _mesh_files(folder: Path) -> dict[str, Path]:
    files = sorted(f for f in folder.iterdir() if f.is_file() and f.suffix.lower() in MESH_SUFFIXES)
    stems: dict[str, Path] = {}
    for f in files:
        if f.stem in stems:
            raise SceneError(f"two mesh files give part '{f.stem}': {stems[f.stem].name} and {f.name}; "
                             "rename one or write a scene.toml", path=str(folder))
        stems[f.stem] = f
    return stems


def folder_parts(folder, *, pose_file: str | None = None) -> list[tuple[str, Path, np.ndarray | None, str]]:
    """``(name, mesh file, pose or None, placement)`` per part of a mesh folder, as
    :func:`read_folder` reads it (the pose files: :data:`POSE_FILES`)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise SceneError("no such folder", path=str(folder))
    stems = _mesh_files(folder)
    if not stems:
        raise SceneError(f"the folder holds no mesh file ({', '.join(MESH_SUFFIXES)}) and no "
                         f"{' or '.join(MANIFEST_NAMES)}", path=str(folder))
    if pose_file is not None and pose_file.lower() not in POSE_FILES:
        raise SceneError(f"not a pose file; sp reads {', '.join(POSE_FILES)}", path=str(folder / pose_file))
    names = [(pose_file.lower(), pose_file)] if pose_file is not None else \
        [(n, n) for n in POSE_FILES if (folder / n).is_file()]
    found = []
    for n, file_name in names:
        path = folder / file_name
        doc = _read_json(path)
        why = _pose_doc_kind(n, doc)
        if why is None:
            found.append((n, path, doc))
        elif pose_file is not None:
            raise SceneError(f"not {_DATASET.get(n, 'a data set')}'s {n}: {why}", path=str(path))
        else:
            log.info("%s: %s is not %s's pose file (%s): ignored", folder, n, _DATASET[n], why)
    if not found:
        log.info("%s: a plain mesh folder (no pose file): each mesh is taken as stored, assembled", folder)
        return [(s, f, None, "as stored (a plain mesh folder)") for s, f in stems.items()]
    n, path, doc = found[0]
    if len(found) > 1:
        log.warning("%s: the folder holds %s; read by %s (%s's layout), %s ignored", folder,
                    " and ".join(x[0] for x in found), n, _DATASET[n], " and ".join(x[0] for x in found[1:]))
    if n == "properties.json":
        entries = _ata_entries(folder, path, doc, stems)
        how = "Assemble-Them-All two-part folder: 1 placed by q2_start, 0 by q1 of properties.json"
    elif n == "config.json":
        entries = _asap_entries(path, doc, stems)
        how = "ASAP folder: each part placed at its final_state in config.json"
    else:
        entries = _translation_entries(path, doc, stems)
        how = "Assemble-Them-All folder: each part translated by translation.json"
    used = {e[1] for e in entries}
    left = [f.name for f in stems.values() if f not in used]
    if left:
        log.warning("%s: %s places no part for %s: left out", folder, n, ", ".join(left))
    log.info("%s: read as an %s", folder, how)
    return entries


def _mesh_for(stems: dict[str, Path], name: str, path: Path, what: str) -> Path:
    f = stems.get(name)
    if f is None:
        raise SceneError(f"{what} places part '{name}', but the folder has no {name}.obj (or other mesh "
                         f"file named {name})", path=str(path), entity=name)
    return f


def _ata_entries(folder: Path, path: Path, doc: dict, stems: dict[str, Path]):
    out = []
    # the moving part first: the search tries the parts in the scene's order when no approach
    # direction has been chosen yet, and the data set defines part 1 as the one that moves
    for name, key in (("1", "q2_start"), ("0", "q1")):
        if key not in doc:
            raise SceneError(f"'{key}' (the assembled pose of {name}.obj) is missing", path=str(path))
        mesh = _mesh_for(stems, name, path, f"properties.json ('{key}')")
        out.append((name, mesh, _state_pose(doc[key], key, path, name, "rpy_xyz"),
                    f"'{key}' of properties.json (Assemble-Them-All)"))
    return out


def _part_key(key: str) -> str:
    k = Path(key)
    return k.stem if k.suffix.lower() in MESH_SUFFIXES else key


def _asap_entries(path: Path, doc: dict, stems: dict[str, Path]):
    out = []
    for key, val in doc.items():
        name = _part_key(str(key))
        if not isinstance(val, dict) or "final_state" not in val:
            raise SceneError(f"part '{key}' has no 'final_state' (its assembled pose)", path=str(path),
                             entity=name)
        mesh = _mesh_for(stems, name, path, "config.json")
        out.append((name, mesh, _state_pose(val["final_state"], "final_state", path, name),
                    "'final_state' of config.json (ASAP)"))
    return out


def _translation_entries(path: Path, doc: dict, stems: dict[str, Path]):
    keys = [str(k) for k in doc]
    try:
        keys.sort(key=lambda k: int(_part_key(k)))
    except ValueError:
        pass  # not all numeric: the file's order
    out = []
    for key in keys:
        name = _part_key(key)
        t = doc[key]
        if not (isinstance(t, list) and len(t) == 3):
            raise SceneError(f"part '{key}': a translation is [x, y, z], not {_brief(t)}", path=str(path),
                             entity=name)
        mesh = _mesh_for(stems, name, path, "translation.json")
        out.append((name, mesh, _state_pose(t, key, path, name),
                    "translation.json (Assemble-Them-All)"))
    return out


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
        v, f, closed = _load_repaired(mesh_path)
        v = _place(v, scale=float(scale), pose=pose, path=str(path), entity=name,
                   how=f"'scale' {float(scale)!r} and the part's pose" if "scale" in e else "the part's pose")
        parts.append(m.Part(name, mesh=m.MeshData(v, f, source=str(mesh_path), closed=closed,
                                                  placement=f"the pose in {path.name}"),
                            attributes=attrs))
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
    from ..io import atomic_write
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
    atomic_write(path, ("\n".join(lines) + "\n").encode())
    return path


# ------------------------------------------------------------------------------------ meshes


def load_mesh(path, *, pose=None, scale: float = 1.0, placement: str | None = None) -> m.MeshData:
    """One mesh file as an outward-oriented :class:`~sp.model.MeshData`, placed by ``pose``
    ``(7,)`` after scaling by ``scale``; repaired where trimesh can. A mesh that stays open (or
    non-manifold, or self-intersecting) is kept as a surface (``closed`` False) with a warning;
    a file that cannot be read, or holds nothing usable, is a SceneError. The file's coordinates
    and the placed ones must be finite and at most :data:`_MAX_COORDINATE`, and placing must not
    lose the mesh's shape to rounding. ``placement`` (how the pose was found) is kept on the mesh."""
    path = Path(path)
    try:
        scale_ok = math.isfinite(float(scale)) and float(scale) > 0
    except (TypeError, ValueError, OverflowError):
        scale_ok = False
    if not scale_ok:
        raise SceneError(f"the scale must be a positive number, not {_brief(scale)}", path=str(path))
    v, f, closed = _load_repaired(path)
    how = " and ".join(([f"scale {scale!r}"] if scale != 1.0 else [])
                       + ([placement or "the pose"] if pose is not None else []))
    v = _place(v, scale=scale, pose=pose, path=str(path), how=how)
    return m.MeshData(v, f, source=str(path), closed=closed, placement=placement)


def _load_repaired(path: Path) -> tuple[np.ndarray, np.ndarray, bool]:
    """The repaired ``(vertices, faces, closed)`` of one mesh file, as the file gives them (not
    placed); ``closed`` is False for a mesh kept as a surface."""
    import trimesh
    try:
        loaded = trimesh.load(str(path), process=False, force="mesh")
    except Exception as e:  # trimesh raises many kinds for a bad file
        raise SceneError(f"cannot read the mesh: {type(e).__name__}: {e}", path=str(path)) from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise SceneError("the file holds no triangles", path=str(path))
    return repair_mesh(np.asarray(loaded.vertices), np.asarray(loaded.faces), str(path))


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
        v0, f, closed = repair_mesh(np.asarray(geom.vertices), np.asarray(geom.faces), f"{path}:{name}")
        T = np.asarray(T, dtype=np.float64)
        with np.errstate(over="ignore", invalid="ignore"):
            v = v0 @ T[:3, :3].T + T[:3, 3]
        _check_placed(v0, v, lambda x: np.linalg.solve(T[:3, :3], (x - T[:3, 3]).T).T, str(path), name,
                      "the node's transform")
        if np.linalg.det(T[:3, :3]) < 0:
            f = f[:, ::-1].copy()
        parts.append(m.Part(name, mesh=m.MeshData(v, f, source=f"{path}:{name}", closed=closed,
                                                  placement="the node's transform")))
    if not parts:
        raise SceneError("the scene holds no triangle mesh", path=str(path))
    return tuple(parts)


def repair(vertices: np.ndarray, faces: np.ndarray, where: str = "<mesh>") -> tuple[np.ndarray, np.ndarray]:
    """A closed, consistently outward-wound triangle mesh from ``vertices`` ``(n, 3)`` and ``faces``
    ``(m, 3)``: what trimesh can repair is repaired (and logged), what it cannot raises SceneError."""
    v, f, _closed = repair_mesh(vertices, faces, where, allow_open=False)
    return v, f


def repair_mesh(vertices: np.ndarray, faces: np.ndarray, where: str = "<mesh>", *,
                allow_open: bool = True) -> tuple[np.ndarray, np.ndarray, bool]:
    """``(vertices, faces, closed)``: the mesh repaired as :func:`repair` does. With ``allow_open``,
    a mesh that stays open, non-manifold or non-orientable, or whose closed shells overlap, is kept
    as a surface (``closed`` False) with a warning that says what its volume is taken from
    (:func:`sp.mesh.approximate_solid`); a surface is wound consistently where it can be, and
    outward about its centroid. Without it such a mesh raises SceneError."""
    vertices, faces = _mesh_arrays(vertices, faces, where)
    try:
        with np.errstate(invalid="ignore", divide="ignore"):  # trimesh divides by a flat mesh's volume
            return _repair(vertices, faces, where, allow_open)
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


def _repair(vertices: np.ndarray, faces: np.ndarray, where: str,
            allow_open: bool = False) -> tuple[np.ndarray, np.ndarray, bool]:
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
        nf = len(mesh.faces)
        trimesh.repair.fill_holes(mesh)
        if mesh.is_watertight:
            fixes.append("filled holes")
        elif len(mesh.faces) > nf:
            fixes.append(f"filled small holes ({len(mesh.faces) - nf} faces)")
    if not mesh.is_watertight:
        # edges shared by four faces (two sheets that touch along an edge): manifold3d's merge
        # keeps such an edge split where the faces were given with separate vertices
        tri = np.asarray(mesh.vertices)[np.asarray(mesh.faces)].reshape(-1, 3)
        got = _manifold_merge(tri, np.arange(len(tri)).reshape(-1, 3))
        if got is not None:
            fixes.append("closed by manifold3d's merge (edges where two sheets touch kept apart)")
            log.info("%s: repaired the mesh: %s", where, "; ".join(fixes))
            return _closed_or_shells(*got, where, allow_open)
        edges = mesh.edges_sorted
        open_edges = len(trimesh.grouping.group_rows(edges, require_count=1))
        _, counts = np.unique(edges, axis=0, return_counts=True)
        nonmanifold = int(np.sum(counts > 2))
        what = f"{open_edges} open edges, {nonmanifold} edges shared by more than two faces"
        if not allow_open:
            raise SceneError(f"the mesh is not closed and could not be repaired ({what}); close it in a "
                             "mesh editor (a part must be a solid)", path=where)
        return _surface(mesh, where, fixes, f"the mesh is not closed and could not be repaired ({what})")
    if not mesh.is_winding_consistent:
        trimesh.repair.fix_winding(mesh)
        fixes.append("made the windings consistent")
        if not mesh.is_winding_consistent:
            if not allow_open:
                raise SceneError("the mesh's faces cannot be oriented consistently (a non-orientable "
                                 "surface)", path=where)
            return _surface(mesh, where, fixes, "the mesh's faces cannot be oriented consistently "
                            "(a non-orientable surface)")
    if mesh.volume < 0:
        mesh.invert()
        fixes.append("turned the faces outward")
    if not mesh.volume > 1e-12 * size ** 3:
        if not allow_open:
            raise SceneError("the mesh encloses no volume (a flat or inside-out surface)", path=where)
        return _surface(mesh, where, fixes, "the mesh encloses no volume (a flat or two-sided surface)")
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    man = None
    if allow_open:
        from ..mesh import manifold_of
        man, why = manifold_of(v, f)
        if man is None:
            return _surface(mesh, where, fixes, f"the mesh is not a closed manifold ({why})")
    else:
        _check_manifold(v, f, where)
    if fixes:
        log.info("%s: repaired the mesh: %s", where, "; ".join(fixes))
    return _closed_or_shells(v, f, where, allow_open, man)


def _closed_or_shells(v: np.ndarray, f: np.ndarray, where: str, allow_open: bool, man=None):
    """``(v, f, closed)`` of a closed mesh: with ``allow_open``, ``closed`` is False (with a
    warning) where its shells overlap, so that its volume is that of their union, not their sum.
    ``man``: the mesh's manifold where the caller has built it."""
    if not allow_open or len(f) < 8:  # fewer faces than two tetrahedra: one shell
        return v, f, True
    from ..mesh import approximate_solid
    _man, how = approximate_solid(v, f, man)
    if how.startswith("the union"):
        log.warning("%s: the mesh is self-intersecting (its closed shells overlap); read as a surface: "
                    "collisions use its triangles, its volume comes from %s", where, how)
        return v, f, False
    return v, f, True


def _surface(mesh, where: str, fixes: list, why: str):
    """A mesh that is not a solid kept as a surface: windings made consistent where they can be and
    turned outward about the centroid, and a warning that says what its volume is taken from."""
    import trimesh
    if not mesh.is_winding_consistent:
        trimesh.repair.fix_winding(mesh)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    tri = v[f] - v.mean(axis=0)
    signed = float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum()) / 6.0
    size = float(np.max(np.ptp(v, axis=0)))
    if mesh.is_winding_consistent and signed < -1e-9 * size ** 3:
        f = f[:, ::-1].copy()
        fixes.append("turned the faces outward")
    from ..mesh import approximate_solid
    _man, how = approximate_solid(v, f)
    log.warning("%s: %s; read as a surface: collisions use its triangles, its volume comes from %s "
                "(principal axes and envelope from its triangles)%s", where, why, how,
                f" (repairs: {'; '.join(fixes)})" if fixes else "")
    return v, f, False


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

    ``sp plan FOLDER`` reads such a folder the same way without a manifest (:func:`read_folder`);
    the manifest is for editing (attributes, a pose changed by hand).
    """
    folder = Path(folder).resolve()
    props = folder / "properties.json"
    if not props.is_file():
        raise SceneError("not an ATA assembly folder: properties.json is missing", path=str(folder))
    doc = _read_json(props)
    why = _pose_doc_kind("properties.json", doc)
    if why is not None:
        raise SceneError(f"not an ATA assembly folder's properties.json: {why}", path=str(props))
    parts = []
    for name, mesh, pose, _placement in _ata_entries(folder, props, doc, _mesh_files(folder)):
        parts.append({"name": name, "mesh": str(mesh), "translation": [float(x) for x in pose[:3]],
                      "quaternion": [float(x) + 0.0 for x in pose[3:]]})
    out = Path(out_dir) / "scene.toml"
    notes = (f"Imported from {folder} by sp.formats.meshdir.import_ata.\n"
             "Part 1 is the moving part (pose q2_start), part 0 the fixed part (pose q1). The data's\n"
             "[x, y, z, a, b, c] are tr-rrt's (spatialmath SE3.RPY(order='xyz')): R = Rx(c) Ry(b) Rz(a),\n"
             "written here as quaternions [w, x, y, z].")
    return write_manifest(out, parts, notes=notes)
