"""The examples in lib.teach's docstrings give the answers they show."""
import doctest
import importlib

import pytest

MODULES = ["lib.teach", "lib.teach.checks", "lib.teach.catalog", "lib.teach.authoring", "lib.teach.submissions",
           "lib.teach.gallery"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0 and result.failed == 0
