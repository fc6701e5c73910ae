"""Fewer bytes per visit (lib/serving.py): the app served as `make run` serves it sends its static
files gzipped to a browser that accepts gzip, byte for byte the file once decompressed, as they
are to one that does not; files requested with ``?v=`` (their content hash) are cached for a year,
the others revalidated; the page itself is compressed too. The install step writes the ``.gz``
beside each file, once."""
import gzip
import json
import os
import pathlib
import re
import urllib.request

import pytest

from lib import serving
from tests.browser.conftest import VoilaServer

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def served():
    server = VoilaServer(extra_args=["--VoilaConfiguration.preheat_kernel=False"])
    yield server
    server.stop()


def get(url, gzip_ok=True, headers=None):
    req = urllib.request.Request(url, headers={**({"Accept-Encoding": "gzip, deflate, br"} if gzip_ok else {}),
                                               **(headers or {})})
    try:
        with urllib.request.urlopen(req, timeout=120) as r:
            return r.status, {k.lower(): v for k, v in r.headers.items()}, r.read()
    except urllib.error.HTTPError as e:
        return e.code, {k.lower(): v for k, v in e.headers.items()}, e.read()


def labextension_chunk():
    """A real chunk of the widgets' labextension: (URL path with its ?v=, file on disk)."""
    from voila.utils import get_voila_labextensions_path
    for root in get_voila_labextensions_path():
        folder = pathlib.Path(root) / "@jupyter-widgets" / "jupyterlab-manager" / "static"
        for f in sorted(folder.glob("*.js")) if folder.is_dir() else []:
            m = re.fullmatch(r"\d+\.([0-9a-f]{8,})\.js", f.name)
            if m and f.stat().st_size > 20000:
                return f"voila/labextensions/@jupyter-widgets/jupyterlab-manager/static/{f.name}?v={m.group(1)}", f
    pytest.fail("no chunk of @jupyter-widgets/jupyterlab-manager found among the labextensions")


def voila_chunk() -> pathlib.Path:
    """The largest chunk of voila.js among the folders /voila/static/ serves (0.37 MB)."""
    from voila.paths import collect_static_paths
    chunks = [f for root in collect_static_paths(["voila", "nbconvert"], "archistat")
              for f in pathlib.Path(root).glob("*.voila.js")]
    assert chunks, "no voila.js chunks found"
    return max(chunks, key=lambda f: f.stat().st_size)


def test_voila_js_is_sent_gzipped_and_decompresses_to_the_file(served):
    chunk = voila_chunk()
    on_disk = chunk.read_bytes()
    url = served.url + "voila/static/" + chunk.name
    status, headers, body = get(url)
    assert status == 200
    assert headers.get("content-encoding") == "gzip"
    assert headers.get("vary", "").lower() == "accept-encoding"          # once
    assert headers["content-type"].startswith(("application/javascript", "text/javascript"))
    assert int(headers["content-length"]) == len(body) < len(on_disk) / 2.5   # JavaScript: about 3.5x
    assert gzip.decompress(body) == on_disk
    # a client that does not accept gzip gets the file itself
    status, headers, body = get(url, gzip_ok=False)
    assert status == 200 and "content-encoding" not in headers and body == on_disk


def test_versioned_labextension_files_are_cached_for_a_year_and_the_others_revalidated(served):
    path, on_disk = labextension_chunk()
    status, headers, body = get(served.url + path)
    assert status == 200 and headers.get("content-encoding") == "gzip"
    assert gzip.decompress(body) == on_disk.read_bytes()
    assert headers["cache-control"] == "public, max-age=31536000, immutable"
    # without ?v= the labextension keeps Jupyter's no-cache (revalidated, 304 when unchanged)
    status, headers, _ = get(served.url + path.split("?")[0])
    assert status == 200 and headers["cache-control"] == "no-cache"


def test_the_templates_css_is_gzipped_with_its_version(served):
    status, headers, body = get(served.url)           # the page (starts a kernel: no pool here)
    assert status == 200 and headers.get("content-encoding") == "gzip"
    page = gzip.decompress(body).decode()
    css = re.search(r'href="([^"]*static/index\.css\?v=[0-9a-f]+)"', page)
    assert css, "the page links no versioned index.css"
    status, headers, body = get(served.url + css.group(1).lstrip("/"))
    assert status == 200 and headers.get("content-encoding") == "gzip"
    assert headers["cache-control"] == "public, max-age=31536000, immutable"
    # archistat's base template is lab: its index.css, byte for byte
    from voila.static_file_handler import TemplateStaticFileHandler
    on_disk = pathlib.Path(TemplateStaticFileHandler.get_absolute_path(None, "lab/static/index.css")).read_bytes()
    assert gzip.decompress(body) == on_disk


def test_small_files_and_images_go_as_they_are(tmp_path):
    small = tmp_path / "a.js"
    small.write_text("x=1;\n")
    png = tmp_path / "b.png"
    png.write_bytes(b"\x89PNG" + bytes(5000))
    assert not serving.is_compressible(str(small)) and not serving.is_compressible(str(png))
    assert serving.compressed_file(str(small)) is None


