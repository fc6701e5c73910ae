"""examples/explore.ipynb runs top to bottom on a local cluster and prints sensible tables."""
import pathlib
import re

import nbformat
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_notebook_executes():
    nb = nbformat.read(ROOT / "examples" / "explore.ipynb", as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(ROOT / "examples")}}
                   ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    text = "".join(o.get("text", "") for o in outputs)
    assert "2 workers" in text
    assert "8 of 8 designs computed on 2 workers" in text and "4 of 4 designs computed" in text
    t = {int(n): float(v) for n, v in re.findall(r"N = +(\d+) +t/R = ([\d.]+)", text)}
    assert sorted(t) == [6, 7, 8, 9, 10, 12, 16, 24]
    assert all(0.09 < v < 0.1075 for v in t.values()) and t[8] < t[16] < t[24] and t[7] < min(t[6], t[8])
    assert len(re.findall(r"λ = .* cuts = +\d+", text)) == 4
    assert sum("image/png" in o.get("data", {}) for o in outputs) == 2     # the two plots
    assert any("FloatProgressModel" in str(o.get("data", {})) or "application/vnd.jupyter.widget-view+json"
               in o.get("data", {}) for o in outputs)                        # the progress bars
    assert "Traceback" not in text
    for k, png in enumerate(o["data"]["image/png"] for o in outputs if "image/png" in o.get("data", {})):
        (ROOT / ".pytest_cache").mkdir(exist_ok=True)
        (ROOT / ".pytest_cache" / f"explore-plot-{k}.png").write_bytes(__import__("base64").b64decode(png))
