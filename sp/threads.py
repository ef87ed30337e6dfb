"""Modelled threads whose true axis and pitch are known: a bolt in a nut (or a threaded block).

The thread is a **twisted extrusion** (manifold3d ``CrossSection.extrude(..., twist_degrees=...)``)
of an off-centre disc: the disc of radius ``radius - depth / 2`` whose centre is ``depth / 2`` from
the axis, turned about the axis by one full turn per ``pitch`` of height. Its surface is a helical
worm (a round thread of depth ``depth``) that is carried into itself by the screw motion of that
pitch about the axis and by no other motion; it slides along no straight line and turns about no
fixed axis. The nut's hole is the same twisted extrusion of the disc grown by ``clearance`` and
subtracted from the nut's body: a positive clearance leaves a gap all round the thread, zero or a
negative one makes the flanks touch or overlap (the assembled pose then overlaps, as many CAD
exports of threads do).

The axis is the world's ``+z`` axis through the origin, so that the screw motion is a rotation
about ``z`` with a translation along it: a point ``p`` goes to ``Rz(theta) p + (h theta) z`` with
``h = pitch / 2 pi`` (right hand) or ``-pitch / 2 pi`` (left hand). The bolt's head, when there is
one, sits on the nut's top face (``z = nut_height``), so the bolt unscrews upwards and the nut
unscrews downwards off the bolt's tip.

Both extrusions are cut into layers ``pitch / per_turn`` apart (the bolt's ``bolt_refine`` times
finer), at heights that are multiples of that spacing, so that the facets of the bolt and the hole
match layer for layer: turned along the true helix by a whole layer of the bolt, the pair is an
exact copy of the assembled pose. Between layers the facets do not match exactly: the flat facets
of a helical surface deviate from it, and the overlap of interfering flanks gets deeper by up to
about a tolerance (measured: at ``per_turn = 20`` the least erosion that separates the pair rises
from 0.0202 to 0.0212 per part between layers, at 40 from 0.0198 to 0.0200). The gap of a
positive clearance must exceed that deviation (about ``r (pi / per_turn)^2 / 2`` at radius ``r``).

:func:`bolt_and_nut` returns the :class:`~sp.model.Assembly` of mesh parts; :func:`write_scene`
writes it as a scene folder (one PLY file per part and a ``scene.toml``) for ``sp plan``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import model as m
from .errors import SceneError

__all__ = ["ThreadSpec", "bolt_and_nut", "write_scene", "screw_pose"]


@dataclass(frozen=True)
class ThreadSpec:
    """The parameters of a modelled bolt and nut (lengths in model units)."""

    pitch: float = 0.6
    """Axial advance per turn."""
    hand: str = "right"
    """``"right"`` or ``"left"``."""
    clearance: float = 0.03
    """Radial growth of the hole's section over the bolt's: positive, a gap; zero or negative,
    touching or interfering flanks."""
    radius: float = 1.0
    """The bolt's major radius (the thread's crest)."""
    depth: float = 0.3
    """Radial depth of the thread (crest minus root radius)."""
    length: float = 2.4
    """Length of the bolt's thread (below the head)."""
    nut_height: float = 1.2
    """Height of the nut (``z`` from 0 to ``nut_height``); the bolt's thread starts below it."""
    nut_radius: float = 1.7
    """Circumradius of the nut's hexagon (``nut_sides`` sides; 0 sides: a square block)."""
    nut_sides: int = 6
    head: bool = True
    """Give the bolt a head (a cylinder) resting on the nut's top face."""
    head_radius: float = 1.3
    head_height: float = 0.5
    flange: float = 0.0
    """Radius of a flange at the bottom of the nut (0: none); it is ``flange_height`` thick."""
    flange_height: float = 0.3
    countersink: float = 0.1
    """Radial width of the 45-degree conical entry of the nut's hole beyond the thread's crest, at
    both faces (0: none)."""
    segments: int = 16
    """Vertices of the thread's section (twice as many on the head's circle)."""
    per_turn: int = 36
    """Layers per turn of the nut's hole."""
    bolt_refine: int = 2
    """The bolt's layers are this many times finer than the hole's (its facets then deviate less
    from the helical surface)."""

    def __post_init__(self) -> None:
        def bad(msg):
            raise SceneError(f"thread: {msg}")
        for k in ("pitch", "radius", "depth", "length", "nut_height", "nut_radius", "head_radius",
                  "head_height", "flange_height"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                bad(f"{k} must be a positive number, not {v!r}")
        if self.hand not in ("right", "left"):
            bad(f"hand must be 'right' or 'left', not {self.hand!r}")
        if not (math.isfinite(self.clearance) and abs(self.clearance) < 0.25 * self.depth):
            bad(f"clearance must be a number smaller in size than a quarter of the depth "
                f"({0.25 * self.depth:.4g}), not {self.clearance!r}")
        if not self.depth < self.radius:
            bad("depth must be smaller than the radius")
        if self.nut_sides not in (0,) and self.nut_sides < 3:
            bad("nut_sides must be 0 (a square block) or at least 3")
        if self.nut_radius * (math.cos(math.pi / self.nut_sides) if self.nut_sides else 1.0) <= \
                self.radius + max(self.clearance, 0.0) + 0.05 * self.radius:
            bad("nut_radius leaves no wall around the thread")
        if self.head and self.head_radius <= self.radius:
            bad("head_radius must be larger than the radius")
        if self.flange and self.flange <= self.nut_radius:
            bad("flange must be 0 or larger than nut_radius")
        if not self.length > self.nut_height:
            bad("length must be larger than nut_height (the bolt passes through the nut)")
        if not (math.isfinite(self.countersink) and self.countersink >= 0):
            bad(f"countersink must be 0 or a positive number, not {self.countersink!r}")
        if int(self.segments) < 8 or int(self.per_turn) < 8 or int(self.bolt_refine) < 1:
            bad("segments and per_turn must be at least 8, bolt_refine at least 1")

    @property
    def lead(self) -> float:
        """Signed axial advance per radian turned about ``+z`` (positive: right hand)."""
        return (1.0 if self.hand == "right" else -1.0) * self.pitch / (2 * math.pi)


def screw_pose(spec: ThreadSpec, theta: float) -> np.ndarray:
    """The pose ``[tx, ty, tz, qw, qx, qy, qz]`` of the true screw motion turned by ``theta``
    radians about ``+z`` (through the origin): translation ``lead * theta`` along ``z``."""
    return np.array([0.0, 0.0, spec.lead * theta, math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2)])


