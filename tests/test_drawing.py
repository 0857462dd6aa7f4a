"""trajeval_viz/drawing.py: the dashes of a dashed line against their closed form."""

import numpy as np
import pytest

from trajeval_viz.drawing import dashes


def _length(piece: np.ndarray) -> float:
    return float(np.hypot(*np.diff(piece, axis=0).T).sum())


@pytest.mark.parametrize("total", [0.5, 2.0, 7.3, 10.0, 33.33])
def test_dashes_of_a_straight_line_cover_on_of_every_period(total):
    on, off = 2.0, 1.5
    xy = np.array([[0.0, 0.0], [total * 0.6, total * 0.8]])
    pieces = dashes(xy, on, off)
    full, rest = divmod(total, on + off)
    expected = full * on + min(rest, on)
    assert sum(_length(p) for p in pieces) == pytest.approx(expected)
    starts = [float(np.hypot(*p[0])) for p in pieces]
    np.testing.assert_allclose(starts, np.arange(len(pieces)) * (on + off), atol=1e-9)


def test_a_dash_follows_the_bend_of_the_line():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 5.0]])  # 6 m with a right angle at 1 m
    first = dashes(xy, 2.0, 1.0)[0]
    assert _length(first) == pytest.approx(2.0)
    np.testing.assert_allclose(first, [[0, 0], [1, 0], [1, 1]], atol=1e-12)
    assert dashes(xy[:1], 2.0, 1.0) == []
