"""How the server that hands the app to a class spends less CPU per page, and sends fewer bytes.

Read by the Voila server only (``deploy/voila/voila.py`` for ``make run``, the single-user server's
``jupyter_server_config.py`` under JupyterHub), never by a kernel. On 2 cores a class of 20
arriving at once costs about 20 kernel starts plus 20 pages rendered by one server process;
two costs there are paid again for every page and buy nothing for the app:

* **Templates compiled once.** Voila builds a new exporter, hence a new Jinja environment, for
  every page, and each environment compiled the whole template chain again (about 0.15 CPU-s of
  the server's 0.23 s per page). :func:`share_compiled_templates` gives every environment one
  bytecode cache, keyed by template name and source checksum, so a changed template is compiled
  again and an unchanged one never.
* **Served kernels start without the debugger.** ipykernel imports debugpy in every kernel: 60 ms
  of a bare kernel's 280 ms start, 20–30 ms and 8 MB RSS of a kernel that runs the app (which
  loads much of the same standard library anyway); a Voila page has no debugger to attach. :class:`ServedKernelSpecManager`
  launches the ``python3`` kernel with debugpy marked missing, which ipykernel reads as "no
  debugger" (``ipykernel.debugger._is_debugpy_available``). A notebook opened in JupyterLab
  keeps the normal kernel and its debugger.
* **Static files compressed, versioned ones cached for good.** A first visit fetched 5.46 MB of
  JavaScript and CSS in 105 requests, none compressed; the labextensions' chunks, whose ``?v=``
  is their content hash, were marked ``no-cache``, so every later visit asked for all of them
  again. :func:`serve_static_compressed` makes every static file handler of the server send the
  gzip form of a compressible file to a browser that accepts it — a ``.gz`` written beside the
  file at install (:func:`precompress`, ``make``'s ``.precompressed`` step), else one compressed
  on its first request and kept in a cache folder, so no file is compressed twice — and marks a
  file requested with ``?v=`` immutable for a year. :func:`compress_dynamic_responses` turns on
  Tornado's ``compress_response`` for the page and API replies of standalone Voila (whose
  Tornado application is built before ``tornado_settings`` would be applied).
"""
from __future__ import annotations

import gzip
import hashlib
import os
import pathlib
import sys
import tempfile
import threading

from jupyter_client.kernelspec import KernelSpecManager
from traitlets import Bool

# What ``python -m ipykernel_launcher`` does (the working folder leaves sys.path, the kernel app
# starts), with debugpy marked missing first: importing it then raises ImportError.
LEAN_KERNEL = ("import sys; sys.modules['debugpy'] = None; "
               "sys.path[0] == '' and sys.path.pop(0); "
               "from ipykernel import kernelapp; kernelapp.launch_new_instance()")


def lean_argv(argv: list[str]) -> list[str]:
    """``[python, -m, ipykernel_launcher, ...]`` → the same kernel without the debugger.

    Any other command (another kernel, a wrapped launcher) is returned unchanged.
    """
    if len(argv) >= 3 and argv[1] == "-m" and argv[2] == "ipykernel_launcher":
        return [argv[0], "-c", LEAN_KERNEL, *argv[3:]]
    return list(argv)


class ServedKernelSpecManager(KernelSpecManager):
    """Kernel specs as installed, with the IPython kernel started without its debugger.

    With ``fork_kernels`` (``--ServedKernelSpecManager.fork_kernels=True``), the python3 kernel is
    forked from a warm process that has imported ipykernel, ipywidgets and the app's modules
    (:class:`KernelFactory`, through the ``archistat-fork`` provisioner).
    """

    fork_kernels = Bool(False, config=True,
                        help="Fork served python3 kernels from a warm process (lib.serving.KernelFactory).")

    def get_kernel_spec(self, kernel_name):
        spec = super().get_kernel_spec(kernel_name)
        argv = lean_argv(spec.argv)
        spec.argv = argv
        if self.fork_kernels and argv != list(super().get_kernel_spec(kernel_name).argv):
            spec.metadata = dict(spec.metadata or {}, kernel_provisioner={"provisioner_name": "archistat-fork"})
        return spec


