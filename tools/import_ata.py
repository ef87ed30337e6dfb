"""Write sp manifests for Assemble-Them-All two-part assemblies (``../shared/data/ata-rotational``).

    python tools/import_ata.py FOLDER [FOLDER ...] -o OUT_DIR

Each FOLDER holds ``0.obj``, ``1.obj`` and ``properties.json`` (poses ``[x, y, z, a, b, c]``:
``q1`` places ``0.obj``, ``q2_start`` places ``1.obj`` assembled; the angles are tr-rrt's
roll-pitch-yaw, ``R = Rx(c) Ry(b) Rz(a)``, written to the manifest as quaternions). For one FOLDER
the manifest is ``OUT_DIR/scene.toml``; for several, ``OUT_DIR/<folder name>/scene.toml``. The
manifests point at the data's OBJ files, which are not copied. Then, for example:

    sp plan OUT_DIR/scene.toml --planner straight,axis-path,ompl-se3 --time-limit 120

``sp plan FOLDER`` reads such a folder the same way without this step (the reading is shared:
:func:`sp.formats.meshdir.folder_parts`); a manifest is for editing the scene (attributes, a pose
changed by hand). See :func:`sp.formats.meshdir.import_ata`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("-o", "--out", required=True, type=Path)
    args = ap.parse_args(argv)
    from sp.errors import SpError
    from sp.formats.meshdir import import_ata
    try:
        for folder in args.folders:
            out = args.out if len(args.folders) == 1 else args.out / folder.name
            print(import_ata(folder, out))
    except SpError as e:
        print(f"import_ata: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
