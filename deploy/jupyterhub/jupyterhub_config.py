"""JupyterHub for a class: every user's server opens Archistat through Voila.

Started by ``make hub PORT=8000`` on 127.0.0.1 with a local spawner (a try-out on one machine,
and the tests); on Kubernetes, Zero to JupyterHub (``deploy/kubernetes/values.yaml``) sets the
same things in its own configuration. Everything that changes between uses comes from the
environment:

``ARCHISTAT_HUB_AUTH``
    ``tmp`` (default): an anonymous public demo, every visitor a new temporary user
    (jupyterhub-tmpauthenticator); ``lti``: students arriving from a course in an LMS (Moodle,
    Canvas, Blackboard) by LTI 1.3 (jupyterhub-ltiauthenticator; see deploy/README.md);
    ``dummy``: any user name with one shared password, for the tests only (refused unless the
    hub listens on 127.0.0.1).
``ARCHISTAT_HUB_IP``, ``ARCHISTAT_HUB_PORT``
    Where the proxy listens (127.0.0.1:8000). The hub's API and the proxy's API take the next
    two ports unless ``ARCHISTAT_HUB_API_PORT`` / ``ARCHISTAT_PROXY_API_PORT`` say otherwise.
``ARCHISTAT_HUB_STATE``
    Folder of the hub's database, cookie secret and the users' folders (deploy/jupyterhub/run).
``ARCHISTAT_HUB_CULL_S``
    Idle time after which a user's server is stopped (900 s), by jupyterhub-idle-culler.
``ARCHISTAT_HUB_MEM``, ``ARCHISTAT_HUB_CPU``, ``ARCHISTAT_HUB_MAX_SERVERS``
    Per-user memory and CPU limits (1G, 1.0) and the number of servers running at once (40).
"""
import os
import pathlib
import shutil
import sys

c = get_config()  # noqa: F821 (provided by JupyterHub's config loader)

ROOT = pathlib.Path(__file__).resolve().parents[2]
HERE = ROOT / "deploy" / "jupyterhub"
BIN = pathlib.Path(sys.executable).parent          # the project's environment (make install)
STATE = pathlib.Path(os.environ.get("ARCHISTAT_HUB_STATE", HERE / "run")).resolve()
STATE.mkdir(parents=True, exist_ok=True)

AUTH = os.environ.get("ARCHISTAT_HUB_AUTH", "tmp")
IP = os.environ.get("ARCHISTAT_HUB_IP", "127.0.0.1")
PORT = int(os.environ.get("ARCHISTAT_HUB_PORT", "8000"))
HUB_API_PORT = int(os.environ.get("ARCHISTAT_HUB_API_PORT", PORT + 1))
PROXY_API_PORT = int(os.environ.get("ARCHISTAT_PROXY_API_PORT", PORT + 2))
CULL_S = int(os.environ.get("ARCHISTAT_HUB_CULL_S", "900"))
APP_URL = "/voila/render/app.ipynb"

# ---- the hub and its proxy ------------------------------------------------------------------
c.JupyterHub.ip = IP
c.JupyterHub.port = PORT
c.JupyterHub.hub_ip = "127.0.0.1"
c.JupyterHub.hub_port = HUB_API_PORT
c.JupyterHub.db_url = f"sqlite:///{STATE / 'jupyterhub.sqlite'}"
c.JupyterHub.cookie_secret_file = str(STATE / "jupyterhub_cookie_secret")
c.JupyterHub.pid_file = str(STATE / "jupyterhub.pid")
# configurable-http-proxy from npm, pinned by deploy/jupyterhub/package-lock.json (`npm ci`).
c.ConfigurableHTTPProxy.command = [str(HERE / "node_modules" / ".bin" / "configurable-http-proxy")]
c.ConfigurableHTTPProxy.api_url = f"http://127.0.0.1:{PROXY_API_PORT}"
c.ConfigurableHTTPProxy.pid_file = str(STATE / "jupyterhub-proxy.pid")
# A class that arrives at once: start everyone's server, but keep a small machine alive.
c.JupyterHub.active_server_limit = int(os.environ.get("ARCHISTAT_HUB_MAX_SERVERS", "40"))
c.JupyterHub.concurrent_spawn_limit = 20
# Straight from the login to the app (no hub home page in between).
c.JupyterHub.default_url = "/hub/spawn"

# ---- every user's server: Jupyter Server with Voila as its extension, opening the app -----
# Running `voila` itself as the spawner's command would bypass the hub's login; the
# single-user server keeps the hub's OAuth in front of Voila's pages.
c.Spawner.cmd = [str(BIN / "jupyterhub-singleuser")]
c.Spawner.default_url = APP_URL
# Voila as the server's extension, its template and kernel culling: jupyter_server_config.py
# beside this file (the Docker image copies the same file to /etc/jupyter).
c.Spawner.args = [f"--config={HERE / 'jupyter_server_config.py'}"]
if os.geteuid() == 0:
    # Containers and CI often run as root; Jupyter Server refuses that unless told.
    c.Spawner.args.append("--ServerApp.allow_root=True")
