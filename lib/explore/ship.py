"""The project's code, shipped to a Dask cluster that has the environment but not the project.

A cluster started the way clusters run (``dask scheduler``, ``dask worker`` in their own
processes, on other machines, in containers) has the packages of ``requirements.txt`` but not
this project: the scheduler cannot even unpickle the task graph ("Error during
deserialization of the task graph … different environments"), since the graph names
``lib.explore.sweep._call``. :func:`ship` zips the ``lib`` package (Python sources only, about
0.3 MB compressed) and installs it on the scheduler and on every worker, including workers that
join later, before the first task is submitted.

Why not ``Client.upload_file`` of the same zip: it imports the archive's top module again but
keeps every submodule already loaded, so a long-lived worker would go on running the previous
version's solvers after the code changed. The plugins here put the archive of *this* version
first on ``sys.path`` and drop the older ``lib`` modules, and do nothing when ``lib`` is already
loaded from this archive. They are pickled by value (``cloudpickle.register_pickle_by_value``):
a plugin defined in ``lib`` could not be unpickled where ``lib`` is missing, which is the case
it exists for. ``distributed``'s ``UploadDirectory`` writes beside the nanny and needs a worker
restart to take effect; ``PipInstall`` needs an index the workers can reach and the sources
there.
"""
from __future__ import annotations

import hashlib
import importlib
import os
import pathlib
import socket
import sys
import tempfile
import zipfile

from distributed.diagnostics.plugin import SchedulerPlugin, WorkerPlugin

#: The package shipped: ``lib`` of this checkout (or of the installed project).
PACKAGE_DIR = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = PACKAGE_DIR.name
ARCHIVE_PREFIX = "archistat-code-"


def _sources(package_dir: pathlib.Path):
    """(name in the archive, path) of every ``.py`` file of the package, sorted."""
    out = []
    for path in package_dir.rglob("*.py"):
        if "__pycache__" in path.parts:
            continue
        out.append((path.relative_to(package_dir.parent).as_posix(), path))
    return sorted(out)


def code_archive(package_dir: pathlib.Path = PACKAGE_DIR, folder: str | os.PathLike | None = None) -> pathlib.Path:
    """A zip of the package's sources, named by their SHA-256, written once per version.

    Parameters
    ----------
    package_dir : pathlib.Path
        The package folder (default ``lib``).
    folder : path, optional
        Where the archive goes (default a folder in the system's temporary directory).

    Returns
    -------
    pathlib.Path
        ``<folder>/archistat-code-<package>-<12 hex digits>.zip``; the same sources give the
        same name and the same bytes (fixed timestamps, sorted entries).
    """
    files = _sources(package_dir)
    if not files:
        raise ValueError(f"expected Python sources in {package_dir}, found none")
    digest = hashlib.sha256()
    blobs = []
    for name, path in files:
        data = path.read_bytes()
        digest.update(name.encode() + b"\0" + data + b"\0")
        blobs.append((name, data))
    out_dir = pathlib.Path(folder) if folder is not None else pathlib.Path(tempfile.gettempdir()) / "archistat-code"
    out_dir.mkdir(parents=True, exist_ok=True)
    archive = out_dir / f"{ARCHIVE_PREFIX}{package_dir.name}-{digest.hexdigest()[:12]}.zip"
    if not archive.exists():
        part = archive.with_suffix(f".{os.getpid()}.part")
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            for name, data in blobs:
                info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                z.writestr(info, data)
        os.replace(part, archive)   # a concurrent sweep never sees half an archive
    return archive


def _process() -> tuple:
    return socket.gethostname(), os.getpid()


def _install(local_directory: str, archive_name: str, data: bytes, package: str, origin: tuple) -> str:
    """Make ``package`` importable from this archive in this process; returns where it loads from.

    Runs on the scheduler and on each worker. Nothing happens when the package is already
    loaded from this very archive (the same version shipped again), nor in the process that
    shipped it (a ``LocalCluster`` runs its scheduler there, and threads as workers): that
    process has the code already, and dropping its modules would orphan the functions it holds.
    """
    path = os.path.join(local_directory, archive_name)
    if _process() == tuple(origin):
        return path
    loaded = sys.modules.get(package)
    if loaded is not None and str(getattr(loaded, "__file__", "")).startswith(path + os.sep):
        return path
    if not os.path.exists(path) or os.path.getsize(path) != len(data):
        part = f"{path}.{os.getpid()}.part"
        with open(part, "wb") as fh:
            fh.write(data)
        os.replace(part, path)
    # Older archives of the project leave the path, and so do the modules loaded from them or
    # from an installed copy: the next task imports this version's code.
    older = f"{ARCHIVE_PREFIX}{package}-"
    sys.path[:] = [p for p in sys.path if not os.path.basename(p).startswith(older)]
    sys.path.insert(0, path)
    for name in [n for n in sys.modules if n == package or n.startswith(package + ".")]:
        del sys.modules[name]
    importlib.invalidate_caches()
    importlib.import_module(package)
    return path


class ShipToWorkers(WorkerPlugin):
    """Installs the archive on every worker, and on workers that join later."""

    idempotent = True   # registered again under the same name (same version): nothing to do

    def __init__(self, archive_name: str, data: bytes, package: str, origin: tuple):
        self.archive_name, self.data, self.package, self.origin = archive_name, data, package, origin

    def setup(self, worker):
        _install(worker.local_directory, self.archive_name, self.data, self.package, self.origin)


class ShipToScheduler(SchedulerPlugin):
    """Installs the archive on the scheduler, which unpickles the task graph."""

    idempotent = True

    def __init__(self, archive_name: str, data: bytes, package: str, origin: tuple):
        self.archive_name, self.data, self.package, self.origin = archive_name, data, package, origin

    async def start(self, scheduler):
        _install(scheduler.local_directory, self.archive_name, self.data, self.package, self.origin)


def ship(client, package_dir: pathlib.Path = PACKAGE_DIR) -> str:
    """Install this version of the project's code on the client's scheduler and workers.

    Parameters
    ----------
    client : distributed.Client
        Connected to the cluster.
    package_dir : pathlib.Path
        The package to ship (default ``lib``).

    Returns
    -------
    str
        The plugins' name, ``archistat-code-<package>-<hash>``: one per version of the sources.
    """
    import cloudpickle

    archive = code_archive(package_dir)
    data = archive.read_bytes()
    name = archive.stem
    # By value: the cluster must not need `lib` to unpickle what installs `lib`.
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    origin = _process()
    client.register_plugin(ShipToScheduler(archive.name, data, package_dir.name, origin), name=name)
    client.register_plugin(ShipToWorkers(archive.name, data, package_dir.name, origin), name=name)
    return name
