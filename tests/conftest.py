"""Root of the test suite.

Its presence is what makes the shared kit importable: pytest (default ``prepend`` import mode)
puts the directory of a root ``conftest.py`` that is not inside a package, here ``tests/``, at the
front of ``sys.path``, so ``import fixtures`` finds ``tests/fixtures/`` from every test module and
from the worker processes they start (which inherit the path). No test edits ``sys.path`` itself.
"""
