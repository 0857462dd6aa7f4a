"""Debian's Chromium for the browser tests: where it is, its headless flags, and
the mark of a test that needs it (never ``playwright install``).

Without Chromium a ``needs_chromium`` test skips with the reason; with
``TRAJEVAL_REQUIRE_CHROMIUM=1`` (set by ``tests/conftest.py`` when ``CI`` is set,
as ``.ci/run`` does) it fails, so a CI run cannot pass without its browser tests.
"""

import os
import shutil

import pytest

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
]
needs_chromium = pytest.mark.chromium  # handled by tests/conftest.py (missing_reason)


def required() -> bool:
    """Whether a missing Chromium is a failure (CI) rather than a skip."""
    return os.environ.get("TRAJEVAL_REQUIRE_CHROMIUM", "0").strip() not in ("", "0")


def missing_reason() -> str | None:
    """None when Chromium is installed, else why a browser test cannot run
    ("required: ..." when its absence is a failure)."""
    if shutil.which("chromium") is not None:
        return None
    reason = "needs Debian's chromium (apt-get install chromium)"
    if required():
        return f"required: {reason} (TRAJEVAL_REQUIRE_CHROMIUM=1, set on CI; 0 to skip)"
    return reason
