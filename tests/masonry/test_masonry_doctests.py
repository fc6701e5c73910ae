"""The docstring examples of the masonry package are exact answers: run them."""
import doctest
import importlib

import pytest

MODULES = ["analysis", "geometry", "make", "reshape", "tilt", "__init__"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module("lib.solvers.masonry" + ("" if name == "__init__" else "." + name))
    result = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
