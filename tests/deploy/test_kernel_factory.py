"""lib/serving.KernelFactory: served kernels forked from a warm process (``fork_kernels``).

A forked kernel is a real kernel: it runs the app (four tools, no debugger), answers an
interrupt, and is gone after a shutdown; its parent is the factory, which has the app's modules
loaded already; kernels other than the lean python3 one start as before; and the factory and its
kernels stop when the server that started them stops.
"""
import os
import pathlib
import subprocess
import sys
import textwrap
import time

import psutil
import pytest
from jupyter_client.manager import KernelManager

from lib import serving
from lib.serving import LEAN_KERNEL, ServedKernelSpecManager

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture
def forked():
    km = KernelManager(kernel_name="python3", kernel_spec_manager=ServedKernelSpecManager(fork_kernels=True))
    km.start_kernel(cwd=str(ROOT))
    kc = km.client()
    kc.start_channels()
    kc.wait_for_ready(timeout=120)
    yield km, kc
    kc.stop_channels()
    if km.is_alive():
        km.shutdown_kernel(now=True)


def alive(pid: int) -> bool:
    """A process that exists and is not a zombie (a container's pid 1 may not reap at once)."""
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def run(kc, code, timeout=120):
    out = []
    reply = kc.execute_interactive(code, timeout=timeout, output_hook=lambda m: out.append(m["content"].get("text", ""))
                                   if m["msg_type"] == "stream" else None)
    return reply["content"], "".join(out)


def test_the_spec_names_the_fork_provisioner_only_when_asked():
    assert "kernel_provisioner" not in (ServedKernelSpecManager().get_kernel_spec("python3").metadata or {})
    spec = ServedKernelSpecManager(fork_kernels=True).get_kernel_spec("python3")
    assert spec.metadata["kernel_provisioner"] == {"provisioner_name": "archistat-fork"}
    assert spec.argv[1:3] == ["-c", LEAN_KERNEL]


