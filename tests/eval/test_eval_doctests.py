import doctest
import importlib

import pytest


@pytest.mark.parametrize("name", ["metrics", "paired", "worlds"])
def test_docstring_examples_run(name):
    module = importlib.import_module(f"procompnav.eval.{name}")
    failures, tried = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert tried > 0 and failures == 0
