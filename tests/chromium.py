"""Debian's Chromium for the browser tests (tests/browser, the hub's test in tests/deploy) and the
benchmarks: where it is, the flags it runs with, and what a test does without it.

Without Chromium a browser test skips and says how to get it, except under ``CI=true``, where
a missing browser is a failure: CI must never pass by skipping.
"""
from __future__ import annotations

import os
import shutil

import pytest

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def chromium_path() -> str | None:
    for candidate in (os.environ.get("CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium")):
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    return None


def require_chromium(purpose: str) -> str:
    """Chromium's path, or a skip (a failure under CI=true) that says how to install it."""
    path = chromium_path()
    if path is None:
        reason = ("Chromium not found: install Debian's chromium (`sudo apt-get install chromium`, or run "
                  f"`make test` as root, which installs it) to run {purpose}")
        if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
            pytest.fail(f"CI=true and {reason}")
        pytest.skip(reason)
    return path
