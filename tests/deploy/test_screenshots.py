"""`make screenshots` (scripts/screenshots.py): the README's four pictures come from the running app,
one per tab at 1280 x 800. Here the script runs as `make screenshots` does, into a temporary
folder; the files are checked to be written, of that size, and not blank (not compared)."""
import pathlib
import subprocess
import sys

import pytest
from PIL import Image

from tests.chromium import require_chromium

pytestmark = pytest.mark.browser
ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_script_writes_one_screenshot_per_tab(tmp_path):
    require_chromium("the screenshots script")
    out = subprocess.run([sys.executable, "scripts/screenshots.py", "--out", str(tmp_path)], cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    names = {"screenshot.png", "precast.png", "masonry.png", "irregular.png"}
    assert {p.name for p in tmp_path.glob("*.png")} == names
    for name in names:
        img = Image.open(tmp_path / name)
        assert img.size == (1280, 800), (name, img.size)
        # a drawn page, not a blank one: many colours (the canvas, the widgets, the text)
        assert len(img.convert("RGB").getcolors(maxcolors=1 << 20) or []) > 200, name
    assert out.stdout.count("wrote ") == 4


def test_the_readme_links_exactly_the_pictures_the_script_writes():
    from scripts.screenshots import SHOTS
    readme = (ROOT / "README.md").read_text()
    assert all(f"docs/{name}" in readme for _, name in SHOTS)
