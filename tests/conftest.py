"""Session set-up shared by every test file.

Hypothesis keeps its caches (the example database, ``unicode_data``, ``constants``) in
``.hypothesis/`` under the working folder; the tests point it at a temporary folder,
removed at the end of the session, so that a test run writes nothing into the checkout.
"""

import os
import shutil
import tempfile

_HYPOTHESIS_HOME = None


def pytest_configure(config):
    global _HYPOTHESIS_HOME
    if "HYPOTHESIS_STORAGE_DIRECTORY" not in os.environ:
        _HYPOTHESIS_HOME = tempfile.mkdtemp(prefix="moth-hypothesis-")
        os.environ["HYPOTHESIS_STORAGE_DIRECTORY"] = _HYPOTHESIS_HOME


def pytest_unconfigure(config):
    if _HYPOTHESIS_HOME is not None:
        shutil.rmtree(_HYPOTHESIS_HOME, ignore_errors=True)
