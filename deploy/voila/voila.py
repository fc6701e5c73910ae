"""Voila's Python configuration for `make run` (found through JUPYTER_CONFIG_PATH, set by the
Makefile; voila.json at the top holds the rest): what the server does to spend less CPU per page
when a class arrives at once, and fewer bytes per visit. lib/serving.py says what and why.

It lives here, not beside voila.json, because a ``voila.py`` at the top of the project would be
imported as the ``voila`` package wherever the project is on ``sys.path``.
"""
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.append(str(ROOT))
from lib.serving import (  # noqa: E402
    ServedKernelSpecManager, compress_dynamic_responses, serve_static_compressed, share_compiled_templates)

c = get_config()  # noqa: F821 (provided by the config loader)
c.VoilaConfiguration.kernel_spec_manager_class = ServedKernelSpecManager
share_compiled_templates()
# Static files gzipped (precompressed at install) and ?v= files cached for a year; the page too.
serve_static_compressed()
compress_dynamic_responses()