class _SharedBytecode:
    """A Jinja bytecode cache in memory, for every environment of the process."""

    def __init__(self):
        import jinja2.bccache

        class Cache(jinja2.bccache.BytecodeCache):
            def __init__(self):
                self.codes: dict = {}
                self.lock = threading.Lock()
                self.compiled = 0      # templates compiled (the tests read it)

            def load_bytecode(self, bucket):
                with self.lock:
                    bucket.code = self.codes.get((bucket.key, bucket.checksum))

            def dump_bytecode(self, bucket):
                with self.lock:
                    self.codes[(bucket.key, bucket.checksum)] = bucket.code
                    self.compiled += 1

        self.cache = Cache()


_shared: _SharedBytecode | None = None


def share_compiled_templates():
    """Give every nbconvert template environment of this process one bytecode cache; returns it.

    Idempotent. nbconvert's ``TemplateExporter._create_environment`` has no setting for a cache,
    so the method is wrapped; if nbconvert no longer has it, nothing changes (pages are then
    compiled as before, never wrong).
    """
    global _shared
    if _shared is not None:
        return _shared.cache
    from nbconvert.exporters import templateexporter as te

    create = getattr(te.TemplateExporter, "_create_environment", None)
    _shared = _SharedBytecode()
    if create is None:
        return _shared.cache
    cache = _shared.cache

    def _create_environment(self):
        env = create(self)
        env.bytecode_cache = cache
        return env

    te.TemplateExporter._create_environment = _create_environment
    return cache


# ---- static files: gzip and long lifetimes -----------------------------------------------------

#: Suffixes worth compressing: text formats. Fonts in woff/woff2 and images are compressed already.
COMPRESSIBLE_SUFFIXES = (".js", ".mjs", ".css", ".json", ".svg", ".html", ".txt", ".map", ".ttf", ".eot", ".otf")
#: Files smaller than this go as they are: the gzip header and a request's overhead eat the gain.
MIN_COMPRESS_BYTES = 1024
#: ``Cache-Control`` of a file requested with ``?v=`` (its content hash): a year, never revalidated.
IMMUTABLE = "public, max-age=31536000, immutable"


def is_compressible(path: str) -> bool:
    """True for a text file (by suffix) large enough that gzip pays."""
    if not path.endswith(COMPRESSIBLE_SUFFIXES):
        return False
    try:
        return os.stat(path).st_size >= MIN_COMPRESS_BYTES
    except OSError:
        return False


def _fresh(gz: str, source: os.stat_result) -> bool:
    try:
        return os.stat(gz).st_mtime_ns >= source.st_mtime_ns
    except OSError:
        return False


def _write_gzip(source: str, target: str) -> int:
    """gzip ``source`` into ``target`` (level 9, no timestamp: the same bytes every time); its size."""
    with open(source, "rb") as fh:
        data = gzip.compress(fh.read(), compresslevel=9, mtime=0)
    part = f"{target}.{os.getpid()}.part"
    with open(part, "wb") as fh:
        fh.write(data)
    os.replace(part, target)   # another server compressing the same file never serves half of it
    return len(data)


def static_cache_dir() -> pathlib.Path:
    """Where files compressed on their first request are kept (per user, shared by servers)."""
    return pathlib.Path(tempfile.gettempdir()) / f"archistat-static-{os.getuid()}"


