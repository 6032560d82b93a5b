"""examples/notebooks/fig7.ipynb executes from top to bottom without error (nbclient),
and shows what it says it shows: the figures, the comparison table, the sweep."""

import nbformat
from nbclient import NotebookClient


def test_the_fig7_notebook_executes(root):
    path = root / "examples" / "notebooks" / "fig7.ipynb"
    nb = nbformat.read(path, as_version=4)
    NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    # Fig. 7, the peak-to-peak comparison, the sweep's figure.
    assert len(images) == 3, [o.get("data", {}).keys() for o in outputs]
    html = "".join(o.get("data", {}).get("text/html", "") for o in outputs)
    assert "paper" in html and "hopper.hitch_draft_max" in html
