"""The short course (docs/notebooks/): every notebook runs top to bottom in a kernel
without an error output, and a board or a result as a cell's last line shows its
diagram or its table."""

from __future__ import annotations

import pytest

from tests.support import ROOT

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((ROOT / "docs" / "notebooks").glob("*.ipynb"))
#: What a tagged cell must show: its last line a board (the diagram) or a result (the table).
SHOWS = {"shows-diagram": "image/svg+xml", "shows-table": "text/html"}


def test_the_course_has_its_notebooks():
    names = [p.stem for p in NOTEBOOKS]
    assert len(names) >= 7
    for topic in ("first-patchboard", "scaling", "overload", "knobs", "system-function", "adjoint", "real-machine"):
        assert any(topic in n for n in names), topic


def _problems(nb) -> list[str]:
    out = []
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        for output in cell.outputs:
            if output.output_type == "error":
                out.append(f"cell {i}: {output.ename}: {output.evalue}")
            elif output.output_type == "stream" and output.name == "stderr" and "Traceback" in output.text:
                out.append(f"cell {i}: a traceback on stderr: {output.text[:300]}")
        for tag in cell.metadata.get("tags", []):
            if tag in SHOWS and not any(SHOWS[tag] in o.get("data", {}) for o in cell.outputs):
                out.append(f"cell {i} ({tag}): no {SHOWS[tag]} output")
    return out


@pytest.fixture(scope="module")
def kernel():
    """One kernel for the whole course (a kernel and the package start in some seconds: once, not per
    notebook); each notebook starts from an empty namespace (``%reset -f``)."""
    from jupyter_client.manager import KernelManager

    mp = pytest.MonkeyPatch()
    mp.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")  # the notebooks' own backend
    km = KernelManager(kernel_name="python3")
    km.start_kernel(cwd=str(NOTEBOOKS[0].parent) if NOTEBOOKS else None)
    try:
        yield km
    finally:
        km.shutdown_kernel(now=True)
        mp.undo()


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_the_notebook_runs_without_an_error_output(path, kernel):
    nb = nbformat.read(path, as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell("%reset -f"))
    client = nbclient.NotebookClient(nb, km=kernel, timeout=120, allow_errors=True)
    client.execute()
    assert not _problems(nb), "\n".join(_problems(nb))
