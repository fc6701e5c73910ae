"""The examples in the solver's docstrings are exact answers: run them."""
import doctest
import importlib

import pytest


@pytest.mark.parametrize("name", ["fill", "layout", "partition"])
def test_docstring_examples(name):
    module = importlib.import_module(f"lib.solvers.precast.{name}")
    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0
