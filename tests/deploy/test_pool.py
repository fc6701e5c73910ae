"""`make run POOL=N`: Voila keeps N preheated kernels, a visitor takes one, the pool refills."""
import os
import pathlib
import signal
import socket
import subprocess
import time
import urllib.request

import psutil

ROOT = pathlib.Path(__file__).resolve().parents[2]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def kernels(proc):
    """The server's kernels: started as processes of their own (their command line names
    ipykernel) or forked by the kernel factory (``make run``'s default: they carry the factory's
    command line, and their parent is the factory)."""
    out = []
    try:
        for c in psutil.Process(proc.pid).children(recursive=True):
            try:
                cmd = " ".join(c.cmdline())
                forked = "_factory_main" in cmd and "_factory_main" in " ".join(psutil.Process(c.ppid()).cmdline())
                if "ipykernel" in cmd or forked:
                    out.append(c.pid)
            except psutil.Error:
                pass
    except psutil.NoSuchProcess:
        pass
    return out


def wait_kernels(proc, n, timeout_s=120):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if len(kernels(proc)) >= n:
            return kernels(proc)
        assert proc.poll() is None, "make run exited"
        time.sleep(0.2)
    raise AssertionError(f"{len(kernels(proc))} kernels after {timeout_s} s, expected {n}")


def test_make_run_passes_pool_to_voila():
    def dry(*args):
        return subprocess.run(["make", "-n", "run", *args], cwd=ROOT, capture_output=True, text=True, timeout=30).stdout
    assert "--VoilaConfiguration.default_pool_size=7" in dry("POOL=7")
    assert "--VoilaConfiguration.preheat_kernel=False" in dry("POOL=0")
    assert "--VoilaConfiguration.default_pool_size=4" in dry()      # the default for 2 cores


def test_make_run_forks_kernels_unless_fork_0():
    def dry(*args):
        return subprocess.run(["make", "-n", "run", *args], cwd=ROOT, capture_output=True, text=True, timeout=30).stdout
    assert "--ServedKernelSpecManager.fork_kernels=True" in dry()
    assert "--ServedKernelSpecManager.fork_kernels=False" in dry("FORK=0")


def test_pool_is_preheated_taken_and_refilled(tmp_path):
    port = free_port()
    log = open(tmp_path / "voila.log", "w")
    proc = subprocess.Popen(["make", "--no-print-directory", "run", "POOL=2", f"PORT={port}"], cwd=ROOT,
                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        first = set(wait_kernels(proc, 2))
        time.sleep(2.0)                          # a full pool stays at its size
        assert len(kernels(proc)) == 2
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=120) as r:
            body = r.read()
        assert r.status == 200 and b"application/vnd.jupyter.widget-view+json" in body   # the app, rendered
        refilled = set(wait_kernels(proc, 3))    # the visitor's kernel plus a full pool again
        assert first <= refilled and len(refilled) == 3
        # voila.py: every served kernel starts without the debugger (lib/serving.py)
        assert all("sys.modules['debugpy'] = None" in " ".join(psutil.Process(k).cmdline()) for k in refilled)
    finally:
        procs = psutil.Process(proc.pid).children(recursive=True)
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
        for p in procs:
            try:
                p.kill()
            except psutil.Error:
                pass
        log.close()


def test_voila_json_keeps_the_pool_culling_and_tab_close_settings():
    """Closed pages free their kernels (xsrf off, voila#1458) and idle ones are culled; the pool is on."""
    import json
    cfg = json.loads((ROOT / "voila.json").read_text())
    assert cfg["Voila"]["tornado_settings"]["disable_check_xsrf"] is True
    assert cfg["Voila"]["ip"] == "127.0.0.1"
    assert cfg["VoilaConfiguration"]["preheat_kernel"] is True
    assert 0 < cfg["MappingKernelManager"]["cull_idle_timeout"] <= 3600
    assert 0 < cfg["MappingKernelManager"]["cull_interval"] <= cfg["MappingKernelManager"]["cull_idle_timeout"]