c.Spawner.environment = {
    "JUPYTER_PATH": str(ROOT / "share" / "jupyter"),   # the archistat Voila template
    "PYTHONPATH": str(ROOT),                           # `lib` for the kernels, wherever they run
    "OPENBLAS_NUM_THREADS": "1",
    # exercises: Submit writes into the class folder; its teachers see the gallery (lib/widgets/exercise_panel.py)
    "ARCHISTAT_CLASS_DIR": os.environ.get("ARCHISTAT_CLASS_DIR", str(STATE / "class")),
    "ARCHISTAT_TEACHERS": os.environ.get("ARCHISTAT_TEACHERS", ""),
}
c.Spawner.start_timeout = 120
c.Spawner.http_timeout = 60

# Per-user limits. KubeSpawner (Kubernetes) enforces them as the container's memory and CPU
# limits (the kernel is killed past mem_limit; CPU is throttled to cpu_limit). The local
# spawner below does NOT enforce them: it only passes MEM_LIMIT and CPU_LIMIT to the server's
# environment, where a usage display may show them. On one machine, enforce them with
# systemdspawner (cgroups) or the Littlest JupyterHub, which uses it.
c.Spawner.mem_limit = os.environ.get("ARCHISTAT_HUB_MEM", "1G")
c.Spawner.cpu_limit = float(os.environ.get("ARCHISTAT_HUB_CPU", "1.0"))
c.Spawner.mem_guarantee = "256M"
c.Spawner.cpu_guarantee = 0.05

# The local spawner: every user's server runs as this machine's user running the hub, in a
# folder of its own holding a copy of app.ipynb (the repository itself stays out of reach of
# the contents API). It gives NO isolation between users: a user can run code (the Jupyter
# server's kernel API is theirs) with this account's rights. Use it for a try-out and the
# tests; a public demo belongs on Kubernetes (deploy/kubernetes), one container per user.
c.JupyterHub.spawner_class = "simple"
USERS = STATE / "users"
c.SimpleLocalProcessSpawner.home_dir_template = str(USERS / "{username}")
c.Spawner.notebook_dir = str(USERS / "{username}")


def _prepare_user_folder(spawner):
    home = USERS / spawner.user.name
    home.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(ROOT / "app.ipynb", home / "app.ipynb")


c.Spawner.pre_spawn_hook = _prepare_user_folder

# ---- idle culling: a class that leaves frees the machine ------------------------------------
cull = [sys.executable, "-m", "jupyterhub_idle_culler", f"--timeout={CULL_S}", "--cull-every=60"]
if AUTH == "tmp":
    cull.append("--cull-users")      # temporary users are not coming back: forget them too
c.JupyterHub.services = [{"name": "idle-culler", "command": cull}]
c.JupyterHub.load_roles = [{
    "name": "idle-culler",
    "scopes": ["list:users", "read:users:activity", "read:servers", "delete:servers"]
              + (["admin:users"] if AUTH == "tmp" else []),
    "services": ["idle-culler"],
}]

# ---- authentication -------------------------------------------------------------------------
if AUTH == "tmp":
    # Each visitor is a new temporary user (a UUID) the moment they open the hub's URL.
    c.JupyterHub.authenticator_class = "tmp"
    c.Authenticator.allow_all = True
elif AUTH == "lti":
    # A course in an LMS: the LMS's LTI 1.3 tool registration gives these (deploy/README.md).
    c.JupyterHub.authenticator_class = "ltiauthenticator.lti13.auth.LTI13Authenticator"
    c.LTI13Authenticator.issuer = os.environ["LTI13_ISSUER"]
    c.LTI13Authenticator.authorize_url = os.environ["LTI13_AUTHORIZE_URL"]
    c.LTI13Authenticator.jwks_endpoint = os.environ["LTI13_JWKS_ENDPOINT"]
    c.LTI13Authenticator.client_id = set(os.environ["LTI13_CLIENT_ID"].split(","))
    c.LTI13Authenticator.username_key = os.environ.get("LTI13_USERNAME_KEY", "sub")
    c.Authenticator.allow_all = True     # the LMS decides who is enrolled
elif AUTH == "dummy":
    if IP != "127.0.0.1":
        raise ValueError("the dummy authenticator is for tests on 127.0.0.1 only: "
                         "use ARCHISTAT_HUB_AUTH=tmp or lti")
    # JupyterHub's testing authenticator: any user name with one shared password
    # (SharedPasswordAuthenticator replaces DummyAuthenticator's password from JupyterHub 5.3).
    c.JupyterHub.authenticator_class = "shared-password"
    c.SharedPasswordAuthenticator.user_password = os.environ["ARCHISTAT_HUB_DUMMY_PASSWORD"]
    c.Authenticator.allow_all = True
else:
    raise ValueError(f"ARCHISTAT_HUB_AUTH must be tmp, lti or dummy, got {AUTH!r}")
