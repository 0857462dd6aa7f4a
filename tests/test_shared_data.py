"""Without ../shared/data the reference-data tests skip on a user's machine and fail
on CI (tests/conftest.py, tests/shared_data.py); so do the browser tests without
Chromium (tests/chromium.py)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_marked_test(tmp_path, **env) -> subprocess.CompletedProcess:
    test = tmp_path / "test_uses_av2.py"
    test.write_text(
        "from shared_data import needs_av2\n\n\n@needs_av2\ndef test_reads_av2():\n    pass\n"
    )
    base = {k: v for k, v in os.environ.items() if k not in ("CI", "TRAJEVAL_REQUIRE_SHARED")}
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", test.name],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**base, "TRAJEVAL_DATA": str(tmp_path / "nowhere"), **env},
    )


def _conftest_copy(tmp_path):
    """The test file beside a copy of tests/conftest.py and shared_data.py."""
    for name in ("conftest.py", "shared_data.py"):
        (tmp_path / name).write_text((ROOT / "tests" / name).read_text())


@pytest.mark.parametrize(
    "env, outcome",
    [
        ({}, "1 skipped"),
        ({"CI": "0"}, "1 skipped"),
        ({"CI": "true"}, "1 error"),
        ({"TRAJEVAL_REQUIRE_SHARED": "1"}, "1 error"),
        ({"CI": "true", "TRAJEVAL_REQUIRE_SHARED": "0"}, "1 skipped"),
    ],
)
def test_missing_reference_data_skips_locally_and_fails_on_ci(tmp_path, env, outcome):
    _conftest_copy(tmp_path)
    out = run_marked_test(tmp_path, **env)
    assert outcome in out.stdout, out.stdout + out.stderr
    where = f"Argoverse 2 reference data (in {tmp_path / 'nowhere' / 'av2'}) not found"
    assert where in out.stdout  # the reason, either way
    assert (out.returncode != 0) == ("error" in outcome)  # an error in setup fails the run
    if "error" in outcome:
        assert "required:" in out.stdout and "TRAJEVAL_REQUIRE_SHARED=1" in out.stdout


@pytest.mark.parametrize(
    "env, outcome",
    [
        ({}, "1 skipped"),
        ({"CI": "true"}, "1 error"),
        ({"TRAJEVAL_REQUIRE_CHROMIUM": "1"}, "1 error"),
        ({"CI": "true", "TRAJEVAL_REQUIRE_CHROMIUM": "0"}, "1 skipped"),
    ],
)
def test_a_missing_chromium_skips_locally_and_fails_on_ci(tmp_path, env, outcome):
    """The browser tests' mark (tests/chromium.py) as the reference data's."""
    for name in ("conftest.py", "shared_data.py", "chromium.py"):
        (tmp_path / name).write_text((ROOT / "tests" / name).read_text())
    test = tmp_path / "test_uses_chromium.py"
    test.write_text(
        "from chromium import needs_chromium\n\n\n@needs_chromium\ndef test_opens_a_page():\n"
        "    pass\n"
    )
    base = {k: v for k, v in os.environ.items() if not k.startswith(("CI", "TRAJEVAL_REQUIRE"))}
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", test.name],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**base, "PATH": str(tmp_path), **env},  # no chromium on it
    )
    assert outcome in out.stdout, out.stdout + out.stderr
    assert "needs Debian's chromium" in out.stdout  # the reason, either way
    assert (out.returncode != 0) == ("error" in outcome)
    if "error" in outcome:
        assert "required:" in out.stdout and "TRAJEVAL_REQUIRE_CHROMIUM=1" in out.stdout