def compressed_file(path: str) -> str | None:
    """The gzip form of ``path``, written now if it does not exist yet; None if not compressible.

    A ``.gz`` beside the file (written at install by :func:`precompress`) when it is at least as
    new as the file; else one in :func:`static_cache_dir`, named by the file's path, size and
    modification time (a changed file gets a new one).
    """
    if not is_compressible(path):
        return None
    st = os.stat(path)
    beside = path + ".gz"
    if _fresh(beside, st):
        return beside
    key = hashlib.sha256(f"{path}|{st.st_size}|{st.st_mtime_ns}".encode()).hexdigest()[:24]
    cache = static_cache_dir()
    cached = cache / f"{key}.gz"
    if not cached.exists():
        cache.mkdir(parents=True, exist_ok=True)
        _write_gzip(path, str(cached))
    return str(cached)


def _accepts_gzip(handler) -> bool:
    # The test of Tornado's own gzip transform (which would compress the body anyway otherwise).
    return "gzip" in handler.request.headers.get("Accept-Encoding", "")


_static_patched = False


def serve_static_compressed() -> None:
    """Every Tornado static file handler of this process: gzip bodies, year-long ``?v=`` files.

    Idempotent; changes only the server process that calls it (the Voila server, a hub user's
    single-user server). Tornado's ``StaticFileHandler`` has no hook for another body, so three
    of its methods are wrapped, for every subclass at once (Voila's template and static handlers,
    Jupyter Server's ``FileFindHandler`` of the labextensions):

    - ``validate_absolute_path``: after the usual checks on the requested file, a browser that
      accepts gzip gets :func:`compressed_file` instead (its size, date and ETag are the
      compressed file's, as HTTP wants for an encoded body);
    - ``get_content_type``: the type of the requested file, not of its ``.gz``;
    - ``should_return_304`` (the last step before the body, after every subclass's
      ``set_headers``): ``Content-Encoding: gzip``, ``Vary: Accept-Encoding``, and for a
      request with ``?v=`` ``Cache-Control: public, max-age=31536000, immutable`` in place of the
      labextensions' ``no-cache``. Files without ``?v=`` keep being revalidated (304).
    """
    global _static_patched
    if _static_patched:
        return
    from tornado.web import StaticFileHandler

    validate = StaticFileHandler.validate_absolute_path
    content_type = StaticFileHandler.get_content_type
    return_304 = StaticFileHandler.should_return_304

    def validate_absolute_path(self, root, absolute_path):
        path = validate(self, root, absolute_path)
        self._archistat_source = path
        self._archistat_encoding = None
        if path is None or self.request.method not in ("GET", "HEAD"):
            return path
        if not is_compressible(path):
            return path
        self._archistat_vary = True
        if not _accepts_gzip(self):
            return path
        try:
            encoded = compressed_file(path)
        except OSError:             # a read-only cache folder: the file goes as it is
            return path
        if encoded is None:
            return path
        self._stat_result = os.stat(encoded)   # size and date of what is sent
        self._archistat_encoding = "gzip"
        return encoded

    def get_content_type(self):
        source = getattr(self, "_archistat_source", None)
        if source is None or source == self.absolute_path:
            return content_type(self)
        encoded, self.absolute_path = self.absolute_path, source
        try:
            return content_type(self)
        finally:
            self.absolute_path = encoded

    def should_return_304(self):
        settings = self.application.settings
        # Tornado's gzip transform (compress_response) adds the same Vary to every response itself.
        if getattr(self, "_archistat_vary", False) and not (settings.get("compress_response") or settings.get("gzip")):
            self.add_header("Vary", "Accept-Encoding")
        if getattr(self, "_archistat_encoding", None):
            self.set_header("Content-Encoding", self._archistat_encoding)
        if "v" in self.request.arguments:
            self.set_header("Cache-Control", IMMUTABLE)
        return return_304(self)

    StaticFileHandler.validate_absolute_path = validate_absolute_path
    StaticFileHandler.get_content_type = get_content_type
    StaticFileHandler.should_return_304 = should_return_304
    _static_patched = True


