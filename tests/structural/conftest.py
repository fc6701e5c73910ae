"""Fixtures of the Structure tests."""
import pytest

from lib.model import Building
from structural_helpers import EXAMPLES


@pytest.fixture(scope="session")
def examples():
    return {p.stem: Building.from_json(p.read_text()) for p in EXAMPLES}
