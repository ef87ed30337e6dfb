"""The notebooks run top to bottom (nbclient, a kernel from this Python), from the repository root,
so that they cannot rot."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

import nbformat
import nbclient
import ipykernel  # noqa: F401 (a dependency: missing, it fails)

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"


def _planners() -> set[str]:
    from sp.query import available_planners
    return set(available_planners())


def _missing_for_02() -> list[str]:
    missing = [f"scenes/{s}" for s in ("l_slot.sp", "maze.sp") if not (ROOT / "scenes" / s).is_file()]
    if "axis-path" not in _planners():
        missing.append("the axis-path planner")
    return missing


def _missing_for_03() -> list[str]:
    return [] if importlib.util.find_spec("sp.robot") is not None else ["sp.robot"]


def _case(name: str, missing: list[str]):
    marks = []
    if missing:
        marks.append(pytest.mark.xfail(strict=False, reason=f"{name} needs {', '.join(missing)}, "
                                       "which is not in this tree yet"))
    return pytest.param(name, marks=marks, id=name)


CASES = [
    _case("01_blocks_model.ipynb", []),
    _case("02_curved_removals.ipynb", _missing_for_02()),
    _case("03_robot_reach.ipynb", _missing_for_03()),
]


def test_every_notebook_is_tested():
    assert sorted(p.name for p in NOTEBOOKS.glob("*.ipynb")) == sorted(c.values[0] for c in CASES)


@pytest.fixture(scope="module")
def kernel(tmp_path_factory) -> str:
    """A kernel spec that runs this interpreter (the venv's), whatever kernels Jupyter knows
    elsewhere on the machine."""
    import json
    d = tmp_path_factory.mktemp("jupyter")
    spec = d / "kernels" / "sp-test"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "sp (tests)", "language": "python",
        "env": {"MPLBACKEND": "Agg", "PYTHONHASHSEED": "0"}}))
    return str(d)


def _run(path: Path, jupyter_path: str, monkeypatch):
    monkeypatch.setenv("JUPYTER_PATH", jupyter_path)
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=180, kernel_name="sp-test", allow_errors=False,
                                     resources={"metadata": {"path": str(NOTEBOOKS)}})
    try:
        client.execute()
    except nbclient.exceptions.CellExecutionError as e:
        pytest.fail(f"{path.name}: a cell failed:\n{str(e)[-3000:]}")
    return nb


def _outputs(nb, mime: str) -> int:
    return sum(1 for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
               if mime in o.get("data", {}))


@pytest.mark.parametrize("name", CASES)
def test_notebook_runs(name, kernel, monkeypatch):
    nb = _run(NOTEBOOKS / name, kernel, monkeypatch)
    if name.startswith("01"):
        assert _outputs(nb, "image/png") >= 2, "the stills did not show"
        assert _outputs(nb, "application/vnd.plotly.v1+json") >= 1, "the plotly figure did not show"
        assert _outputs(nb, "text/html") >= 1, "the GIF did not show"


def test_notebooks_are_stored_without_outputs():
    """Outputs (plotly.js, images) would make the repository heavy and the diffs unreadable."""
    for path in NOTEBOOKS.glob("*.ipynb"):
        nb = nbformat.read(path, as_version=4)
        assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code"), path.name