def _mf():
    import manifold3d
    return manifold3d


def _twisted(spec: ThreadSpec, grow: float, z0: float, z1: float, layer: float):
    """The thread's twisted extrusion between heights ``z0`` and ``z1`` (multiples of ``layer``),
    of the section grown by ``grow``, in phase with the helix through the origin."""
    mf = _mf()
    e = 0.5 * spec.depth
    r = spec.radius - e + grow
    sign = 1.0 if spec.hand == "right" else -1.0
    turns_per_z = sign / spec.pitch
    n = int(round((z1 - z0) / layer))
    if n < 1:
        raise SceneError("thread: a twisted extrusion needs at least one layer")
    phase0 = 360.0 * turns_per_z * z0
    twist = 360.0 * turns_per_z * (z1 - z0)
    cs = mf.CrossSection.circle(r, int(spec.segments)).translate((e, 0.0)).rotate(phase0)
    return cs.extrude(z1 - z0, n - 1, twist).translate((0.0, 0.0, z0))


def _mesh(man, name: str) -> m.MeshData:
    mesh = man.to_mesh64()
    v = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    f = np.asarray(mesh.tri_verts, dtype=np.int64)
    if len(f) == 0:
        raise SceneError(f"thread: the {name} came out empty")
    return m.MeshData(v, f, source=f"sp.threads:{name}")


def _snap(z: float, layer: float, up: bool) -> float:
    k = z / layer
    return layer * (math.ceil(k - 1e-9) if up else math.floor(k + 1e-9))


