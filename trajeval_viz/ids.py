"""How an agent id is written where space is short (sentences, table cells, labels)."""

from __future__ import annotations

ID_CHARS = 14  # longer agent ids are shortened (the full id stays available, e.g. on hover)


def short_id(agent: str, limit: int = ID_CHARS) -> str:
    """``agent`` itself if it has at most ``limit`` characters, else its first and
    last ``limit // 2 - 1`` characters around an ellipsis: a 32-character
    nuScenes token ``"4d87aaf2d82549969f1550607ef46a63"`` becomes ``"4d87aa…f46a63"``."""
    if len(agent) <= limit:
        return agent
    keep = limit // 2 - 1
    return f"{agent[:keep]}…{agent[-keep:]}"
