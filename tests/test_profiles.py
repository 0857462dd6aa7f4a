"""The hypothesis profiles of tests/conftest.py: CI sees the same examples every run."""

import os

from hypothesis import settings


def test_the_ci_profile_is_derandomized_with_a_documented_budget():
    ci, dev = settings.get_profile("ci"), settings.get_profile("dev")
    assert ci.derandomize and ci.max_examples == 200 and ci.deadline is None
    assert not dev.derandomize and dev.max_examples == 2000
    chosen = os.environ.get("HYPOTHESIS_PROFILE", "ci")
    assert settings.default.derandomize == (chosen == "ci")
    assert settings.default.max_examples == settings.get_profile(chosen).max_examples
