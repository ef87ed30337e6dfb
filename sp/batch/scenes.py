"""The scenes of a batch: :func:`expand_scenes` (files, folders, list files, each once, with unique
result names), the files a scene reads (:func:`scene_files`), its key (:func:`scene_key`: the
scene's bytes and the plan options) and its files shipped with a job (:func:`ship_scene`).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
from pathlib import Path
from typing import Iterable, Sequence

from ..errors import SpError
from .jobs import PlanOptions, Scene

__all__ = ["expand_scenes", "scene_files", "scene_key", "ship_scene", "SCENE_SUFFIXES", "MANIFEST_NAMES",
           "MESH_SUFFIXES", "LIST_SUFFIXES"]

log = logging.getLogger("sp")

SCENE_SUFFIXES = (".sp", ".igs", ".iges")
"""Files taken as scenes when a folder of scenes is expanded (besides manifests and mesh folders)."""
MANIFEST_NAMES = ("scene.toml", "scene.json")
MESH_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")
LIST_SUFFIXES = (".txt",)


def _is_mesh_folder(p: Path) -> bool:
    return any((p / n).is_file() for n in MANIFEST_NAMES) or any(
        f.is_file() and f.suffix.lower() in MESH_SUFFIXES for f in p.iterdir())


def _expand_folder(folder: Path) -> list[Path]:
    """The scenes in ``folder``: the folder itself when it is a mesh folder (a manifest, or mesh
    files and no other scene files), else its scene files and, recursively, its subfolders."""
    entries = sorted(e for e in folder.iterdir() if not e.name.startswith("."))
    files = [e for e in entries if e.is_file() and e.suffix.lower() in SCENE_SUFFIXES]
    if any((folder / n).is_file() for n in MANIFEST_NAMES) or (not files and _is_mesh_folder(folder)):
        return [folder]
    out = list(files)
    for e in entries:
        if e.is_dir():
            out.extend(_expand_folder(e))
    return out


def _read_list(path: Path) -> list[Path]:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise SpError(f"{path}: cannot read the list of scenes: {getattr(e, 'strerror', None) or e}") from None
    out = []
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        p = Path(line)
        out.append(p if p.is_absolute() else path.parent / p)
    return out


def expand_scenes(args: Iterable[str]) -> list[Scene]:
    """The scenes named by ``args`` (files, folders, list files), in order, each once, with
    unique result names. A path on the command line that does not exist is an error; an entry of a
    list file that does not exist is kept (its job reports the error)."""
    paths: list[Path] = []
    for a in args:
        is_list = a.startswith("@")
        p = Path(a[1:] if is_list else a)
        if not p.exists():
            raise SpError(f"{p}: no such file or folder")
        if is_list or (p.is_file() and p.suffix.lower() in LIST_SUFFIXES):
            for q in _read_list(p):
                paths.extend(_expand_folder(q) if q.is_dir() else [q])
        elif p.is_dir():
            found = _expand_folder(p)
            if not found:
                log.warning("%s: no scene in this folder", p)
            paths.extend(found)
        else:
            paths.append(p)
    seen: set[str] = set()
    unique: list[Path] = []
    for p in paths:
        k = os.path.normcase(os.path.abspath(p))
        if k not in seen:
            seen.add(k)
            unique.append(p)
    return [Scene(str(p), n) for p, n in zip(unique, _names(unique))]


def _clean(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", s).strip("._") or "scene"


def _components(p: Path) -> list[str]:
    """Name components of a scene path, innermost last (a manifest is named by its folder)."""
    a = Path(os.path.abspath(p))
    if a.name.lower() in MANIFEST_NAMES:
        a = a.parent
    parts = [x for x in a.parts if x not in ("/", "\\", "")]
    if a.suffix and not a.is_dir():
        parts[-1] = a.stem
    return [_clean(x) for x in parts] or ["scene"]


def _names(paths: Sequence[Path]) -> list[str]:
    """Unique names: the stem (``x``); scenes of the same folder and stem add their suffix
    (``x-sp``, ``x-igs``); then as many parent folders as it takes (``a__x``, ``b__x``); then a
    counter. The same inputs always give the same names."""
    comps = [_components(p) for p in paths]
    same: dict[tuple, list[int]] = {}
    for i, c in enumerate(comps):
        same.setdefault(tuple(c), []).append(i)
    for ix in same.values():
        if len(ix) > 1:
            for i in ix:
                suffix = _clean(Path(paths[i]).suffix.lstrip("."))
                if suffix != "scene":
                    comps[i] = comps[i][:-1] + [f"{comps[i][-1]}-{suffix}"]
    depth = [1] * len(paths)
    names = [c[-1] for c in comps]
    for _ in range(64):
        groups: dict[str, list[int]] = {}
        for i, n in enumerate(names):
            groups.setdefault(n, []).append(i)
        grown = False
        for ix in groups.values():
            if len(ix) < 2:
                continue
            for i in ix:
                if depth[i] < len(comps[i]):
                    depth[i] += 1
                    names[i] = "__".join(comps[i][-depth[i]:])
                    grown = True
        if not grown:
            break
    out: list[str] = []
    taken: set[str] = set()
    for n in names:
        base, k = n, 2
        while n in taken:
            n = f"{base}-{k}"
            k += 1
        taken.add(n)
        out.append(n)
    return out


def _manifest_meshes(manifest: Path) -> list[Path]:
    """The mesh files a manifest names (for the key and for shipping); [] when it cannot be parsed
    (loading it will then report why)."""
    try:
        text = manifest.read_bytes()
        if manifest.suffix.lower() == ".json":
            doc = json.loads(text)
        else:
            import tomllib
            doc = tomllib.loads(text.decode("utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return []
    out = []
    for e in (doc.get("parts") or []) if isinstance(doc, dict) else []:
        if isinstance(e, dict) and isinstance(e.get("mesh"), str):
            q = Path(e["mesh"])
            q = q if q.is_absolute() else manifest.parent / q
            if q.is_file():
                out.append(q)
    return out


def scene_files(path) -> list[Path]:
    """The files that reading the scene at ``path`` reads, in a fixed order ([] if it is missing):
    the file itself; a manifest and the meshes it names; a mesh folder's mesh files."""
    p = Path(path)
    if p.is_dir():
        for n in MANIFEST_NAMES:
            if (p / n).is_file():
                return [p / n] + _manifest_meshes(p / n)
        return sorted(f for f in p.iterdir() if f.is_file() and f.suffix.lower() in MESH_SUFFIXES)
    if p.is_file():
        if p.suffix.lower() in (".toml", ".json"):
            return [p] + _manifest_meshes(p)
        return [p]
    return []


def _file_digest(path: Path) -> bytes:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.digest()


def scene_key(path, options: PlanOptions) -> str:
    """SHA-256 (hex) of the scene's files (names relative to the scene, and bytes) and of the
    options: a plan made with the same key is a plan of the same input."""
    p = Path(path)
    base = p if p.is_dir() else p.parent
    h = hashlib.sha256()
    files = scene_files(p)
    if not files:
        h.update(b"missing\0" + str(p).encode())
    for f in files:
        h.update(os.path.relpath(f, base).replace(os.sep, "/").encode() + b"\0")
        h.update(_file_digest(f))
    h.update(json.dumps(options.to_json(), sort_keys=True).encode())
    return h.hexdigest()


def ship_scene(path: str) -> tuple[dict[str, bytes], str]:
    """The scene's files by path relative to their common root, and the scene's own relative path."""
    p = Path(os.path.abspath(path))
    files = [Path(os.path.abspath(f)) for f in scene_files(p)]
    here = p if p.is_dir() else p.parent
    root = Path(os.path.commonpath([str(here)] + [str(f.parent) for f in files]))
    return ({f.relative_to(root).as_posix(): f.read_bytes() for f in files},
            p.relative_to(root).as_posix())
