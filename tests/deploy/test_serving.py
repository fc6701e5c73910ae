"""lib/serving: what the server does to spend less CPU per page (a class arriving at once).

Served kernels start without the debugger and still run the app; every page's template
environment shares one bytecode cache, so a template is compiled once per server, and a changed
template again. Both are read by Voila from deploy/voila/voila.py (``make run``) and by the hub
users' server from jupyter_server_config.py.
"""
import json
import os
import pathlib
import subprocess
import sys

import nbformat
import pytest
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import KernelManager

from lib.serving import LEAN_KERNEL, ServedKernelSpecManager, lean_argv, share_compiled_templates

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_lean_argv_replaces_only_the_ipykernel_launcher():
    argv = ["/venv/bin/python", "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    assert lean_argv(argv) == ["/venv/bin/python", "-c", LEAN_KERNEL, "-f", "{connection_file}"]
    other = ["/usr/bin/R", "--slave", "-e", "IRkernel::main()", "--args", "{connection_file}"]
    assert lean_argv(other) == other
    assert lean_argv(["python", "-m", "other_launcher", "-f", "x"]) == ["python", "-m", "other_launcher", "-f", "x"]


def kernel_answers(spec_manager, code):
    """(kernel_info's supported_features, stdout of ``code``) from a kernel of the python3 spec."""
    km = KernelManager(kernel_name="python3", kernel_spec_manager=spec_manager)
    km.start_kernel(cwd=str(ROOT), env=dict(os.environ, PYTHONPATH=str(ROOT)))
    kc = km.client()
    try:
        kc.start_channels()
        kc.wait_for_ready(timeout=60)
        kc.kernel_info()
        info = kc.get_shell_msg(timeout=30)
        while info["msg_type"] != "kernel_info_reply":
            info = kc.get_shell_msg(timeout=30)
        out = []
        kc.execute_interactive(code, timeout=60, output_hook=lambda m: out.append(m["content"].get("text", ""))
                               if m["msg_type"] == "stream" else None)
        return info["content"].get("supported_features", []), "".join(out)
    finally:
        kc.stop_channels()
        km.shutdown_kernel(now=True)


def test_a_served_kernel_runs_the_app_without_the_debugger():
    code = ("import sys\ntry:\n    import debugpy\n    print('debugpy loaded')\nexcept ImportError:\n"
            "    print('no debugpy')\nfrom lib.widgets.app import App\napp = App()\n"
            "print(len(app.tools), 'debugpy' in sys.modules and sys.modules['debugpy'] is not None)")
    features, out = kernel_answers(ServedKernelSpecManager(), code)
    assert "debugger" not in features
    assert out.split("\n")[:2] == ["no debugpy", "4 False"]
    # the kernel of a notebook opened in JupyterLab keeps its debugger
    features, out = kernel_answers(KernelSpecManager(), "import debugpy; print('debugpy loaded')")
    assert "debugger" in features and out.strip() == "debugpy loaded"


def test_templates_are_compiled_once_per_server_and_again_when_changed(tmp_path):
    from nbconvert import HTMLExporter

    cache = share_compiled_templates()
    assert share_compiled_templates() is cache          # idempotent
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1 + 1")])
    first, _ = HTMLExporter().from_notebook_node(nb)
    compiled = cache.compiled
    assert compiled > 0
    exporter = HTMLExporter()                           # a new exporter, as Voila makes for every page
    again, _ = exporter.from_notebook_node(nb)
    assert exporter.environment.bytecode_cache is cache
    assert cache.compiled == compiled and again == first
    # a template whose source changed is compiled again, never served from the old code
    folder = tmp_path / "t"
    folder.mkdir()
    (folder / "conf.json").write_text(json.dumps({"base_template": "lab"}))
    (folder / "index.html.j2").write_text("{%- extends 'lab/index.html.j2' -%}{% block body_header %}marker-one-7f3a{% endblock %}")
    one, _ = HTMLExporter(extra_template_basedirs=[str(tmp_path)], template_name="t").from_notebook_node(nb)
    compiled = cache.compiled
    (folder / "index.html.j2").write_text("{%- extends 'lab/index.html.j2' -%}{% block body_header %}marker-two-7f3a{% endblock %}")
    two, _ = HTMLExporter(extra_template_basedirs=[str(tmp_path)], template_name="t").from_notebook_node(nb)
    assert "marker-one-7f3a" in one and "marker-two-7f3a" in two and "marker-one-7f3a" not in two
    assert cache.compiled == compiled + 1                # that template alone, its bases are kept


def test_voila_and_the_hub_s_server_read_the_serving_settings():
    """deploy/voila/voila.py (make run) and the hub users' jupyter_server_config.py both apply them,
    and `make run` points Voila at the first (test_pool sees its kernels start without the debugger)."""
    makefile = (ROOT / "Makefile").read_text()
    assert "export JUPYTER_CONFIG_PATH := $(CURDIR)/deploy/voila" in makefile
    assert not (ROOT / "voila.py").exists()       # it would shadow the voila package on sys.path
    code = ("from traitlets.config.loader import PyFileConfigLoader as L; import sys\n"
            "v = L('voila.py', path=sys.argv[1]).load_config()\n"
            "h = L('jupyter_server_config.py', path=sys.argv[2]).load_config()\n"
            "import nbconvert.exporters.templateexporter as te\n"
            "print(v.VoilaConfiguration.kernel_spec_manager_class.__name__, "
            "h.ServerApp.kernel_spec_manager_class, te.TemplateExporter._create_environment.__module__)")
    out = subprocess.run([sys.executable, "-c", code, str(ROOT / "deploy" / "voila"),
                          str(ROOT / "deploy" / "jupyterhub")],
                         cwd=ROOT, capture_output=True, text=True, timeout=60,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["ServedKernelSpecManager", "lib.serving.ServedKernelSpecManager", "lib.serving"]


def test_the_preload_hints_keep_the_page_s_order_and_its_base_url():
    """preload_snippet: the late scripts of a first visit in the order the page asked for them,
    their URLs built from the page's config (a hub user's base URL applies), nothing else."""
    import jinja2
    from lib.serving import preload_snippet
    late = ["/voila/labextensions/ipycanvas/static/remoteEntry.b3a3.js",
            "/voila/labextensions/ipycanvas/static/819.e292.js?v=e292",
            "/api/kernels/abc?1797",                              # not a static file: left out
            "/voila/static/4371.voila.js"]
    page_config = {"fullStaticUrl": "/user/ann/voila/static", "fullLabextensionsUrl": "/user/ann/voila/labextensions"}
    html = jinja2.Environment().from_string(preload_snippet(late)).render(page_config=page_config)
    entries = json.loads(html.split("for (const [root, file] of ")[1].split(") {")[0])
    roots = json.loads(html.split("const roots = ")[1].split(";")[0]
                       .replace("fullStaticUrl:", '"fullStaticUrl":').replace("fullLabextensionsUrl:", '"fullLabextensionsUrl":'))
    assert [roots[r] + "/" + f for r, f in entries] == [
        "/user/ann/voila/labextensions/ipycanvas/static/remoteEntry.b3a3.js",
        "/user/ann/voila/labextensions/ipycanvas/static/819.e292.js?v=e292",
        "/user/ann/voila/static/4371.voila.js"]
    # hinted at the load event, never in the head (head hints delayed the load Voila waits for)
    assert "window.addEventListener('load'" in html and "<link" not in html
