"""Write the tool meshes of this folder (``*.obj``) from the dimensions below.

Run it from the repository root after changing a dimension (``python scenes/tools/make_tools.py``);
the ``.json`` files next to each mesh give the tool centre point and the settings that sp.robot uses,
and must agree with the numbers here. Every mesh is in metres, in the robot's flange frame (z out of
the flange face, the tool's own axis), and is the fixed part of the tool only: the gripper's two
fingers move, so sp.robot places them as boxes at the opening of each grasp (``gripper`` in the
json).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).resolve().parent
SECTIONS = 32


def cylinder(r: float, z0: float, z1: float) -> trimesh.Trimesh:
    c = trimesh.creation.cylinder(radius=r, height=z1 - z0, sections=SECTIONS)
    c.apply_translation([0, 0, 0.5 * (z0 + z1)])
    return c


def tube(r_in: float, r_out: float, z0: float, z1: float) -> trimesh.Trimesh:
    c = trimesh.creation.annulus(r_min=r_in, r_max=r_out, height=z1 - z0, sections=SECTIONS)
    c.apply_translation([0, 0, 0.5 * (z0 + z1)])
    return c


def box(sx: float, sy: float, z0: float, z1: float) -> trimesh.Trimesh:
    b = trimesh.creation.box(extents=[sx, sy, z1 - z0])
    b.apply_translation([0, 0, 0.5 * (z0 + z1)])
    return b


def write(name: str, pieces: list[trimesh.Trimesh]) -> None:
    m = trimesh.util.concatenate(pieces)
    v = np.round(m.vertices, 9) + 0.0
    lines = [f"# {name}: sp tool mesh (metres, flange frame, z out of the flange); "
             "made by make_tools.py"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in v]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in m.faces]
    (HERE / f"{name}.obj").write_text("\n".join(lines) + "\n")


def main() -> None:
    # parallel_gripper: ISO flange coupling, a 100 x 60 x 70 mm body; the fingers (10 mm thick,
    # 20 mm wide, 60 mm long below the body, tips at the TCP plane z = 0.145) are not in the mesh.
    write("parallel_gripper", [cylinder(0.0375, 0.0, 0.015), box(0.10, 0.06, 0.015, 0.085)])
    # socket_19mm: a nutrunner (r 30 mm, 140 mm) with a 40 mm extension and a 3/4 in (19 mm)
    # socket: solid to the cavity bottom (the TCP, z = 0.210), then a 5 mm deep cavity of radius
    # 9.9 mm in a tube of outer radius 14 mm.
    write("socket_19mm", [cylinder(0.030, 0.0, 0.140), cylinder(0.011, 0.140, 0.180),
                          cylinder(0.014, 0.180, 0.210), tube(0.0099, 0.014, 0.210, 0.215)])
    # socket_10mm: the same nutrunner with a 10 mm socket (cavity radius 5.9 mm, 3 mm deep).
    write("socket_10mm", [cylinder(0.030, 0.0, 0.140), cylinder(0.008, 0.140, 0.180),
                          cylinder(0.0085, 0.180, 0.200), tube(0.0059, 0.0085, 0.200, 0.203)])
    # suction_cup: a vacuum generator body (r 20 mm, 100 mm), a stem, and a 20 mm cup whose lip
    # is the TCP (z = 0.140).
    write("suction_cup", [cylinder(0.020, 0.0, 0.100), cylinder(0.006, 0.100, 0.130),
                          cylinder(0.010, 0.130, 0.140)])


if __name__ == "__main__":
    main()