def compress_dynamic_responses() -> None:
    """Standalone Voila: Tornado's ``compress_response`` for the page and the API replies.

    ``Voila.tornado_settings`` are applied after its ``tornado.web.Application`` is built, and
    that is when Tornado decides on its gzip transform; so the setting goes into the settings
    the application is built from (``Voila.init_settings``). Bodies already encoded (the static
    files above) are left alone by the transform. Idempotent.
    """
    from voila.app import Voila

    if getattr(Voila.init_settings, "_archistat", False):
        return
    init_settings = Voila.init_settings

    def with_compression(self):
        settings = init_settings(self)
        settings["compress_response"] = True
        return settings

    with_compression._archistat = True
    Voila.init_settings = with_compression


def static_roots() -> list[str]:
    """The folders this environment's Voila serves static files from (templates, labextensions)."""
    from voila.paths import STATIC_ROOT, collect_static_paths
    from voila.utils import get_voila_labextensions_path
    roots = [STATIC_ROOT]
    for template in ("lab", "archistat"):
        roots += collect_static_paths(["voila", "nbconvert"], template)
    roots += get_voila_labextensions_path()
    out, seen = [], set()
    for r in roots:
        r = os.path.abspath(r)
        if r not in seen and os.path.isdir(r):
            seen.add(r)
            out.append(r)
    return out


def precompress(roots=None) -> tuple[int, int, int]:
    """Write ``<file>.gz`` beside every compressible file under ``roots`` that lacks a fresh one.

    Parameters
    ----------
    roots : list of str, optional
        Folders to walk (default :func:`static_roots`). A folder that cannot be written is
        skipped (its files are compressed on first request instead).

    Returns
    -------
    (files, bytes_in, bytes_out)
        Files compressed now, and their sizes before and after, bytes.
    """
    n = size_in = size_out = 0
    for root in (static_roots() if roots is None else roots):
        for folder, _dirs, files in os.walk(root):
            if not os.access(folder, os.W_OK):
                continue
            for name in files:
                path = os.path.join(folder, name)
                if not is_compressible(path) or _fresh(path + ".gz", os.stat(path)):
                    continue
                size_in += os.stat(path).st_size
                size_out += _write_gzip(path, path + ".gz")
                n += 1
    return n, size_in, size_out


# ---- the first visit's scripts hinted to the browser ----------------------------------------------

#: The page's preload hints (included by the archistat template's index.html.j2), written by
#: ``benchmarks/serving.py --write-preload`` from a first visit in Chromium.
PRELOAD_SNIPPET = (pathlib.Path(__file__).resolve().parents[1]
                   / "share" / "jupyter" / "voila" / "templates" / "archistat" / "preload.html.j2")
#: Page-config keys of the two folders a first visit's scripts come from, by URL prefix.
PRELOAD_ROOTS = {"voila/static/": "fullStaticUrl", "voila/labextensions/": "fullLabextensionsUrl"}


def preload_entry(path: str) -> tuple[str, str] | None:
    """A script's URL path (with its query) → (page-config key of its folder, rest); None if the
    file is neither Voila's static file nor a labextension's."""
    path = path.lstrip("/")
    for prefix, key in PRELOAD_ROOTS.items():
        at = path.find(prefix)
        if at >= 0 and path[at + len(prefix):]:
            return key, path[at + len(prefix):]
    return None


