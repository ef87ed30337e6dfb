"""Scene formats: one module per format, and :func:`load` that picks one by the file's suffix.

- ``.sp``: the seed's knowledge representation as text (:mod:`sp.formats.kr`)
- ``.igs``, ``.iges``: IGES (:mod:`sp.formats.iges`)
- a folder of meshes, or ``scene.toml`` / ``scene.json``: mesh assemblies (:mod:`sp.formats.meshdir`)
- ``.step``, ``.stp``: STEP assemblies through OpenCASCADE (:mod:`sp.formats.occ`, the extra
  ``sp[cad]``); B-rep solids in IGES go the same way
"""

from __future__ import annotations

from pathlib import Path

from ..errors import SceneError
from ..io import atomic_write
from ..model import Assembly

__all__ = ["load", "save", "SUFFIXES"]

SUFFIXES = {".sp": "kr", ".igs": "iges", ".iges": "iges", ".toml": "meshdir", ".json": "meshdir",
            ".step": "step", ".stp": "step"}
MESH_SUFFIXES = {".obj", ".stl", ".ply", ".glb", ".gltf", ".off"}


def load(path, *, units: str | None = None, mesh_accuracy: float | None = None) -> Assembly:
    """Read a scene. ``units`` overrides (or supplies) the model's length unit. ``mesh_accuracy``
    is the chordal deflection of B-rep tessellation (STEP, B-rep IGES) relative to each part's
    size (None: :data:`sp.formats.occ.DEFAULT_ACCURACY`); other formats ignore it."""
    p = Path(path)
    if not p.exists():
        raise SceneError("no such file or folder", path=str(path))
    if p.is_dir():
        from . import meshdir
        asm = meshdir.read(p)
    else:
        kind = SUFFIXES.get(p.suffix.lower())
        if kind is None and p.suffix.lower() in MESH_SUFFIXES:
            kind = "meshdir"
        if kind == "kr":
            from . import kr
            asm = kr.read(p)
        elif kind == "iges":
            from . import iges
            asm = iges.read(p, mesh_accuracy=mesh_accuracy)
        elif kind == "step":
            from . import occ
            asm = occ.read_step(p, mesh_accuracy=mesh_accuracy)
        elif kind == "meshdir":
            from . import meshdir
            asm = meshdir.read(p)
        else:
            raise SceneError(
                f"unknown scene format {p.suffix!r}; sp reads .sp, .igs/.iges, .step/.stp, mesh folders and "
                "scene.toml/scene.json manifests", path=str(path))
    if units is not None:
        from dataclasses import replace
        from ..model import UNIT_METRES
        if units not in UNIT_METRES:
            raise SceneError(f"unknown unit {units!r}; use one of {', '.join(UNIT_METRES)}", path=str(path))
        asm = replace(asm, units=units)
    return asm


def save(assembly: Assembly, path) -> None:
    """Write a scene; the suffix picks the format (.sp, .igs/.iges, .step/.stp, or a mesh: .stl .obj
    .glb .ply)."""
    p = Path(path)
    suf = p.suffix.lower()
    if suf == ".sp":
        from . import kr
        text = kr.dumps(assembly)
        atomic_write(p, text.encode())
    elif suf in (".igs", ".iges"):
        from . import iges
        atomic_write(p, iges.dumps(assembly).encode("ascii"))
    elif suf in (".step", ".stp"):
        from . import occ
        occ.write_step(assembly, p)
    elif suf in MESH_SUFFIXES:
        from ..mesh import assembly_trimesh
        scene = assembly_trimesh(assembly)
        data = scene.export(file_type=suf.lstrip("."))
        atomic_write(p, data if isinstance(data, bytes) else data.encode())
    else:
        raise SceneError(f"cannot write {suf!r}; use .sp, .igs, .step, .stl, .obj, .ply or .glb", path=str(path))
