"""The examples in the solver's docstrings give the answers they show."""
import doctest
import importlib

import pytest

MODULES = ["lib.solvers.structural", "lib.solvers.structural.loads", "lib.solvers.structural.rules",
           "lib.solvers.structural.grid", "lib.solvers.structural.optimize", "lib.solvers.structural.fe"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0 and result.failed == 0
