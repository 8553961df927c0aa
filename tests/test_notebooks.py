"""The notebooks run end to end (small settings) on this interpreter's kernel."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from nbconvert import HTMLExporter

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


@pytest.fixture
def kernel_name(tmp_path, monkeypatch) -> str:
    """Make a kernelspec that runs ipykernel with ``sys.executable`` (the venv's interpreter)."""
    name = "gripbench-test"
    spec_dir = tmp_path / "jupyter" / "kernels" / name
    spec_dir.mkdir(parents=True)
    spec = {"argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
            "display_name": "gripbench test", "language": "python"}
    (spec_dir / "kernel.json").write_text(json.dumps(spec))
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    monkeypatch.setenv("GRIPBENCH_QUICK", "1")
    monkeypatch.setenv("GRIPBENCH_NOTEBOOK_OUT", str(tmp_path / "out"))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("PYDEVD_DISABLE_FILE_VALIDATION", "1")  # as `make notebooks`
    return name


@pytest.mark.slow
@pytest.mark.parametrize("name", ["flask_reproduction.ipynb", "linearization_error.ipynb",
                                  "grasp_gradients.ipynb"])
def test_notebook_runs(name, kernel_name, tmp_path):
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    assert all(not cell.get("outputs") for cell in nb.cells if cell.cell_type == "code")
    client = NotebookClient(nb, timeout=300, kernel_name=kernel_name,
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    # no warning baked into the notebook (a progress widget's, a kernel's): no stderr output
    noise = [o.text for o in outputs if o.output_type == "stream" and o.name == "stderr"]
    assert not noise, noise
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert images
    assert list((tmp_path / "out").glob("*.png"))
    # the last cell writes the conclusions from the computed tables, as Markdown
    last = nb.cells[-1].outputs
    text = "".join(o.get("data", {}).get("text/markdown", "") for o in last)
    assert text.startswith("## Conclusions") and text.count("\n* ") >= 3, text
    assert not re.search(r"\bnan\b", text, re.IGNORECASE), text
    # what `make notebooks` writes: the executed notebook as HTML, outputs included
    html, _ = HTMLExporter().from_notebook_node(nb)
    assert "Conclusions" in html and "data:image/png;base64" in html


def test_notebooks_call_the_library():
    for path in NOTEBOOKS.glob("*.ipynb"):
        source = "\n".join(c.source for c in nbformat.read(path, as_version=4).cells)
        assert "import gripbench" in source
        assert "def " not in source.replace("def show(", "")  # no copied library code
    # the first notebook teaches the library on a grasp of one's own, not the report
    source = "\n".join(c.source for c in nbformat.read(
        NOTEBOOKS / "flask_reproduction.ipynb", as_version=4).cells)
    for call in ("gb.Grasp.from_arrays(", "gb.compile(", ".solve_many(", "load_grasp("):
        assert call in source, call
    assert "gripbench.report" not in source and ".solve(" not in source