def test_precompress_writes_each_gz_once_and_again_when_the_file_changes(tmp_path):
    js = tmp_path / "pkg" / "static" / "main.js"
    js.parent.mkdir(parents=True)
    js.write_text("function f(){return 1}\n" * 400)          # 9.2 kB of text
    (tmp_path / "pkg" / "static" / "tiny.css").write_text("a{}")
    n, size_in, size_out = serving.precompress([str(tmp_path)])
    assert (n, size_in) == (1, 9200) and 0 < size_out < 200
    assert gzip.decompress((tmp_path / "pkg" / "static" / "main.js.gz").read_bytes()) == js.read_bytes()
    assert serving.precompress([str(tmp_path)]) == (0, 0, 0)            # fresh: nothing to do
    assert serving.compressed_file(str(js)) == str(js) + ".gz"           # served from beside the file
    js.write_text("function g(){return 2}\n" * 400)
    os.utime(js, ns=(js.stat().st_mtime_ns + 10**9,) * 2)                # newer than its .gz
    assert serving.compressed_file(str(js)).startswith(str(serving.static_cache_dir()))
    assert serving.precompress([str(tmp_path)])[0] == 1
    assert gzip.decompress((tmp_path / "pkg" / "static" / "main.js.gz").read_bytes()) == js.read_bytes()


def test_precompress_command_refuses_a_missing_folder_in_one_line(capsys):
    assert serving.main(["precompress", "/no/such/folder"]) == 2
    assert capsys.readouterr().err.strip() == "error: no such folder: /no/such/folder"


def test_the_hub_users_servers_apply_the_same():
    text = (ROOT / "deploy" / "jupyterhub" / "jupyter_server_config.py").read_text()
    assert "serve_static_compressed()" in text and '"compress_response": True' in text
    assert "serve_static_compressed()" in (ROOT / "deploy" / "voila" / "voila.py").read_text()


def hinted_scripts(page_html: str) -> list[str]:
    """The URLs the page hints at its load event (share/jupyter/.../preload.html.j2), as served."""
    m = re.search(r"const roots = (\{.*?\});\s*for \(const \[root, file\] of (\[.*?\])\) \{", page_html, re.S)
    assert m, "the page hints no scripts at its load event"
    roots = json.loads(re.sub(r"(\w+):", r'"\1":', m.group(1), count=2))
    return [roots[r] + "/" + f for r, f in json.loads(m.group(2))]


def test_every_hinted_script_is_served(served):
    """The hints name files that exist: after an upgrade of Voila or a widget library, this fails
    until `python benchmarks/serving.py --write-preload` writes them again."""
    status, _, body = get(served.url, gzip_ok=False)
    assert status == 200
    hinted = hinted_scripts(body.decode())
    assert len(hinted) >= 10 and any("remoteEntry." in h for h in hinted)
    for url in hinted:
        status, _, _ = get(served.url + url.lstrip("/"))
        assert status == 200, url


@pytest.mark.browser
def test_a_first_visit_asks_for_no_script_after_load_that_is_not_hinted_and_fetches_each_once(served, hub_chromium,
                                                                                             playwright_session):
    """In Chromium: every script the page asks for after its load event was hinted (fetched as the
    event fired, not discovered one round after another), each hinted one was used by the page and
    fetched once (the hint matched the script element), all within 0.1 s of the load event."""
    from tests.browser.conftest import AppPage
    exe, args = hub_chromium                      # Debian's Chromium and its flags (tests/deploy/conftest.py)
    browser = playwright_session.chromium.launch(executable_path=exe, args=args)
    try:
        ctx = browser.new_context(viewport={"width": 1280, "height": 800})
        page = ctx.new_page()
        app = AppPage(page, served.url).open(timeout_s=180)
        hinted = hinted_scripts(page.content())
        seen = page.evaluate("""() => ({load: performance.getEntriesByType('navigation')[0].loadEventStart,
            scripts: performance.getEntriesByType('resource').filter(e => ['script', 'link'].includes(e.initiatorType))
              .map(e => { const u = new URL(e.name); return [u.pathname + u.search, e.startTime]; })})""")
        ctx.close()
    finally:
        browser.close()
    paths = [p for p, _ in seen["scripts"]]
    after_load = [p for p, start in seen["scripts"] if start >= seen["load"] and ("/voila/static/" in p or "/voila/labextensions/" in p)]
    assert after_load, "the page asked for no script after its load event"
    assert set(after_load) <= set(hinted), sorted(set(after_load) - set(hinted))
    assert all(paths.count(h) == 1 for h in hinted), [h for h in hinted if paths.count(h) != 1]
    # all in one burst as the load event fires (unhinted, the chunks of each extension waited for
    # its remoteEntry, and voila.js's later chunks for the kernel's answer: 0.4-1 s after load)
    late = [(round(start - seen["load"]), p) for p, start in seen["scripts"] if p in hinted and start > seen["load"] + 100]
    assert not late, late
    assert [r for r in app.requests if r.startswith("http") and not r.startswith(served.url)] == []
