"""The viser handles both viser views create and move (the debugger's scene,
``app/scene.py``, and the HTML replay, ``export/replay.py``): every agent's box
in one batched mesh, line layers of one colour each, the overlap polygons' mesh.

The scene (``ViserServer.scene``) is passed in: viser is not imported here.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .drawing import UNIT_BOX, fan_mesh, heading_wxyz, linear_rgb, segments
from .palette import OVERLAP, RGB

BOX_HEIGHT = 1.4  # m: an agent's box, standing on the ground (its centre at half that)


def box_sizes(agents: Sequence) -> np.ndarray:
    """The boxes' sizes (N, 3) (m) of ``agents``: length, width, BOX_HEIGHT."""
    return np.array([(a.length, a.width, BOX_HEIGHT) for a in agents])


def add_agent_boxes(scene, name: str, colors: np.ndarray) -> Any:
    """One batched mesh of unit boxes named ``name``, one an agent in its colour of
    ``colors`` (N, 3) sRGB 0-255, none of them sized yet (see :func:`move_boxes`)."""
    n = len(colors)
    return scene.add_batched_meshes_simple(
        name,
        vertices=UNIT_BOX[0],
        faces=UNIT_BOX[1],
        batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
        batched_positions=np.zeros((n, 3)),
        batched_scales=np.zeros((n, 3)),
        batched_colors=linear_rgb(np.asarray(colors)),
        material="toon3",
        flat_shading=True,
        opacity=0.9,
        lod="off",
        cast_shadow=False,
        receive_shadow=False,
    )


def move_boxes(handle, pose: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Put the boxes of :func:`add_agent_boxes` at ``pose`` (N, 3) (x, y in m,
    heading in rad; NaN where an agent is absent: no size there) with ``sizes``
    (N, 3) (m); which agents are present, (N,)."""
    present = np.isfinite(pose[:, 0])
    xyh = np.where(present[:, None], pose, 0.0)
    handle.batched_positions = np.stack(
        (xyh[:, 0], xyh[:, 1], np.full(len(xyh), BOX_HEIGHT / 2)), -1
    )
    handle.batched_wxyzs = heading_wxyz(xyh[:, 2])
    handle.batched_scales = sizes * present[:, None]
    return present


def add_lines(
    scene, name: str, strips, z: float, color: RGB, width: float, visible: bool = True
) -> Any:
    """A line layer ``/name`` of polylines ``strips`` at height ``z`` (m) in one
    colour, ``width`` px wide; shown when ``visible`` and there are lines."""
    return scene.add_line_segments(
        f"/{name}",
        segments(strips, z),
        np.array(color, np.uint8),
        thickness=width,
        thickness_units="screen",
        visible=visible and bool(strips),
    )


def set_lines(handle, strips, z: float, shown: bool = True) -> None:
    """Redraw a line layer with ``strips`` at height ``z`` (m), hidden when empty or
    not ``shown``; only what changed is sent (each change is a message)."""
    visible = bool(strips) and shown
    if visible:
        handle.points = segments(strips, z)
    if handle.visible != visible:
        handle.visible = visible


def add_polygons(scene, name: str, **style: Any) -> Any:
    """The mesh ``name`` of the overlap polygons, red and translucent; ``style``:
    more of ``add_mesh_simple``'s keyword arguments."""
    return scene.add_mesh_simple(
        name,
        vertices=np.zeros((3, 3)),
        faces=np.array([[0, 1, 2]]),
        color=OVERLAP,
        opacity=0.55,
        side="double",
        **style,
    )


def set_polygons(handle, polys: list[np.ndarray], z: float, shown: bool = True) -> None:
    """Redraw the mesh of :func:`add_polygons` with the convex ``polys`` (each
    (n >= 3, 2), m) at height ``z``; hidden when there are none or not ``shown``."""
    if not polys:
        handle.visible = False
        return
    handle.vertices, handle.faces = fan_mesh(polys, z)  # intersections are convex
    handle.visible = shown
