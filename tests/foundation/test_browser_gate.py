"""Without Chromium the browser tests skip and say how to get it; under CI=true they fail instead."""
import importlib.util
import pathlib

import pytest

spec = importlib.util.spec_from_file_location(
    "browser_conftest", pathlib.Path(__file__).resolve().parents[1] / "browser" / "conftest.py")
gate = importlib.util.module_from_spec(spec)
spec.loader.exec_module(gate)
from tests import chromium  # noqa: E402  (where the browser is looked for)


def test_missing_browser_skips_with_instructions(monkeypatch):
    monkeypatch.setattr(chromium, "chromium_path", lambda: None)
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="apt-get install chromium"):
        gate.require_browser()


def test_missing_browser_fails_under_ci(monkeypatch):
    monkeypatch.setattr(chromium, "chromium_path", lambda: None)
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI=true"):
        gate.require_browser()


def test_present_browser_is_used(monkeypatch):
    monkeypatch.setattr(chromium, "chromium_path", lambda: "/usr/bin/chromium")
    monkeypatch.setenv("CI", "true")
    assert gate.require_browser() == "/usr/bin/chromium"
