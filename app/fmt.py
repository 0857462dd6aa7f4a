"""How the debugger writes numbers and ids: one precision everywhere."""

from __future__ import annotations

import html
import re

import numpy as np

from trajeval_viz.evaluation import Evaluation
from trajeval_viz.ids import ID_CHARS, short_id

from .controls import PARAM_NAMES

SIG = 4  # significant digits of every metric


def num(v: float | None, unit: str = "", sig: int = SIG, sign: bool = False) -> str:
    """``v`` with ``sig`` significant digits (plain notation from 1e-4 to 1e6), and ``unit``."""
    if v is None or not np.isfinite(v):
        return "–" if v is None else str(v)
    if abs(v) < 5e-5:  # below the last shown digit of a metric: zero, not 1.2e-06
        v = 0.0
    if v != 0 and not 1e-4 <= abs(v) < 1e6:
        text = f"{v:+.{sig - 1}e}" if sign else f"{v:.{sig - 1}e}"
    else:
        digits = max(sig - 1 - int(np.floor(np.log10(abs(v)))), 0) if v else sig - 1
        text = f"{v:+.{digits}f}" if sign else f"{v:.{digits}f}"
    text = text.replace("-", "−")
    return f"{text} {unit}" if unit else text


def nums(values: list[float], unit: str = "", sign: bool = False) -> str:
    """Values shown side by side in one cell ('0.8794, 0.8765 m/s³'), all with the
    decimals :func:`num` gives the largest: one absolute precision, so a value
    below it reads 0.000… to as many places as its neighbour, not '0.000' beside
    '0.0001129'. Where the largest needs scientific notation, each is :func:`num`."""
    finite = [abs(v) for v in values if v is not None and np.isfinite(v)]
    top = max(finite, default=0.0)
    if len(finite) < len(values) or not 1e-4 <= top < 1e6:
        text = ", ".join(num(v, sign=sign) for v in values)
    else:
        digits = max(SIG - 1 - int(np.floor(np.log10(top))), 0)
        text = ", ".join(
            "0" if v == 0 else (f"{v:+.{digits}f}" if sign else f"{v:.{digits}f}") for v in values
        )  # an exact zero is written 0, not to the neighbour's places
        text = text.replace("-", "−")
    return f"{text} {unit}" if unit else text


def param_text(key: str, value) -> str:
    """A parameter and its value in words: 'w1 100', 'check between samples on',
    'length as recorded'."""
    name = PARAM_NAMES.get(key, key)
    if isinstance(value, bool):
        return f"{name[0].lower()}{name[1:]} {'on' if value else 'off'}"
    if value is None:
        return f"{name} as recorded"
    return f"{name} {as_typed(value)}"


def changes_text(changed: dict) -> str:
    """What changed, in words: {"ttc_th": (1.5, 3.0)} -> 'TTC threshold 1.5 → 3'."""
    return ", ".join(
        f"{param_text(k, a)} → {as_typed(b)}" if not isinstance(b, bool) else param_text(k, b)
        for k, (a, b) in changed.items()
    )


def as_typed(v) -> str:
    """A value as the user would type it: every digit a number has and no more
    ("0.05", "3", "1e+22"); anything else as text."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        return str(v)
    text = repr(float(v))
    text = text[:-2] if text.endswith(".0") else text
    short = f"{v:g}"  # 1e+12 rather than 1000000000000, when it is the same number
    return short if float(short) == v and len(short) < len(text) else text


def seconds(t: float) -> str:
    """A time on the scenario's 0.01 s grid: '13.25 s'."""
    return f"{t:.2f} s"


def unbroken_times(text: str) -> str:
    """HTML ``text`` with every 't = 9.80 s' joined by non-breaking spaces, so that a
    line never ends at 't' or '9.80' (AV2's decision wrapped 'at t' / '= 9.80 s')."""
    return re.sub(r"\bt = ([−-]?[0-9.]+) s\b", "t&nbsp;=&nbsp;\\1&nbsp;s", text)


def short_seconds(t: float) -> str:
    """A time on the 0.01 s grid without its trailing zeros, for a button: '4.25 s',
    '9.8 s', '2 s' (never 4.25 shown as '4.2')."""
    return f"{f'{t:.2f}'.rstrip('0').rstrip('.')} s"


def decimals(times) -> int:
    """The fewest decimals (0 to 2) that write every time of ``times`` (s) as it is on
    the 0.01 s grid: 2 for a 0.25 s step, 1 for 0.1 s."""
    grid = np.round(np.asarray(times, float), 2)
    return next(d for d in (0, 1, 2) if np.allclose(np.round(grid, d), grid, rtol=0, atol=1e-9))


def interaction(v: float | None) -> str:
    """Int with its unit: an overlap in m², a gap (negative) in m."""
    if v is None or not np.isfinite(v):
        return "–"
    return num(v, "m²") if v > 0 else num(v, "m")


def id_html(agent: str, limit: int = ID_CHARS) -> str:
    """The short id (core's :func:`~trajeval_viz.ids.short_id`) as HTML, in full on hover."""
    return f'<span title="{html.escape(agent)}">{html.escape(short_id(agent, limit))}</span>'


def unsafe_words(ev: Evaluation) -> str:
    """What makes the best plan found unsafe or uncomfortable ("" if nothing): its
    box collides with an opponent's, its zones overlap an opponent's, or the
    comfort penalties outweigh the rest of Q; the first said first."""
    words = [w for w in (collision_words(ev), _zones_or_jerks(ev)) if w]
    return "; ".join([words[0], *(w[0].lower() + w[1:] for w in words[1:])]) if words else ""


def collision_words(ev: Evaluation) -> str:
    """'The boxes collide with 2 at 9.90 s (TTC 0)': the first sample where the
    ego's box overlaps an opponent's (its 2-D TTC is 0), '' if none does (or the
    measures are off)."""
    hits = [
        (float(pr.t[k]), pr.other)
        for pr in ev.pairs
        if "ttc" in pr.series
        for k in np.flatnonzero(np.asarray(pr.series["ttc"]) == 0.0)[:1]
    ]
    if not hits:
        return ""
    t, other = min(hits)
    return f"The boxes collide with {short_id(other)} at {seconds(t)} (TTC 0)"


def _zones_or_jerks(ev: Evaluation) -> str:
    """:func:`unsafe_words` but the collision: the zones' overlap, else the jerks."""
    worst = ev.worst
    if worst is not None and worst.max_int > 0:
        at_start = abs(worst.t_max_int - float(ev.t[0])) < 1e-9
        return (
            f"No plan found keeps the zones apart: best overlap {interaction(worst.max_int)} "
            f"(with {short_id(worst.other)} at {seconds(worst.t_max_int)}"
            + (", the first sample, which no plan can change)" if at_start else ")")
        )
    comfort = comfort_words(ev)
    return f"No plan found keeps the jerks within τ: {comfort}" if comfort else ""


def comfort_words(ev: Evaluation) -> str:
    """'the comfort penalties are 1.357e+04 of Q 1.357e+04' where the jerks'
    penalties outweigh the rest of Q, else ''."""
    o = ev.objective
    penalties = float(o.longi_penalty + o.lat_penalty)
    if penalties > float(o.time_term + o.safety_term):
        return f"the comfort penalties are {num(penalties)} of Q {num(ev.q)}"
    return ""
