"""What cannot run here, checked as far as it can be: the hub's configuration loads in JupyterHub
for each way of logging in, its settings are real traits, the single-user server's configuration
names real traits, the Helm values name only keys the Zero to JupyterHub chart defines, and the
Dockerfile builds from files that exist."""
import json
import os
import pathlib
import re
import subprocess
import sys

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[2]
HUB_CONFIG = ROOT / "deploy" / "jupyterhub" / "jupyterhub_config.py"
SERVER_CONFIG = ROOT / "deploy" / "jupyterhub" / "jupyter_server_config.py"
VALUES = ROOT / "deploy" / "kubernetes" / "values.yaml"
KEYS = pathlib.Path(__file__).with_name("data") / "z2jh_values_keys.txt"
JUPYTERHUB = pathlib.Path(sys.executable).with_name("jupyterhub")

AUTH_ENV = {
    "tmp": {},
    "dummy": {"ARCHISTAT_HUB_DUMMY_PASSWORD": "class-test-password"},
    "lti": {"LTI13_ISSUER": "https://lms.example.org", "LTI13_AUTHORIZE_URL": "https://lms.example.org/auth",
            "LTI13_JWKS_ENDPOINT": "https://lms.example.org/jwks", "LTI13_CLIENT_ID": "archistat-course"},
}
AUTH_CLASS = {"tmp": "tmpauthenticator.TmpAuthenticator",
              "dummy": "jupyterhub.authenticators.shared.SharedPasswordAuthenticator",
              "lti": "ltiauthenticator.lti13.auth.LTI13Authenticator"}


def hub_env(auth, tmp_path, **extra):
    return dict(os.environ, ARCHISTAT_HUB_AUTH=auth, ARCHISTAT_HUB_STATE=str(tmp_path), **AUTH_ENV[auth], **extra)


@pytest.mark.parametrize("auth", ["tmp", "dummy", "lti"])
def test_jupyterhub_loads_the_config_and_resolves_its_classes(auth, tmp_path):
    """`jupyterhub --show-config-json` initialises the hub (database, roles, services, the
    authenticator and spawner classes) from the file and prints the loaded configuration."""
    out = subprocess.run([str(JUPYTERHUB), "-f", str(HUB_CONFIG), "--show-config-json"], cwd=tmp_path,
                         env=hub_env(auth, tmp_path), capture_output=True, text=True, timeout=180)
    assert out.returncode == 0, out.stderr[-3000:]
    assert f"Using Authenticator: {AUTH_CLASS[auth]}" in out.stderr
    assert "Using Spawner: jupyterhub.spawner.SimpleLocalProcessSpawner" in out.stderr
    cfg = json.loads(out.stdout)
    assert cfg["Spawner"]["default_url"] == "/voila/render/app.ipynb"
    assert cfg["JupyterHub"]["ip"] == "127.0.0.1"
    (culler,) = cfg["JupyterHub"]["services"]
    assert culler["name"] == "idle-culler" and culler["command"][1:3] == ["-m", "jupyterhub_idle_culler"]
    assert "--timeout=900" in culler["command"]
    assert ("--cull-users" in culler["command"]) == (auth == "tmp")
    (role,) = cfg["JupyterHub"]["load_roles"]
    assert role["services"] == ["idle-culler"] and "delete:servers" in role["scopes"]
    assert cfg["Spawner"]["mem_limit"] == "1G" and cfg["Spawner"]["cpu_limit"] == 1.0
    proxy = pathlib.Path(cfg["ConfigurableHTTPProxy"]["command"][0])
    assert proxy == ROOT / "deploy/jupyterhub/node_modules/.bin/configurable-http-proxy"


def test_every_hub_setting_is_a_trait_of_its_class(tmp_path):
    """A misspelt setting is silently ignored by traitlets: check each against the class."""
    from traitlets.config.loader import PyFileConfigLoader
    from jupyterhub.app import JupyterHub
    from jupyterhub.auth import Authenticator
    from jupyterhub.authenticators.shared import SharedPasswordAuthenticator
    from jupyterhub.proxy import ConfigurableHTTPProxy
    from jupyterhub.spawner import SimpleLocalProcessSpawner, Spawner
    from ltiauthenticator.lti13.auth import LTI13Authenticator
    from tmpauthenticator import TmpAuthenticator
    classes = {c.__name__: c for c in (JupyterHub, Authenticator, SharedPasswordAuthenticator, ConfigurableHTTPProxy,
                                       Spawner, SimpleLocalProcessSpawner, LTI13Authenticator, TmpAuthenticator)}
    for auth in AUTH_ENV:
        env = hub_env(auth, tmp_path)
        saved = dict(os.environ)
        os.environ.update(env)
        try:
            cfg = PyFileConfigLoader(HUB_CONFIG.name, path=str(HUB_CONFIG.parent)).load_config()
        finally:
            os.environ.clear()
            os.environ.update(saved)
        for section, values in cfg.items():
            assert section in classes, f"{auth}: unexpected config section {section}"
            traits = classes[section].class_trait_names(config=True)
            for key in values:
                assert key in traits, f"{auth}: {section}.{key} is not a setting of {section}"


