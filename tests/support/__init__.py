"""Plain helpers and data shared by the test modules (the fixtures are in ``tests/conftest.py``).

``tests/`` has no ``__init__.py``, so pytest's default (prepend) import mode puts it on ``sys.path`` when it imports
``conftest.py`` and the test modules: they import these as ``from support.closed_forms import arai_M``.
"""