def bolt_and_nut(spec: ThreadSpec | None = None, **kw) -> m.Assembly:
    """The assembly ``(bolt, nut)`` in its assembled pose (keywords: those of :class:`ThreadSpec`)."""
    mf = _mf()
    if spec is None:
        spec = ThreadSpec(**kw)
    elif kw:
        from dataclasses import replace
        spec = replace(spec, **kw)
    layer_n = spec.pitch / int(spec.per_turn)
    layer_b = layer_n / int(spec.bolt_refine)
    H = spec.nut_height
    # the bolt: thread from below the nut up into the head (or to its own end)
    top = H + (0.5 * spec.head_height if spec.head else 0.0)
    zb1 = _snap(top, layer_n, up=True)
    zb0 = _snap(zb1 - spec.length - (0.5 * spec.head_height if spec.head else 0.0), layer_n, up=False)
    bolt = _twisted(spec, 0.0, zb0, zb1, layer_b)
    if spec.head:
        head = mf.Manifold.cylinder(spec.head_height, spec.head_radius, spec.head_radius,
                                    int(spec.segments) * 2).translate((0.0, 0.0, H))
        bolt = bolt + head
    # the nut: a prism with the grown twisted hole, running past both faces
    if spec.nut_sides:
        body = mf.Manifold.cylinder(H, spec.nut_radius, spec.nut_radius, int(spec.nut_sides))
    else:
        s = spec.nut_radius * math.sqrt(2.0)
        body = mf.Manifold.cube((s, s, H), True).translate((0.0, 0.0, 0.5 * H))
    if spec.flange:
        body = body + mf.Manifold.cylinder(spec.flange_height, spec.flange, spec.flange,
                                           int(spec.segments) * 2)
    zh0 = _snap(-0.25 * H, layer_n, up=False)
    zh1 = _snap(1.25 * H, layer_n, up=True)
    nut = body - _twisted(spec, spec.clearance, zh0, zh1, layer_n)
    if spec.countersink:
        # a conical entry at both faces (as on real nuts): the hole's rim is clear of the thread
        r_out = spec.radius + abs(spec.clearance) + spec.countersink
        r_in = spec.radius - spec.depth - abs(spec.clearance)
        h = r_out - r_in  # 45 degrees
        cone = mf.Manifold.cylinder(h + spec.countersink, r_out + spec.countersink, r_in - 1e-3 * spec.radius,
                                    int(spec.segments) * 2)
        nut = nut - cone.translate((0.0, 0.0, -spec.countersink))
        nut = nut - cone.mirror((0.0, 0.0, 1.0)).translate((0.0, 0.0, H + spec.countersink))
    hand = "rh" if spec.hand == "right" else "lh"
    parts = (m.Part("bolt", mesh=_mesh(bolt, "bolt")),
             m.Part("nut", mesh=_mesh(nut, "nut")))
    return m.Assembly(parts, None, source=f"sp.threads (pitch {spec.pitch:g}, {hand}, "
                                          f"clearance {spec.clearance:g})")


def write_scene(assembly: m.Assembly, folder, *, notes: str | None = None) -> Path:
    """Write a mesh assembly as a scene folder: ``meshes/<part>.ply`` (binary, double precision)
    and ``scene.toml``; returns the manifest's path."""
    import trimesh
    from .io import atomic_write
    from .formats.meshdir import write_manifest
    folder = Path(folder)
    (folder / "meshes").mkdir(parents=True, exist_ok=True)
    entries = []
    for p in assembly.parts:
        if p.mesh is None:
            raise SceneError(f"part {p.name!r} is not a mesh part", path=str(folder))
        tm = trimesh.Trimesh(np.asarray(p.mesh.vertices), np.asarray(p.mesh.faces), process=False)
        data = tm.export(file_type="ply", encoding="binary")
        atomic_write(folder / "meshes" / f"{p.name}.ply", data)
        e = {"name": p.name, "mesh": f"meshes/{p.name}.ply"}
        if p.attributes:
            e["attributes"] = [str(a) for a in p.attributes]
        entries.append(e)
    return write_manifest(folder / "scene.toml", entries, units=assembly.units,
                          notes=notes or assembly.source)