def preload_snippet(late: list[str]) -> str:
    """The Jinja snippet that hints the scripts a first visit asks for after ``load``.

    Voila's page discovers its scripts one round at a time: voila.js (at the end of the page)
    asks for its chunks; its main runs only at the window's ``load`` event and then asks for
    each extension's ``remoteEntry``, which asks for that extension's chunks; the kernel's first
    answer brings more chunks of voila.js, the first widget models the last ones. Between
    rounds the browser waits on the network. A ``load`` listener, which runs before Voila's
    (registered later, by voila.js), hints all of those at once, so they are fetched while the
    extensions start: the last script of a first visit arrived 0.7-0.9 s earlier, the tab drawn
    0.1-0.3 s earlier (benchmarks/serving.py, loads of 7-12 on 2 cores).

    The scripts before ``load`` are not hinted: as ``<link rel="preload">`` in the head they
    delayed the ``load`` event Voila's main waits for (by 0.4-0.6 s: the hints held back the
    head's stylesheets and voila.js) and the tab was drawn no earlier.

    Parameters
    ----------
    late : list of str
        URL paths (with their ``?v=``) requested after ``load``, in the order the page asked for
        them; paths outside Voila's static folder and the labextensions are left out.

    Returns
    -------
    str
        Jinja source; the URLs are built from ``page_config``, so a base URL (JupyterHub) applies.
    """
    import json
    entries = [list(e) for e in map(preload_entry, late) if e]
    roots = ", ".join(f"{k}: {{{{ page_config[{k!r}] | tojson }}}}" for k in PRELOAD_ROOTS.values())
    return "\n".join([
        "{#- The scripts a first visit asks for after the load event, hinted to the browser at that",
        "    event (lib.serving.preload_snippet); written by `python benchmarks/serving.py --write-preload`",
        "    from a first visit in Chromium. -#}",
        "<script>",
        "  window.addEventListener('load', () => {",
        f"    const roots = {{{roots}}};",
        f"    for (const [root, file] of {json.dumps(entries)}) {{",
        "      const link = document.createElement('link');",
        "      link.rel = 'preload'; link.as = 'script'; link.href = roots[root] + '/' + file;",
        "      document.head.appendChild(link);",
        "    }",
        "  });",
        "</script>", ""])


