"""Execute notebooks and keep only the outputs that nbval checks.

``python tools/refresh_notebooks.py notebooks/*.ipynb`` runs each notebook (with
LETTERSIM_FAST=1, as CI does) and strips every output except those of cells marked
``# NBVAL_CHECK_OUTPUT``, which become the reference that CI compares against.
"""

from __future__ import annotations

import os
import sys

import nbformat
from nbclient import NotebookClient


def refresh(path: str) -> None:
    os.environ.setdefault("LETTERSIM_FAST", "1")
    nb = nbformat.read(path, as_version=4)
    NotebookClient(
        nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": os.path.dirname(path)}}
    ).execute()
    count = 0
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        count += 1
        # nbval skips a reference output whose cell has no execution count
        cell.execution_count = count if "NBVAL_CHECK_OUTPUT" in cell.source else None
        if "NBVAL_CHECK_OUTPUT" in cell.source:
            cell.outputs = [o for o in cell.outputs if o.get("output_type") == "stream"]
            for o in cell.outputs:
                o.pop("execution_count", None)
        else:
            cell.outputs = []
    nb.metadata.pop("widgets", None)  # no stored widget state: it goes stale and bloats the file
    nbformat.write(nb, path)
    print("refreshed", path)


if __name__ == "__main__":
    for p in sys.argv[1:]:
        refresh(p)
