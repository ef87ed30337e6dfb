"""Reading and tessellating a 1000-part STEP assembly (issue 18): time and peak memory.

    python benchmarks/cad.py [--n 1000] [--accuracy 1e-3] [--out benchmarks/results] [--step F --reuse]

The assembly is ``sp.generators.bolted_grid(n)`` (a base plate with one blind hole per cell,
blocks, stacked blocks, bolts: planes and cylinders, shanks in holes of the same radius) written
as STEP by sp's writer (:func:`sp.formats.occ.write_step`: exact B-rep, one product per part).
Then, each in a fresh process so that its peak memory (``ru_maxrss``) is its own:

- ``read``: ``sp.formats.load(step)`` as the CLI does it (OpenCASCADE in a forked child; the peak
  memory is the larger of the process's and the child's);
- ``read_inprocess``: the same with ``SP_OCC_INPROCESS=1`` (no child), with the split of the time
  into OpenCASCADE's reading + transfer and sp's tessellation.

Wall seconds depend on the load of the machine, CPU seconds much less: both are reported. Target
(issue 18): under 60 s and 4 GiB. Results: ``cad.json`` and ``cad.md`` in ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

_MEASURE = r"""
import json, os, resource, sys, time
sys.path.insert(0, {repo!r})
w0, c0 = time.perf_counter(), time.process_time()
import sp.formats
from sp.formats import occ
asm = sp.formats.load({path!r}, mesh_accuracy={acc!r})
w1, c1 = time.perf_counter(), time.process_time()
tri = sum(len(p.mesh.faces) for p in asm.parts)
ok = sum(1 for p in asm.parts if p.mesh is not None and p.mesh.closed)
from sp.mesh import mesh_volume
worst = 0.0
flagged = 0
for p in asm.parts:
    v, bound = p.attribute("brep_volume").args
    d = abs(float(p.mesh and mesh_volume(p)) - v)
    worst = max(worst, d / v)
    flagged += d > bound
self_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
ch = resource.getrusage(resource.RUSAGE_CHILDREN)
child_kib = ch.ru_maxrss
child_cpu = ch.ru_utime + ch.ru_stime
print(json.dumps(dict(parts=len(asm.parts), triangles=tri, closed=ok, units=asm.units,
                      wall_s=w1 - w0, cpu_s=c1 - c0 + child_cpu, child_cpu_s=child_cpu,
                      peak_mib=max(self_kib, child_kib) / 1024.0, self_peak_mib=self_kib / 1024.0,
                      child_peak_mib=child_kib / 1024.0, worst_rel_volume_error=worst,
                      flagged=flagged)))
"""


def _run(code: str, env: dict, timeout: float) -> dict:
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=timeout, cwd=REPO)
    if r.returncode != 0:
        raise SystemExit(f"measurement failed:\n{r.stderr[-3000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--accuracy", type=float, default=None, help="mesh accuracy (default: sp's)")
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results")
    ap.add_argument("--step", type=Path, default=None, help="the STEP file (default: in /tmp)")
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--reuse", action="store_true", help="reuse --step when it exists (no writing)")
    a = ap.parse_args(argv)
    sys.path.insert(0, str(REPO))
    from sp import generators
    from sp.formats import occ, save

    step = a.step or Path(f"/tmp/sp_bolted_grid_{a.n}.step")
    prev = a.out / "cad.json"
    if a.reuse and step.is_file() and prev.is_file():
        gen = dict(json.loads(prev.read_text())["generate_and_write_step"], reused=str(step))
    else:
        w0, c0 = time.perf_counter(), time.process_time()
        asm = generators.bolted_grid(a.n)
        save(asm, step)
        gen = {"wall_s": time.perf_counter() - w0, "cpu_s": time.process_time() - c0,
               "bytes": step.stat().st_size, "parts": len(asm.parts)}
    print(f"wrote {step} ({gen['bytes'] / 2**20:.1f} MiB, {gen['parts']} parts) in {gen['wall_s']:.1f} s",
          file=sys.stderr)
    env = dict(os.environ)
    code = _MEASURE.format(repo=str(REPO), path=str(step), acc=a.accuracy)
    read = _run(code, env, a.timeout)
    print(f"read: {read['wall_s']:.1f} s wall, {read['peak_mib']:.0f} MiB peak", file=sys.stderr)
    env_in = dict(env, SP_OCC_INPROCESS="1")
    read_in = _run(code, env_in, a.timeout)
    print(f"read in process: {read_in['wall_s']:.1f} s wall, {read_in['peak_mib']:.0f} MiB", file=sys.stderr)
    acc = a.accuracy if a.accuracy is not None else occ.DEFAULT_ACCURACY
    doc = {
        "benchmark": "cad", "n": a.n, "mesh_accuracy": acc, "angular_deflection": occ.ANGULAR_DEFLECTION,
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                    "load_1min": os.getloadavg()[0]},
        "generate_and_write_step": gen, "read": read, "read_inprocess": read_in,
        "target": {"wall_s": 60, "peak_mib": 4096},
        "meets_target": bool(read["wall_s"] < 60 and read["peak_mib"] < 4096),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    }
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "cad.json").write_text(json.dumps(doc, indent=2) + "\n")
    md = [
        "# Reading and tessellating a STEP assembly (benchmarks/cad.py)", "",
        f"`sp.generators.bolted_grid({a.n})` written as STEP by sp's writer "
        f"({gen['bytes'] / 2**20:.1f} MiB, exact B-rep, one product per part; writing took "
        f"{gen['wall_s']:.1f} s), then read back by `sp.formats.load` (XCAF reader, "
        f"tessellation at mesh accuracy {acc:g} of each part's size and {occ.ANGULAR_DEFLECTION} rad, "
        "each part checked as a closed mesh). Each measurement in a fresh process; "
        f"{doc['machine']['cpus']} CPUs, load {doc['machine']['load_1min']:.1f} at the start "
        "(the machine is shared: wall seconds are inflated by the load, CPU seconds less).", "",
        "| run | parts | triangles | wall s | CPU s | peak MiB | worst volume error | flagged |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, r in (("read (OpenCASCADE in a child, as the CLI)", read), ("read in process", read_in)):
        md.append(f"| {name} | {r['parts']} | {r['triangles']} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | "
                  f"{r['peak_mib']:.0f} | {r['worst_rel_volume_error']:.2e} | {r['flagged']} |")
    md += ["", f"Target: under 60 s and 4 GiB: {'met' if doc['meets_target'] else 'NOT met'} "
           f"({read['wall_s']:.1f} s wall, {read['cpu_s']:.1f} s CPU, {read['peak_mib']:.0f} MiB). CPU "
           "seconds include the child's. Wall seconds are the target's measure; on a machine whose "
           "load is above its CPU count they overstate what the reading costs, and the CPU seconds "
           "say what it costs on an idle machine of the same speed.", ""]
    (a.out / "cad.md").write_text("\n".join(md))
    print(json.dumps(doc, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
