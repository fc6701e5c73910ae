"""Fixtures shared by every test folder.

Playwright's sync API runs an event loop of its own, and a second ``sync_playwright()`` while
one is open fails ("using Playwright Sync API inside the asyncio loop"); the browser tests of
``tests/browser`` and the hub's browser test in ``tests/deploy`` therefore share one instance.
"""
import pytest


@pytest.fixture(scope="session")
def playwright_session():
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        yield p