def main(argv=None) -> int:
    """``python -m lib.serving precompress [FOLDER ...]``: the install step of :func:`precompress`."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] != "precompress":
        print("usage: python -m lib.serving precompress [FOLDER ...]", file=sys.stderr)
        return 2
    roots = args[1:] or None
    missing = [r for r in (roots or []) if not os.path.isdir(r)]
    if missing:
        print(f"error: no such folder: {missing[0]}", file=sys.stderr)
        return 2
    n, size_in, size_out = precompress(roots)
    print(f"precompressed {n} static files: {size_in / 1e6:.2f} MB -> {size_out / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


# ---- kernels forked from a warm process ---------------------------------------------------------

#: Modules every served kernel imports before it can answer: loaded once, in the factory.
#: The second line: what ``IPKernelApp.initialize`` imports (its shell's debugger, history and
#: completer, psutil for the local addresses, tornado's queues), else in every forked kernel.
KERNEL_IMPORTS = ("ipykernel.kernelapp", "ipykernel.ipkernel", "ipywidgets",
                  "ipykernel.debugger", "IPython.core.completerlib", "IPython.core.debugger",
                  "IPython.extensions.storemagic", "sqlite3", "psutil", "tornado.platform.asyncio",
                  "tornado.queues", "tornado.locks", "faulthandler", "unicodedata")
#: The app's own modules (app.ipynb imports them first thing): loaded in the factory too.
#: ``ARCHISTAT_KERNEL_PRELOAD`` (comma-separated) replaces the list; empty preloads nothing
#: beyond :data:`KERNEL_IMPORTS`.
APP_IMPORTS = ("lib.widgets.app",)
#: With ``lib.widgets.app`` preloaded, the factory also builds the app once
#: (``lib.widgets.app.prebuild``): a kernel forked from it finds the app built (``App.ready``)
#: and only shows it. ``ARCHISTAT_KERNEL_PREBUILD=0`` turns this off.
PREBUILD_ENV = "ARCHISTAT_KERNEL_PREBUILD"
#: What the factory's modules and prebuilt app are made of: a file changed under these folders
#: after the factory started makes :meth:`KernelFactory.instance` start a new one, so a page
#: opened after an edit runs the edited code (the old factory lingers only for its kernels).
WATCHED = ("lib", "examples")
ROOT = pathlib.Path(__file__).resolve().parents[1]


def newest_change_ns(roots=None) -> int:
    """The latest modification time under ``roots`` (default :data:`WATCHED` in the project), ns.

    About 3 ms for the project's 180 files; ``__pycache__`` folders are skipped (Python writes
    them while it imports, which is no edit).
    """
    newest = 0
    for root in (roots if roots is not None else [ROOT / w for w in WATCHED]):
        for folder, dirs, files in os.walk(root):
            dirs[:] = [d for d in dirs if d != "__pycache__"]
            for name in files:
                try:
                    newest = max(newest, os.stat(os.path.join(folder, name)).st_mtime_ns)
                except OSError:           # removed while we walked: the next walk sees the rest
                    pass
    return newest

# The factory's program: what LEAN_KERNEL does before the kernel app starts, the imports, then
# one fork per request read from the socket (JSON: argv, env, cwd), answering with the child's pid.
FACTORY = "import sys; sys.modules['debugpy'] = None; sys.path[0] == '' and sys.path.pop(0); " \
          "from lib.serving import _factory_main; _factory_main()"


def _factory_main() -> None:
    """The kernel factory's loop (runs in its own process, started by :class:`KernelFactory`)."""
    import importlib
    import json
    import signal
    import socket as socket_module

    path, parent = sys.argv[1], int(sys.argv[2])
    preload = os.environ.get("ARCHISTAT_KERNEL_PRELOAD")
    names = list(KERNEL_IMPORTS) + ([n for n in preload.split(",") if n] if preload is not None else list(APP_IMPORTS))
    for name in names:
        try:
            importlib.import_module(name)
        except Exception as e:            # a module that cannot load is simply not preloaded
            print(f"kernel factory: not preloading {name} ({type(e).__name__}: {e})", file=sys.stderr)
    _prebuild_app()
    # Everything loaded so far is left out of the garbage collector's passes, here and in every
    # fork: a kernel's first full collection would otherwise walk (and so copy, page by page)
    # the whole inherited heap of modules and the prebuilt app.
    import gc
    gc.collect()
    gc.freeze()
    signal.signal(signal.SIGCHLD, signal.SIG_IGN)   # kernels are reaped by the system, not waited for
    server = socket_module.socket(socket_module.AF_UNIX, socket_module.SOCK_STREAM)
    server.bind(path + ".part")
    os.replace(path + ".part", path)                # the socket appears only once it listens
    server.listen(64)
    server.settimeout(1.0)
    while os.getppid() == parent:                   # the server that started us is gone: stop
        try:
            conn, _ = server.accept()
        except socket_module.timeout:
            continue
        with conn:
            conn.settimeout(10.0)
            data = b""
            while not data.endswith(b"\n"):
                chunk = conn.recv(65536)
                if not chunk:
                    break
                data += chunk
            try:
                request = json.loads(data)
            except ValueError:
                continue
            if request.get("retire"):                # a newer factory serves from now on
                conn.sendall(b"{}\n")
                break
            pid = os.fork()
            if pid == 0:                             # the kernel
                server.close()
                conn.close()
                _run_forked_kernel(request)          # never returns
            conn.sendall(json.dumps({"pid": pid}).encode() + b"\n")
    server.close()
    try:
        os.unlink(path)
    except OSError:
        pass
    # Retired (or the server is gone): the kernels forked here stop when their parent does
    # (ipykernel's parent poller), so wait until the last of them has ended.
    import time
    while os.getppid() == parent:
        try:
            os.waitpid(-1, os.WNOHANG)    # children are reaped by the system: this only asks
        except ChildProcessError:
            break
        time.sleep(1.0)


