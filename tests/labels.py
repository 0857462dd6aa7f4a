"""The scene's labels as last placed, for the tests that check where they sit."""

import numpy as np
from trajeval_viz_app.scene import LABEL_PRIORITY, _text_box


def placed(scene, mpp: float) -> list[tuple[str, object, np.ndarray, tuple[float, ...]]]:
    """(handle name, label handle, home (m, (2,)): the point it names, text box
    (x0, y0, x1, y1, m) at ``mpp`` m per pixel) of every label shown that has a
    home, most important first."""
    return [
        (name, scene.handles[name], scene._homes[name][0], _text_box(scene.handles[name], mpp))
        for name in LABEL_PRIORITY
        if scene.handles[name].visible and name in scene._homes
    ]
