"""How the server that hands the app to a class spends less CPU per page.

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
"""
from __future__ import annotations

import threading

from jupyter_client.kernelspec import KernelSpecManager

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
    """Kernel specs as installed, with the IPython kernel started without its debugger."""

    def get_kernel_spec(self, kernel_name):
        spec = super().get_kernel_spec(kernel_name)
        spec.argv = lean_argv(spec.argv)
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