def test_a_forked_kernel_runs_the_app_without_the_debugger_and_is_the_factorys_child(forked):
    km, kc = forked
    assert isinstance(km.provisioner, serving.ForkingProvisioner)
    assert isinstance(km.provisioner.process, serving.ForkedKernelProcess)
    kernel = psutil.Process(km.provisioner.pid)
    factory = serving.KernelFactory.instance().proc
    assert kernel.ppid() == factory.pid
    _, out = run(kc, "import sys\nprint('lib.widgets.app' in sys.modules)\n"
                     "from lib.widgets.app import App\napp = App()\n"
                     "print(len(app.tools), sys.modules.get('debugpy') is not None, os.getcwd())"
                     .replace("import sys", "import os, sys"))
    preloaded, answer = out.strip().split("\n")
    assert preloaded == "True"                              # imported once, in the factory
    assert answer == f"4 False {ROOT}"
    pid = km.provisioner.pid
    km.shutdown_kernel(now=False)
    deadline = time.monotonic() + 20
    while alive(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not alive(pid)


def ask_every_widget_state(kc, comm_id="control-1", timeout_s=30.0) -> dict:
    """What the page does when it connects (ipywidgets 8's manager): open the control comm and
    ask for every widget's state in one message; the kernel's ``update_states`` reply."""
    kc.shell_channel.send(kc.session.msg("comm_open", {"comm_id": comm_id, "target_name": "jupyter.widget.control",
                                                       "data": {}}, metadata={"version": "1.0.0"}))
    kc.shell_channel.send(kc.session.msg("comm_msg", {"comm_id": comm_id, "data": {"method": "request_states"}}))
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            msg = kc.get_iopub_msg(timeout=1)
        except Exception:     # queue.Empty: nothing yet
            continue
        if msg["msg_type"] == "comm_msg" and msg["content"]["data"].get("method") == "update_states":
            return msg["content"]["data"]["states"]
    raise AssertionError("the kernel sent no widget states")


APP_CELL = ("from lib.widgets.app import App, _PREBUILT\nimport comm, ipywidgets, os\n"
            "before = _PREBUILT\napp = App.ready()\n"
            "print(app is before, app.tabs.selected_index, len(app.tools), repr(app.status_text))\n"
            "print(app.widget.model_id in comm.get_comm_manager().comms, "
            "len(ipywidgets.widgets.widget._instances), os.getpid())\n")


def test_a_forked_kernel_shows_the_app_built_before_it_forked_and_the_page_gets_every_widget(forked):
    """The factory built the app once; App.ready() in a forked kernel returns that app (not a
    new one), its comms are this kernel's, and the page's one request for every widget's state
    (the opening messages were never sent) returns the state of each, the app's top box included
    with its three rows. A second App.ready() in the same kernel is a new app."""
    km, kc = forked
    _, out = run(kc, APP_CELL)
    first, second = out.strip().split("\n")
    same, tab, tools, status = first.split(" ", 3)
    assert (same, tab, tools) == ("True", "0", "4")
    assert status.startswith("'Showing the example ")
    registered, widgets, pid = second.split()
    assert registered == "True" and int(pid) == km.provisioner.pid
    _, out = run(kc, "print(app.widget.model_id, [c.model_id for c in app.widget.children])")
    top, children = out.strip().split(" ", 1)
    states = ask_every_widget_state(kc)
    assert len(states) == int(widgets)                      # every widget of the kernel, none missing
    assert states[top]["model_name"] == "VBoxModel"
    assert [c.replace("IPY_MODEL_", "") for c in states[top]["state"]["children"]] == eval(children)
    # and the kernel answers the page after that: the storage widget's ping, the message the
    # page sends every 2 s to know its kernel is there, gets its pong
    _, out = run(kc, "print(app.storage.model_id)")
    kc.shell_channel.send(kc.session.msg("comm_msg", {"comm_id": out.strip(),
                                                      "data": {"method": "custom", "content": {"type": "ping"}}}))
    assert wait_custom(kc, out.strip()) == {"type": "pong"}
    _, out = run(kc, "print(App.ready() is app)")
    assert out.strip() == "False"


def test_each_forked_page_is_its_own_session(forked):
    """The browser offers back an earlier visit's work by its storage session: every page's
    kernel has its own, though all are copies of one prebuilt app."""
    km, kc = forked
    km2 = KernelManager(kernel_name="python3", kernel_spec_manager=ServedKernelSpecManager(fork_kernels=True))
    km2.start_kernel(cwd=str(ROOT))
    kc2 = km2.client()
    kc2.start_channels()
    try:
        kc2.wait_for_ready(timeout=120)
        cell = ("from lib.widgets import app as m\nbuilt = m._PREBUILT\na = m.App.ready()\n"
                "print(a is built, a.storage.session, built is not None and m._PREBUILT is None)")
        one, two = run(kc, cell)[1].split(), run(kc2, cell)[1].split()
        assert one[0] == two[0] == "True" and one[2] == two[2] == "True"
        assert one[1] != two[1] and len(one[1]) == 32
    finally:
        kc2.stop_channels()
        km2.shutdown_kernel(now=True)


def wait_custom(kc, comm_id, timeout_s=20.0):
    """The next custom message a widget sends the page (None if none comes)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            msg = kc.get_iopub_msg(timeout=1)
        except Exception:     # queue.Empty: nothing yet
            continue
        data = msg["content"].get("data") or {}
        if msg["msg_type"] == "comm_msg" and msg["content"].get("comm_id") == comm_id and data.get("method") == "custom":
            return data["content"]
    return None


def test_two_forked_kernels_have_their_own_app(forked):
    """An edit in one page's kernel is not in another's: each fork has its own copy of the app."""
    km, kc = forked
    km2 = KernelManager(kernel_name="python3", kernel_spec_manager=ServedKernelSpecManager(fork_kernels=True))
    km2.start_kernel(cwd=str(ROOT))
    kc2 = km2.client()
    kc2.start_channels()
    try:
        kc2.wait_for_ready(timeout=120)
        run(kc, "from lib.widgets.app import App\napp = App.ready()\napp.status('edited in the first page')")
        _, out = run(kc2, "from lib.widgets.app import App\napp = App.ready()\nprint(app.status_text)")
        assert out.strip().startswith("Showing the example ")
        _, out = run(kc, "print(app.status_text)")
        assert out.strip() == "edited in the first page"
    finally:
        kc2.stop_channels()
        km2.shutdown_kernel(now=True)


def test_app_ready_outside_a_forked_kernel_is_a_new_app():
    """In a plain process (a script, a test, a kernel started the usual way) there is no app
    built ahead: App.ready() builds one."""
    from lib.widgets import app as app_module
    assert app_module._PREBUILT is None
    a = app_module.App.ready()
    assert isinstance(a, app_module.App) and a.tabs.selected_index == 0 and a is not app_module.App.ready()


def test_a_changed_file_makes_the_next_kernel_come_from_a_new_factory_and_the_old_one_waits_for_its_kernels(tmp_path):
    """A file saved under the watched folders after the factory started: the next kernel comes
    from a new factory, which loaded the code as it is now; the old one forks no more and ends
    once its last kernel has ended (it is not killed under a page that is open)."""
    watched = tmp_path / "lib"
    watched.mkdir()
    (watched / "mod.py").write_text("x = 1\n")
    env = dict(os.environ, ARCHISTAT_KERNEL_PRELOAD="")     # imports only: this test is about the process
    old_env = dict(os.environ)
    os.environ.update(env)
    serving.KernelFactory._instance = None
    try:
        first = serving.KernelFactory.instance(watched=[str(watched)])
        assert serving.KernelFactory.instance(watched=[str(watched)]) is first   # nothing changed: the same
        cf = str(tmp_path / "k.json")
        from jupyter_client.connect import write_connection_file
        write_connection_file(cf, ip="127.0.0.1")
        kernel = first.fork([sys.executable, "-c", LEAN_KERNEL, "-f", cf], env, str(ROOT))
        time.sleep(0.05)
        (watched / "mod.py").write_text("x = 2\n")
        second = serving.KernelFactory.instance(watched=[str(watched)])
        assert second is not first and second.proc.pid != first.proc.pid
        time.sleep(2.0)
        assert alive(first.proc.pid) and alive(kernel)          # retired, not killed: its kernel runs
        assert first.proc.poll() is None
        os.kill(kernel, 15)
        deadline = time.monotonic() + 30
        while first.proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        assert first.proc.poll() is not None                     # its last kernel ended: so did it
        assert second.proc.poll() is None
    finally:
        os.environ.clear()
        os.environ.update(old_env)
        inst = serving.KernelFactory._instance
        serving.KernelFactory._instance = None
        if inst is not None and inst.proc.poll() is None:
            inst.proc.terminate()


def test_a_forked_kernel_answers_an_interrupt(forked):
    km, kc = forked
    msg_id = kc.execute("import time\ntime.sleep(60)")
    time.sleep(1.0)
    t0 = time.monotonic()
    km.interrupt_kernel()
    reply = kc.get_shell_msg(timeout=30)
    while reply["parent_header"].get("msg_id") != msg_id:
        reply = kc.get_shell_msg(timeout=30)
    assert reply["content"]["status"] == "error" and reply["content"]["ename"] == "KeyboardInterrupt"
    assert time.monotonic() - t0 < 20


def test_only_the_lean_python3_kernel_is_forked():
    lean = [sys.executable, "-c", LEAN_KERNEL, "-f", "/tmp/k.json"]
    assert serving._forkable(lean)
    assert not serving._forkable([sys.executable, "-m", "ipykernel_launcher", "-f", "/tmp/k.json"])
    assert not serving._forkable(["/other/python", "-c", LEAN_KERNEL, "-f", "/tmp/k.json"])
    assert not serving._forkable(lean + ["--debug"])


def test_the_factory_and_its_kernels_stop_with_their_server(tmp_path):
    """A stand-in server: starts the factory, forks a kernel, prints both pids, and exits."""
    script = tmp_path / "server.py"
    script.write_text(textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(ROOT)!r})
        from jupyter_client.connect import write_connection_file
        from lib.serving import KernelFactory, LEAN_KERNEL
        cf, _ = write_connection_file({str(tmp_path / 'k.json')!r}, ip="127.0.0.1")
        f = KernelFactory.instance()
        pid = f.fork([sys.executable, "-c", LEAN_KERNEL, "-f", cf], dict(__import__("os").environ), {str(ROOT)!r})
        time.sleep(2.0)
        print(f.proc.pid, pid, flush=True)
    """))
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=180,
                         env=dict(os.environ, ARCHISTAT_KERNEL_PRELOAD=""))
    assert out.returncode == 0, out.stderr[-2000:]
    factory_pid, kernel_pid = map(int, out.stdout.split())
    deadline = time.monotonic() + 20
    while (alive(factory_pid) or alive(kernel_pid)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not alive(factory_pid) and not alive(kernel_pid)


@pytest.mark.browser
def test_the_app_served_by_forked_kernels_draws_and_a_closed_page_frees_its_kernel(playwright_session):
    """`make run FORK=1`: Voila with a pool, its kernels forked; Chromium draws the plan, and
    closing the page frees that kernel (Voila's shutdown beacon, voila.json's XSRF setting)."""
    from tests.browser.conftest import AppPage, VoilaServer
    from tests.chromium import CHROMIUM_ARGS, require_chromium

    exe = require_chromium("the forked kernels' browser test")
    server = VoilaServer(extra_args=["--ServedKernelSpecManager.fork_kernels=True",
                                     "--VoilaConfiguration.default_pool_size=1"])
    browser = playwright_session.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
    try:
        def forked_kernels():
            out = set()
            for c in psutil.Process(server.proc.pid).children(recursive=True):
                try:
                    if "_factory_main" in " ".join(c.cmdline()) and c.ppid() != server.proc.pid and alive(c.pid):
                        out.add(c.pid)
                except psutil.Error:
                    pass
            return out

        deadline = time.monotonic() + 120
        while not forked_kernels() and time.monotonic() < deadline:     # the pool's kernel
            time.sleep(0.3)
        pooled = forked_kernels()
        assert pooled, "no kernel was forked for the pool"
        ctx = browser.new_context(viewport={"width": 1280, "height": 800})
        page = ctx.new_page()
        AppPage(page, server.url).open(120)
        assert page.locator("text=Traceback").count() == 0
        page.close(run_before_unload=True)
        deadline = time.monotonic() + 30
        while any(alive(k) for k in pooled) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not any(alive(k) for k in pooled), "the closed page's kernel is still running"
        ctx.close()
    finally:
        browser.close()
        server.stop()