def test_single_user_server_settings_are_traits_of_their_classes():
    from traitlets.config.loader import PyFileConfigLoader
    from jupyter_server.serverapp import ServerApp
    from jupyter_server.services.kernels.kernelmanager import MappingKernelManager
    from voila.configuration import VoilaConfiguration
    classes = {"ServerApp": ServerApp, "MappingKernelManager": MappingKernelManager,
               "VoilaConfiguration": VoilaConfiguration}
    cfg = PyFileConfigLoader(SERVER_CONFIG.name, path=str(SERVER_CONFIG.parent)).load_config()
    for section, values in cfg.items():
        traits = classes[section].class_trait_names(config=True)
        for key in values:
            assert key in traits, f"{section}.{key} is not a setting of {section}"
    assert cfg.ServerApp.jpserver_extensions == {"voila": True}
    assert cfg.VoilaConfiguration.template == "archistat"
    assert (ROOT / "share/jupyter/voila/templates/archistat").is_dir()


def test_dummy_authenticator_is_refused_off_localhost(tmp_path):
    out = subprocess.run([str(JUPYTERHUB), "-f", str(HUB_CONFIG), "--show-config-json"], cwd=tmp_path,
                         env=hub_env("dummy", tmp_path, ARCHISTAT_HUB_IP="0.0.0.0"), capture_output=True, text=True,
                         timeout=180)
    assert out.returncode != 0 and "for tests on 127.0.0.1 only" in out.stderr


def leaf_paths(node, prefix=""):
    if isinstance(node, dict) and node:
        for k, v in node.items():
            yield from leaf_paths(v, f"{prefix}.{k}" if prefix else str(k))
    else:
        yield prefix


def test_helm_values_name_only_keys_the_chart_defines():
    values = yaml.safe_load(VALUES.read_text())
    known = [line.strip() for line in KEYS.read_text().splitlines() if line.strip() and not line.startswith("#")]
    exact = {k for k in known if not k.endswith(".*")}
    passthrough = tuple(k[:-1] for k in known if k.endswith(".*"))
    unknown = [p for p in leaf_paths(values) if p not in exact and not p.startswith(passthrough)]
    assert unknown == [], f"keys the chart's values.schema.yaml does not define: {unknown}"


def test_helm_values_have_the_types_the_chart_schema_asks_for():
    """Enumerations and types from values.schema.yaml for the keys used, and the app's settings."""
    v = yaml.safe_load(VALUES.read_text())
    su = v["singleuser"]
    assert su["defaultUrl"] == "/voila/render/app.ipynb"
    assert su["storage"]["type"] in ("dynamic", "static", "none")
    assert v["proxy"]["service"]["type"] in ("ClusterIP", "NodePort", "LoadBalancer", "ExternalName")
    assert su["image"]["pullPolicy"] in (None, "", "IfNotPresent", "Always", "Never")
    assert isinstance(su["image"]["name"], str) and isinstance(su["image"]["tag"], str)
    for key in ("limit", "guarantee"):
        assert isinstance(su["cpu"][key], (int, float))
        assert re.fullmatch(r"\d+(\.\d+)?[KMGT]i?", str(su["memory"][key])), su["memory"][key]
    assert all(isinstance(v["cull"][k], int) for k in ("timeout", "every"))
    assert all(isinstance(v["cull"][k], bool) for k in ("enabled", "users"))
    assert isinstance(v["scheduling"]["userPlaceholder"]["replicas"], int)
    assert v["scheduling"]["userPlaceholder"]["enabled"] and v["scheduling"]["podPriority"]["enabled"]
    assert v["hub"]["config"]["JupyterHub"]["authenticator_class"] == "tmp"


def test_dockerfile_copies_files_that_exist_and_installs_the_pinned_requirements():
    text = (ROOT / "deploy" / "Dockerfile").read_text()
    for src in re.findall(r"^COPY\s+(?:--\S+\s+)*(\S+)\s+\S+\s*$", text, re.M):
        assert (ROOT / src).exists(), f"COPY {src}: no such file in the repository"
    assert "requirements.txt" in text and "deploy/requirements-hub.txt" in text
    assert "/etc/jupyter/jupyter_server_config.py" in text
    assert re.search(r"^FROM python:3\.11", text, re.M)
