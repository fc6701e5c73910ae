"""The single-user server of every hub user: Jupyter Server with Voila, opening the app.

One file for both places it runs: ``make hub`` passes it with ``--config`` (local spawner), and
the Dockerfile copies it to ``/etc/jupyter/jupyter_server_config.py`` (Kubernetes). The hub's
login stays in front of Voila: Voila is an extension of the hub's single-user server, not the
spawner's command.
"""
c = get_config()  # noqa: F821 (provided by Jupyter's config loader)

# Less CPU per page when a class arrives at once (lib/serving.py): served kernels start without
# the debugger, and every page's templates come from one compiled copy. `lib` is installed in the
# server's environment (`make hub` installs the project editable into .venv; so does the image).
from lib.serving import serve_static_compressed, share_compiled_templates  # noqa: E402

c.ServerApp.kernel_spec_manager_class = "lib.serving.ServedKernelSpecManager"
share_compiled_templates()
# Fewer bytes per visit: static files gzipped (precompressed at install), files with ?v= cached
# for a year, and the pages and API replies compressed by Tornado (read when the server's
# application is built, which is why this setting works here and not in voila.json).
serve_static_compressed()
c.ServerApp.tornado_settings = {"compress_response": True}   # a plain dict: the hub adds its own

c.ServerApp.jpserver_extensions = {"voila": True}
c.ServerApp.terminals_enabled = False        # the app needs no shell; a student gets none
c.VoilaConfiguration.template = "archistat"  # found on JUPYTER_PATH (share/jupyter of the project)
c.VoilaConfiguration.strip_sources = True
c.VoilaConfiguration.show_tracebacks = False
# A closed page's kernel is left behind (its shutdown request lacks the _xsrf argument,
# voila#1458; under the hub's cookie login the XSRF check stays on): cull kernels that are
# idle and have no page connected. An open idle page keeps its kernel (cull_connected False);
# the hub's idle culler stops the whole server later.
c.MappingKernelManager.cull_idle_timeout = 300
c.MappingKernelManager.cull_interval = 60
