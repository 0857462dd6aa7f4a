"""Scenarios whose every number can be worked out by hand (native JSON dicts)."""

import json
from pathlib import Path

import numpy as np


def agent(agent_id, t, x, y, **kw):
    return {
        "id": agent_id,
        "length": 4.5,
        "width": 1.8,
        "t": [float(v) for v in t],
        "x": [float(v) for v in x],
        "y": [float(v) for v in y],
        **{k: [float(v) for v in vs] if not isinstance(vs, str) else vs for k, vs in kw.items()},
    }


# Hand-computable scenarios. Every agent drives east (heading 0) at 5 m/s, so by
# eq. (1) rx = L/2 + ttc_th * 5 and ry = W/2 + d_safe, with ttc_th = 1.5 and
# d_safe = 0.5. Two parallel zones with aligned centres are closest across their
# minor axes: gap = |dy| - ry1 - ry2; two in one lane across their major axes:
# gap = |dx| - rx1 - rx2.
T_HAND = np.round(np.arange(0, 4.0001, 0.1), 10)


def side_by_side(**params):
    """a (W 1.8, ry 1.4) at y 0, b (W 2.2, ry 1.6) at y 4, c (W 1.0, ry 1.0) at
    y 10: gaps a-b 1.0 m, a-c 7.6 m, b-c 3.4 m; d (L 6, rx 10.5) 30 m ahead of a
    (L 4, rx 9.5) in its lane: gap 10 m."""
    x = 5 * T_HAND
    zero = 0 * T_HAND
    return {
        "name": "hand",
        "ego": "a",
        "agents": [
            {**agent("a", T_HAND, x, zero), "length": 4.0, "width": 1.8},
            {**agent("b", T_HAND, x, zero + 4), "length": 4.0, "width": 2.2},
            {**agent("c", T_HAND, x, zero + 10), "length": 4.0, "width": 1.0},
            {**agent("d", T_HAND, x + 30, zero), "length": 6.0, "width": 1.8},
        ],
        "params": {"method": "exact", **params},
    }


def write(folder: Path, data: dict, name: str = "hand.json") -> Path:
    path = Path(folder) / name
    path.write_text(json.dumps(data))
    return path