def _prebuild_app() -> None:
    """Build the app in the factory, once its modules are loaded (see :data:`PREBUILD_ENV`).

    The widget comm targets are registered first: ipywidgets registers them at import only
    when an IPython shell exists, and the factory has none; the kernels forked from it then
    answer the page's one request for every widget's state (``jupyter.widget.control``)."""
    if os.environ.get(PREBUILD_ENV, "1") == "0" or "lib.widgets.app" not in sys.modules:
        return
    try:
        import ipywidgets
        ipywidgets.register_comm_target()
        from lib.widgets import app
        if not app.prebuild():
            print("kernel factory: the app was not built ahead (each kernel builds its own)", file=sys.stderr)
    except Exception as e:
        print(f"kernel factory: the app was not built ahead ({type(e).__name__}: {e})", file=sys.stderr)


def _run_forked_kernel(request: dict) -> None:
    import signal
    code = 1
    try:
        signal.signal(signal.SIGCHLD, signal.SIG_DFL)  # the kernel waits for its own subprocesses
        os.setsid()                                     # its own process group, as launch_kernel gives
        os.chdir(request["cwd"])
        os.environ.clear()
        os.environ.update(request["env"])
        # ipykernel stops when its parent changes; its parent is the factory (which stops with its
        # server). Given as an argument: the trait's default read JPY_PARENT_PID at import, in the
        # factory, before any kernel existed.
        parent = str(os.getppid())
        os.environ["JPY_PARENT_PID"] = parent
        devnull = os.open(os.devnull, os.O_RDONLY)
        os.dup2(devnull, 0)
        os.close(devnull)
        argv = list(request["argv"][1:]) + [f"--IPKernelApp.parent_handle={parent}"]
        sys.argv = [request["argv"][0], *argv]
        from ipykernel import kernelapp
        kernelapp.launch_new_instance(argv=argv)
        code = 0
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else 0
    except BaseException:
        import traceback
        traceback.print_exc()
    finally:
        os._exit(code)


class ForkedKernelProcess:
    """What jupyter_client expects of a kernel's ``Popen``, for a kernel forked by the factory.

    The kernel is the factory's child, not the server's: liveness is a signal 0, and the factory
    lets the system reap it, so a gone kernel is one whose pid no longer exists.
    """

    stdin = stdout = stderr = None

    def __init__(self, pid: int):
        self.pid = pid
        self.returncode = None

    def poll(self):
        if self.returncode is None:
            try:
                os.kill(self.pid, 0)
            except ProcessLookupError:
                self.returncode = -9
            except PermissionError:   # the pid was reused by another user's process: ours is gone
                self.returncode = -9
        return self.returncode

    def wait(self, timeout=None):
        import subprocess
        import time
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.poll() is None:
            if deadline is not None and time.monotonic() > deadline:
                raise subprocess.TimeoutExpired(f"kernel {self.pid}", timeout)
            time.sleep(0.05)
        return self.returncode

    def send_signal(self, signum):
        os.kill(self.pid, signum)

    def terminate(self):
        import signal
        self.send_signal(signal.SIGTERM)

    def kill(self):
        import signal
        self.send_signal(signal.SIGKILL)


