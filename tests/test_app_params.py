"""The Params tab driven from Python (no browser): a refused value leaves the session
working, and typed numbers are taken at full precision, never rounded."""

import time

import pytest
import trajeval_viz.data
from trajeval_viz_app.fmt import as_typed
from trajeval_viz_app.panels import parameters

DATA = trajeval_viz.data.DATA_DIR


@pytest.fixture(autouse=True)
def quick_refusal(monkeypatch):
    """A half-typed value is refused 0.05 s after it was typed (not 1 s)."""
    monkeypatch.setattr(parameters, "REJECT_AFTER", 0.05)


def wait_for(fn, timeout=5.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if fn():
            return True
        time.sleep(0.02)
    return False


def test_a_refused_value_does_not_freeze_the_session(app, seen):
    q = app.s.evaluation.q
    app.params.ttc.value = "-3"
    assert wait_for(lambda: seen)
    assert seen == [("Value refused", "TTC threshold: must be >= 0, got -3.0 (kept 1.5)")]
    assert app.params.ttc.value == "1.5"  # the field back to the last accepted value
    assert app.s.params.ttc_th == 1.5 and app.s.evaluation.q == q
    app.params.ttc.value = "2"  # the next valid value is accepted
    assert app.s.params.ttc_th == 2.0 and app.s.evaluation.params.ttc_th == 2.0
    app.params.d_safe.value = 1.0
    app.params.w1.value = "3"
    assert app.s.evaluation.params.d_safe == 1.0 and app.s.evaluation.params.w1 == 3.0
    assert len(seen) == 1  # one message, not one per later change
    assert "TTC threshold 2" in app.readout.state.content


def test_a_text_field_refuses_a_bad_value_once_it_stays(app, seen):
    app.params.w2.value = "-1"
    assert app.s.params.w2 == 1.0
    assert wait_for(lambda: seen)
    assert seen == [("Value refused", "w2: must be >= 0, got -1.0 (kept 1)")]
    assert app.params.w2.value == "1"
    app.params.beta_m.value = "abc"
    assert wait_for(lambda: len(seen) == 2)
    assert seen[-1] == ("Value refused", "β M: not a number: 'abc' (kept 1)")
    assert app.params.beta_m.value == "1"


def test_a_half_typed_value_is_not_refused_when_typing_goes_on(app, seen):
    app.params.beta_p.value = "0"  # on the way to 0.5: not acceptable (> 0), held
    app.params.beta_p.value = "0."
    app.params.beta_p.value = "0.5"
    assert app.s.params.beta.p == 0.5
    app.params.w1.value = "1e"  # on the way to 1e12
    app.params.w1.value = "1e12"
    app.params.ttc.value = "2e"  # on the way to 2e-1
    app.params.ttc.value = "2e-"
    app.params.ttc.value = "2e-1"
    assert app.params.held == set()  # no refusal pending
    time.sleep(4 * parameters.REJECT_AFTER)  # past the hold
    assert seen == [] and app.params.held == set()
    assert app.s.params.w1 == 1e12 and app.params.w1.value == "1e12"
    assert app.s.params.ttc_th == 0.2 and app.params.ttc.value == "2e-1"


@pytest.mark.parametrize(
    ("control", "text", "key", "value"),
    [
        ("w2", "0.01", "w2", 0.01),
        ("w2", "0.05", "w2", 0.05),
        ("w1", "0.25", "w1", 0.25),
        ("w1", "1e12", "w1", 1e12),
        ("tau_long", "1.2345678", "tau_long", 1.2345678),
        ("beta_m", "2.5e-3", "beta.M", 2.5e-3),
        ("length", "4.123", "length", 4.123),
        ("ttc", "1.2345678", "ttc_th", 1.2345678),
        ("d_safe", "2.5e-1", "d_safe", 0.25),
    ],
)
def test_typed_numbers_are_taken_at_full_precision(app, seen, control, text, key, value):
    getattr(app.params, control).value = text
    p = app.s.evaluation.params
    head, _, sub = key.partition(".")
    got = getattr(getattr(p, head), sub) if sub else getattr(p, head)
    assert got == value and seen == []
    assert getattr(app.params, control).value == text  # never rewritten


def test_ttc_and_d_safe_beyond_their_bounds_are_refused_naming_the_control(app, seen):
    app.params.d_safe.value = "1e9"
    assert app.s.params.d_safe == 0.5 and app.params.held == {"d_safe"}
    assert wait_for(lambda: seen)
    assert seen == [
        (
            "Value refused",
            "d_safe: must be at most 100 m (a margin wider than a road scene), got 1e+09 "
            "(kept 0.5)",
        )
    ]
    assert app.params.d_safe.value == "0.5" and app.s.params.d_safe == 0.5
    app.params.ttc.value = "61"
    assert wait_for(lambda: len(seen) == 2)
    assert seen[-1][1].startswith("TTC threshold: must be at most 60 s")


def test_a_slider_refuses_what_is_beyond_it(app, seen):
    app.params.samples.value = 1024  # a valid N, beyond the slider's 8-512
    assert app.s.params.samples == 64 and app.params.samples.value == 64
    assert seen == [("Value refused", "Samples N: 1024 is outside this slider's 8–512 (kept 64)")]


def test_a_session_value_is_shown_in_its_field_as_typed(app):
    app.s.changes = {"ttc_th": 8.0, "d_safe": 0.125}
    app.s.recompute()
    app.sync()
    assert app.params.ttc.value == "8" and app.params.d_safe.value == "0.125"


def test_values_are_shown_as_typed():
    assert [as_typed(v) for v in (1.0, 0.05, 1e12, 1e22, 2.5e-3, 7)] == [
        "1", "0.05", "1e+12", "1e+22", "0.0025", "7",
    ]  # fmt: skip
