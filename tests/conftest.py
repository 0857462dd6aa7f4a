"""Test set-up: hypothesis profiles, and what a missing ../shared/data means.

hypothesis profiles (``HYPOTHESIS_PROFILE``, default ``ci``):

- ``ci``: derandomized (a fixed example sequence, so a failure reproduces on
  every run and on every machine), ``max_examples=200`` per property, no
  deadline (a shared 2-core machine has no stable timings). About 20 s for all
  the property tests together.
- ``dev``: random examples, ``max_examples=2000``, to explore more before a
  change lands: ``HYPOTHESIS_PROFILE=dev python -m pytest tests/test_exact.py``.
  A failure prints its ``@reproduce_failure`` blob.

Reference data (``tests/shared_data.py``): the tests marked ``needs_av2`` /
``needs_interaction`` skip, with the reason, when ``../shared/data`` is absent;
with ``TRAJEVAL_REQUIRE_SHARED=1``, or on CI (``CI`` set and not ``0``/``false``
before this file runs, as ``.ci/run`` does) they *fail* instead, so CI never
passes silently without them. ``TRAJEVAL_REQUIRE_SHARED=0`` skips even on CI.
The browser tests (``needs_chromium``, ``chromium.py``) do the same without
Debian's Chromium, by ``TRAJEVAL_REQUIRE_CHROMIUM``.

The app's fixtures: ``app`` (the debugger on the bundled default scenario, auto
re-optimize off), ``open_app`` (opens more: another scenario, auto on; each is
closed when the test ends; ``open_module_app`` when the module ends) and
``browser`` (one headless Chromium per module, see ``chromium.py``).
"""

import os
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings
from hypothesis.database import DirectoryBasedExampleDatabase

_ci = os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")
os.environ.setdefault("TRAJEVAL_REQUIRE_SHARED", "1" if _ci else "0")
os.environ.setdefault("TRAJEVAL_REQUIRE_CHROMIUM", "1" if _ci else "0")
os.environ.setdefault("CI", "1")  # keeps rerun's analytics off in every test
sys.path.insert(0, str(Path(__file__).parent))

_QUIET = [HealthCheck.too_slow, HealthCheck.filter_too_much]
# every setting that matters is explicit: on CI hypothesis would otherwise start
# from its own built-in "ci" profile (derandomized, no database)
settings.register_profile(
    "ci",
    derandomize=True,
    database=None,
    max_examples=200,
    deadline=None,
    print_blob=True,
    suppress_health_check=_QUIET,
)
settings.register_profile(
    "dev",
    derandomize=False,
    database=DirectoryBasedExampleDatabase(Path(__file__).parents[1] / ".hypothesis" / "examples"),
    max_examples=2000,
    deadline=None,
    print_blob=True,
    suppress_health_check=_QUIET,
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "shared_data(path, reason): needs a file of ../shared/data; skips without it, "
        "fails without it when TRAJEVAL_REQUIRE_SHARED=1 (CI)",
    )
    config.addinivalue_line(
        "markers",
        "chromium: needs Debian's chromium; skips without it, fails without it when "
        "TRAJEVAL_REQUIRE_CHROMIUM=1 (CI)",
    )


def pytest_runtest_setup(item):
    from shared_data import missing_reason

    reasons = [missing_reason(*mark.args) for mark in item.iter_markers("shared_data")]
    if item.get_closest_marker("chromium") is not None:
        from chromium import missing_reason as no_chromium

        reasons.append(no_chromium())
    for reason in reasons:
        if reason and reason.startswith("required"):
            pytest.fail(reason, pytrace=False)
        if reason:
            pytest.skip(reason)


def _apps():
    """A function opening debuggers (``scenario``: a path, a name or a Session, the
    bundled default if None; ``auto``: the auto re-optimize switch, None: the
    app's own rule), then, resumed, closing those still open."""
    from trajeval_viz.data import DEFAULT_SCENARIO
    from trajeval_viz_app import DebuggerApp, Session

    opened = []

    def open_app(scenario=None, auto: bool | None = False):
        if not isinstance(scenario, Session):
            scenario = Session.open(DEFAULT_SCENARIO if scenario is None else scenario)
        a = DebuggerApp(
            scenario,
            host="127.0.0.1",
            port=0,
            auto_reoptimize=auto,
        )
        opened.append(a)
        return a

    yield open_app
    for a in opened:
        if not a.closed.is_set():
            a.close()


@pytest.fixture()
def open_app():
    yield from _apps()


@pytest.fixture(scope="module")
def open_module_app():
    yield from _apps()


@pytest.fixture()
def app(open_app):
    return open_app()


@pytest.fixture(scope="module")
def browser():
    from chromium import ARGS, CHROMIUM
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture()
def seen(app, monkeypatch):
    """The (title, body) of every notification the app sends, in order."""
    out = []
    monkeypatch.setattr(
        app, "notify", lambda title, body, color="blue", client=None: out.append((title, body))
    )
    return out