class KernelFactory:
    """One warm process per server that forks the served kernels (started on first use).

    A kernel started the usual way imports ipykernel, IPython, zmq, ipywidgets and then the
    app's modules: about 0.35 + 0.25 CPU-s per page of a class, the same modules every time. The
    factory imports them once and builds the app once (:data:`PREBUILD_ENV`); each kernel is a
    fork of it, which shares those pages copy on write, starts at once and shows the app built
    already (``App.ready``): a class's page then costs what a bare one-Label notebook's does,
    0.35–0.39 CPU-s on 2 cores (``benchmarks/serving.py``). Only the python3 kernel that
    :func:`lean_argv` produced is forked (same interpreter, no other arguments than its
    connection file); anything else, and any failure of the factory, starts as before. A file
    changed under :data:`WATCHED` retires the factory, so the next page runs the edited code.
    """

    _instance = None
    _lock = threading.Lock()

    def __init__(self, watched=None):
        import subprocess
        import time
        folder = tempfile.mkdtemp(prefix="archistat-kernels-")
        self.path = os.path.join(folder, "factory.sock")
        self.watched = watched
        # before the process starts: a file saved while it imports counts as changed after
        self.started_ns = time.time_ns()
        env = dict(os.environ)
        self.proc = subprocess.Popen([sys.executable, "-c", FACTORY, self.path, str(os.getpid())], env=env,
                                     stdin=subprocess.DEVNULL, start_new_session=True)

    def stale(self) -> bool:
        """A watched file (:data:`WATCHED`) changed since this factory started."""
        return newest_change_ns(self.watched) > self.started_ns

    @classmethod
    def instance(cls, watched=None) -> "KernelFactory":
        """The server's factory; a new one if there is none, it ended, or the code it loaded
        changed since (the old one is retired: it forks no more and ends after its kernels)."""
        with cls._lock:
            old = cls._instance
            if old is not None and old.proc.poll() is None and old.stale():
                old.retire()
                old = None
            if old is None or old.proc.poll() is not None:
                cls._instance = cls(watched)
            return cls._instance

    def retire(self) -> None:
        """Ask the factory to fork no more kernels; it ends once the ones it forked have ended."""
        import json
        import socket as socket_module
        try:
            with socket_module.socket(socket_module.AF_UNIX, socket_module.SOCK_STREAM) as s:
                s.settimeout(10.0)
                s.connect(self.path)
                s.sendall(json.dumps({"retire": True}).encode() + b"\n")
                s.recv(16)
        except OSError:                  # not listening yet, or gone: stop it outright
            if self.proc.poll() is None:
                self.proc.terminate()

    def fork(self, argv: list[str], env: dict, cwd: str, timeout_s: float = 60.0) -> int:
        """The pid of a new kernel running ``argv`` (waits for the factory's imports the first time)."""
        import json
        import socket as socket_module
        import time
        deadline = time.monotonic() + timeout_s
        while not os.path.exists(self.path):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise OSError("the kernel factory did not start")
            time.sleep(0.05)
        with socket_module.socket(socket_module.AF_UNIX, socket_module.SOCK_STREAM) as s:
            s.settimeout(timeout_s)
            s.connect(self.path)
            s.sendall(json.dumps({"argv": list(argv), "env": dict(env), "cwd": str(cwd)}).encode() + b"\n")
            data = b""
            while not data.endswith(b"\n"):
                chunk = s.recv(4096)
                if not chunk:
                    raise OSError("the kernel factory closed the connection")
                data += chunk
        return int(json.loads(data)["pid"])


def _forkable(cmd) -> bool:
    return len(cmd) == 5 and cmd[0] == sys.executable and cmd[1:3] == ["-c", LEAN_KERNEL] and cmd[3] == "-f"


try:
    from jupyter_client.provisioning import LocalProvisioner as _LocalProvisioner
except ImportError:                      # pragma: no cover - jupyter_client is a dependency of voila
    _LocalProvisioner = object


class ForkingProvisioner(_LocalProvisioner):
    """jupyter_client's local provisioner, with served python3 kernels forked by the factory."""

    async def launch_kernel(self, cmd, **kwargs):
        if not _forkable(cmd):
            return await super().launch_kernel(cmd, **kwargs)
        import asyncio
        env = kwargs.get("env") or dict(os.environ)
        cwd = kwargs.get("cwd") or os.getcwd()
        try:
            pid = await asyncio.get_running_loop().run_in_executor(
                None, lambda: KernelFactory.instance().fork(cmd, env, cwd))
        except OSError as e:
            self.log.warning("kernel factory unavailable (%s): starting the kernel as usual", e)
            return await super().launch_kernel(cmd, **kwargs)
        self.process = ForkedKernelProcess(pid)
        self.pid = pid
        self.pgid = pid                  # the kernel called setsid: its group is its pid
        self.cwd = cwd
        return self.connection_info
