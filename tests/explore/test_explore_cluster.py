"""Sweeps on a cluster that runs the way clusters run: ``dask scheduler`` and two ``dask worker``
processes of their own, started from another folder, with the environment's packages but not
the project (``import lib`` fails in them: checked). The sweep ships the code and every design
gets its row; a changed package reaches workers that already loaded an older one."""
import json
import os
import pathlib
import signal
import socket
import subprocess
import sys
import sysconfig
import time

import pytest

from lib.explore import sweep, tasks
from lib.explore.ship import code_archive, ship

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def bare_environment(cwd: pathlib.Path):
    """(interpreter, env) of a process with this environment's packages and not the project.

    The base interpreter with the venv's site-packages on PYTHONPATH: a folder on PYTHONPATH is
    not a site folder, so its ``.pth`` files (the editable install of the project among them) are
    not run, and the working folder is a temporary one.
    """
    site_packages = sysconfig.get_paths()["purelib"]
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "DASK_"))}
    env.update(PYTHONPATH=site_packages, PYTHONNOUSERSITE="1", PYTHONUNBUFFERED="1",
               PYTHONDONTWRITEBYTECODE="1")
    return [getattr(sys, "_base_executable", sys.executable), "-s"], env


class SeparateCluster:
    def __init__(self, folder: pathlib.Path, workers: int = 2):
        self.folder = folder
        self.python, self.env = bare_environment(folder)
        port = _free_port()
        self.address = f"tcp://127.0.0.1:{port}"
        self.logs = [open(folder / "scheduler.log", "w"), open(folder / "workers.log", "w")]
        self.procs = [subprocess.Popen([*self.python, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                        "--port", str(port), "--no-dashboard"],
                                       cwd=folder, env=self.env, stdout=self.logs[0], stderr=subprocess.STDOUT,
                                       start_new_session=True)]
        self.procs.append(subprocess.Popen([*self.python, "-m", "distributed.cli.dask_worker", self.address,
                                            "--nworkers", str(workers), "--nthreads", "1", "--no-dashboard",
                                            "--local-directory", str(folder / "workers")],
                                           cwd=folder, env=self.env, stdout=self.logs[1], stderr=subprocess.STDOUT,
                                           start_new_session=True))

    def stop(self):
        for p in reversed(self.procs):
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for p in self.procs:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
        for log in self.logs:
            log.close()


@pytest.fixture(scope="module")
def separate(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cluster")
    cluster = SeparateCluster(folder)
    from distributed import Client
    try:
        client = Client(cluster.address, timeout="60s")
        client.wait_for_workers(2, timeout=90)
    except Exception:
        cluster.stop()
        raise
    yield cluster, client
    client.close()
    cluster.stop()


def test_the_cluster_has_the_packages_but_not_the_project(separate):
    cluster, client = separate
    probe = ("import importlib.util, sys; import distributed, numpy, cvxpy; "
             "sys.exit(0 if importlib.util.find_spec('lib') is None else 3)")
    out = subprocess.run([*cluster.python, "-c", probe], cwd=cluster.folder, env=cluster.env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    # and in the running processes themselves, before anything was shipped
    where = client.run(lambda: __import__("importlib.util").util.find_spec("lib") is None)
    assert len(where) == 2 and all(where.values())
    assert client.run_on_scheduler(lambda: __import__("importlib.util").util.find_spec("lib") is None)


def test_without_shipping_the_code_every_design_fails(separate):
    """The failure of issue 18 §3, on this cluster: the scheduler cannot unpickle the graph."""
    cluster, client = separate
    res = sweep(tasks.arch_threshold, [{"voussoirs": 12}], client=client, ship_code=False)
    assert len(res.failures) == 1 and "deserialization" in res.failures[0]["error"]


def test_the_command_line_sweep_returns_every_row(separate):
    cluster, client = separate
    out = subprocess.run([sys.executable, "-m", "lib.explore", "arch-threshold", "--voussoirs", "12", "20", "40",
                          "--scheduler", cluster.address], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    table = json.loads(out.stdout)
    assert table["workers"] == 2 and table["failed"] == 0
    assert [r["voussoirs"] for r in table["results"]] == [12, 20, 40]
    # the same answers as the same task run here (a bisection to 1e-5 on t/R)
    for row in table["results"]:
        assert row["t_over_R"] == pytest.approx(tasks.arch_threshold(row["voussoirs"])["t_over_R"], abs=2e-5)
    # the workers now run the shipped archive (others may edit the tree meanwhile: any version)
    origin = client.run(lambda: __import__("lib.explore.tasks").explore.tasks.__file__)
    assert all(".zip/lib/explore/tasks.py" in path and "/archistat-code-lib-" in path
               for path in origin.values()), origin


def test_a_changed_package_reaches_workers_that_loaded_the_old_one(separate, tmp_path):
    cluster, client = separate
    package = tmp_path / "probe_pkg"
    package.mkdir()
    (package / "__init__.py").write_text("")

    def value():
        return client.run(lambda: __import__("probe_pkg.answer").answer.VALUE)

    (package / "answer.py").write_text("VALUE = 1\n")
    ship(client, package)
    assert set(value().values()) == {1}
    (package / "answer.py").write_text("VALUE = 2\n")
    ship(client, package)
    assert set(value().values()) == {2}
    # shipping the same version again keeps the modules loaded (no re-import)
    loaded = lambda: client.run(lambda: id(__import__("sys").modules["probe_pkg.answer"]))  # noqa: E731
    before = loaded()
    ship(client, package)
    assert loaded() == before and set(value().values()) == {2}


def test_shipping_to_a_scheduler_in_this_process_leaves_our_modules_alone():
    """A LocalCluster's scheduler runs in the client's process: shipping there must not drop the
    modules whose functions the client holds (they would then pickle by value and fail)."""
    sweep_module = sys.modules["lib.explore.sweep"]   # (lib.explore.sweep is also the function's name)
    from distributed import Client
    from lib.explore import local_cluster
    with local_cluster(1) as cluster, Client(cluster.scheduler_address) as client:
        ship(client)
        assert sys.modules["lib.explore.tasks"] is tasks
        assert sys.modules["lib.explore.sweep"] is sweep_module
        res = sweep(tasks.arch_threshold, [{"voussoirs": 12}], client=client, common={"tolerance": 1e-3})
    assert res.failures == () and res.rows[0]["t_over_R"] == pytest.approx(0.1049, abs=1e-3)


def test_the_archive_holds_the_sources_and_is_the_same_for_the_same_code(tmp_path):
    import shutil
    import zipfile
    # a frozen copy: the shared tree may change between two reads of the live one
    frozen = tmp_path / "copy" / "lib"
    shutil.copytree(ROOT / "lib", frozen, ignore=shutil.ignore_patterns("__pycache__"))
    a = code_archive(frozen, folder=tmp_path / "a")
    b = code_archive(frozen, folder=tmp_path / "b")
    assert a.name == b.name and a.read_bytes() == b.read_bytes()
    (frozen / "explore" / "tasks.py").write_text((frozen / "explore" / "tasks.py").read_text() + "\n# changed\n")
    assert code_archive(frozen, folder=tmp_path / "a").name != a.name     # a changed source, a new version
    names = set(zipfile.ZipFile(a).namelist())
    assert {"lib/__init__.py", "lib/explore/sweep.py", "lib/solvers/masonry/__init__.py"} <= names
    assert not any("__pycache__" in n or n.endswith(".pyc") for n in names)
