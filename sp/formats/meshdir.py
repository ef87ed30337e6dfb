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
from pathlib import Path

import numpy as np

from .. import geometry as g
from .. import model as m
from ..errors import SceneError
from .meshfile import brief, load_mesh, load_repaired, place, repair, repair_mesh, scene_parts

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
                         f"not {brief(q)}", path=str(path), entity=name)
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
            raise SceneError(f"part '{key}': a translation is [x, y, z], not {brief(t)}", path=str(path),
                             entity=name)
        mesh = _mesh_for(stems, name, path, "translation.json")
        out.append((name, mesh, _state_pose(t, key, path, name),
                    "translation.json (Assemble-Them-All)"))
    return out


def _read_single(path: Path) -> m.Assembly:
    if path.suffix.lower() in (".glb", ".gltf"):
        parts = scene_parts(path)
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
        raise SceneError(f"'units' must be one of {', '.join(m.UNIT_METRES)} (a string), not {brief(units)}",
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
            raise SceneError(f"'scale' must be a positive number, not {brief(scale)}", path=str(path),
                             entity=name)
        attrs = e.get("attributes", [])
        if not isinstance(attrs, list):
            raise SceneError("'attributes' must be a list of strings such as [\"fastener\", "
                             f"\"tool(socket_10)\"], not {brief(attrs)}", path=str(path), entity=name)
        attrs = tuple(_attribute(a, path, name) for a in attrs)
        if not mesh_path.is_file():
            raise SceneError(f"mesh file {e['mesh']!r} not found (looked for {mesh_path})",
                             path=str(path), entity=name)
        v, f, closed = load_repaired(mesh_path)
        v = place(v, scale=float(scale), pose=pose, path=str(path), entity=name,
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
        raise SceneError(f"'{what}' must be {n} finite numbers, not {brief(v)}", path=str(path), entity=name)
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
        raise SceneError(f"an attribute is a string such as 'fastener' or 'tool(socket_10)', not {brief(a)}",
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
