"""The tables of a batch: ``summary.json`` and ``summary.csv`` (one row per scene), written
atomically by :func:`write_summary`.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Sequence

from .jobs import PlanOptions, SceneResult, Status

__all__ = ["write_summary", "SUMMARY_FORMAT", "SUMMARY_VERSION", "SUMMARY_COLUMNS"]

SUMMARY_FORMAT = "sp-batch-summary"
SUMMARY_VERSION = 1
SUMMARY_COLUMNS = ("scene", "name", "parts", "complete", "status", "reason", "seconds", "cpu_seconds",
                   "planners", "steps", "attempts", "resumed", "plan")


def write_summary(out_dir, results: Sequence[SceneResult], *, options: PlanOptions, backend: str,
                  workers: int, seconds: float, finished: bool) -> None:
    """``summary.json`` and ``summary.csv`` in ``out_dir``, each written atomically."""
    from .. import __version__
    from ..io import atomic_write
    out = Path(out_dir)
    rows = [r.row() for r in results]
    counts = {"scenes": len(results), "resumed": sum(r.resumed for r in results)}
    for s in Status:
        counts[s.value] = sum(r.status is s for r in results)
    doc = {"format": SUMMARY_FORMAT, "version": SUMMARY_VERSION, "sp": __version__,
           "options": options.to_json(), "backend": backend, "workers": workers,
           "seconds": round(seconds, 3), "finished": finished, "counts": counts, "scenes": rows}
    atomic_write(out / "summary.json", (json.dumps(doc, indent=1) + "\n").encode())
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=SUMMARY_COLUMNS, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({**r, "planners": " ".join(r["planners"]), "parts": "" if r["parts"] is None else r["parts"],
                    "cpu_seconds": "" if r["cpu_seconds"] is None else r["cpu_seconds"],
                    "plan": r["plan"] or "", "complete": str(r["complete"]).lower(),
                    "resumed": str(r["resumed"]).lower()})
    atomic_write(out / "summary.csv", buf.getvalue().encode())
