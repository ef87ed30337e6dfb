"""Throughput of ``sp batch``: 1 worker against 2 on the same scenes, in one run.

    python benchmarks/batch.py [--scenes 20] [--repeat 2] [--ray] [--out benchmarks/results]

The scenes are ``sp.generators.bolted_assembly(seed)`` for seeds 0..N-1, written as ``.sp`` files
in a temporary folder. Each configuration plans every scene (``force``: nothing is resumed) through
:func:`sp.batch.run_batch`, the same machinery as ``sp batch``; the configurations alternate
(1, 2, 1, 2, ...) so that a change in the machine's load hits both, and the best of ``repeat``
runs counts. The forkserver is started before the first timed run. Writes ``batch.json`` (every
run, every scene's seconds) and ``batch.md`` (the table) to ``--out``.

The ratio is (1 worker's wall seconds) / (2 workers' wall seconds); on a 2-core machine that
nobody else uses it approaches 2. "cores used" (the scenes' CPU seconds over the wall seconds)
shows how much of the machine the batch got, which on a shared machine is what limits the ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

from sp import batch
from sp.batch.pool import cores
from sp.formats import kr
from sp.generators import bolted_assembly


def _scenes(folder: Path, n: int) -> list[batch.Scene]:
    for seed in range(n):
        (folder / f"bolted_{seed:02d}.sp").write_text(kr.dumps(bolted_assembly(seed)))
    return batch.expand_scenes([str(folder)])


def _run(scenes, out: Path, *, workers: int, ray: bool = False) -> dict:
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    rep = batch.run_batch(scenes, out, workers=workers, ray=ray, force=True)
    wall = time.perf_counter() - t0
    if not rep.complete:
        bad = [(r.scene, r.status.value, r.reason) for r in rep.results if not r.complete]
        raise SystemExit(f"not every scene planned: {bad}")
    return {"backend": rep.backend, "workers": workers, "wall_s": round(wall, 3),
            "scenes_per_s": round(len(scenes) / wall, 3),
            "sum_scene_s": round(sum(r.seconds for r in rep.results), 3),
            "sum_scene_cpu_s": round(sum(r.cpu_seconds or 0.0 for r in rep.results), 3),
            "cores_used": round(sum(r.cpu_seconds or 0.0 for r in rep.results) / wall, 2),
            "load_before": round(load0, 2), "load_after": round(os.getloadavg()[0], 2),
            "scenes": {r.name: round(r.seconds, 3) for r in rep.results}}


def _autogroup() -> bool:
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip() == "1"
    except OSError:
        return False


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--ray", action="store_true", help="also 2 workers as Ray tasks on a local Ray")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results"))
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    runs: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="sp-bench-batch-") as tmp:
        folder = Path(tmp, "scenes")
        folder.mkdir()
        scenes = _scenes(folder, a.scenes)
        batch.warm_up()
        for k in range(a.repeat):
            for w in (1, 2):
                r = _run(scenes, Path(tmp, f"out-{w}-{k}"), workers=w)
                runs.append(r)
                print(f"{r['backend']} {w} worker(s): {r['wall_s']:.2f} s "
                      f"(load {r['load_before']:.1f} -> {r['load_after']:.1f})", file=sys.stderr)
        if a.ray:
            r = _run(scenes, Path(tmp, "out-ray"), workers=2, ray=True)
            runs.append(r)
            print(f"ray 2 tasks: {r['wall_s']:.2f} s (with Ray's start)", file=sys.stderr)
    best = {w: min(r["wall_s"] for r in runs if r["backend"] == "local" and r["workers"] == w) for w in (1, 2)}
    ratio = best[1] / best[2]
    command = "python benchmarks/batch.py " + " ".join(sys.argv[1:] if argv is None else argv)
    doc = {"benchmark": "sp batch throughput", "command": command.strip(), "scenes": a.scenes,
           "generator": "sp.generators.bolted_assembly(seed), seeds 0..N-1",
           "machine": {"cores": cores(), "python": platform.python_version(),
                       "platform": platform.platform(), "sched_autogroup": _autogroup()},
           "best_wall_s": {"1": best[1], "2": best[2]}, "ratio_2_over_1": round(ratio, 3),
           "runs": runs}
    (out / "batch.json").write_text(json.dumps(doc, indent=1) + "\n")
    lines = [f"# sp batch throughput: {a.scenes} scenes (bolted_assembly seeds 0..{a.scenes - 1}), "
             f"{cores()} cores", "", f"`{command.strip()}`, {time.strftime('%Y-%m-%d %H:%M')}", "",
             "| backend | workers | wall s | scenes/s | sum of scene wall s | sum of scene CPU s | cores used "
             "| load before -> after |",
             "|---|---|---|---|---|---|---|---|"]
    for r in runs:
        lines.append(f"| {r['backend']} | {r['workers']} | {r['wall_s']:.2f} | {r['scenes_per_s']:.2f} | "
                     f"{r['sum_scene_s']:.2f} | {r['sum_scene_cpu_s']:.2f} | {r['cores_used']:.2f} | "
                     f"{r['load_before']:.1f} -> {r['load_after']:.1f} |")
    lines += ["", f"ratio (best 1-worker wall / best 2-worker wall): **{ratio:.2f}x**", "",
              "cores used = the scenes' CPU seconds / wall seconds: what the batch got of the machine "
              "(other processes on a shared machine take the rest; the load average says how many "
              "were running).", ""]
    if _autogroup() and max(r["load_before"] for r in runs) > 1.0:
        lines += ["The kernel shares the CPU among sessions (kernel.sched_autogroup_enabled = 1): while "
                  "another session keeps the cores busy, this one gets its share whatever the number "
                  "of workers, so the ratio says little; run it on an otherwise idle machine.", ""]
    (out / "batch.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
