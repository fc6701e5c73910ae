"""The docstring examples of the solver modules are exact answers; run them."""
import doctest
import importlib

import pytest


@pytest.mark.parametrize("name", ["segment", "raster", "matching", "vector", "trim", "linework", "topology", "regions"])
def test_docstring_examples(name):
    mod = importlib.import_module(f"lib.solvers.irregular.{name}")
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0
    assert result.failed == 0
