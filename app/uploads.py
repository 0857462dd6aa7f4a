"""Uploaded files (scenarios, planner outputs, sessions): the size limit, the
name endings the readers take, and where an upload is stored."""

from __future__ import annotations

import re
from pathlib import Path

import trajeval_viz as tv
from trajeval_viz.scenario.names import ENDING, SUFFIXES
from trajeval_viz.scenario.readers import READERS

UPLOAD_LIMIT = 50 * 1024 * 1024  # bytes
UPLOAD_SUFFIX = ENDING  # the name endings the readers take


def either(items: list[str] | tuple[str, ...]) -> str:
    """``a, b or c``."""
    return f"{', '.join(items[:-1])} or {items[-1]}" if len(items) > 1 else "".join(items)


UPLOAD_HINT = (  # the upload button's: every reader's format and suffix, and the limit
    f"{either([f'{r.name} {r.suffix}' for r in READERS])}, up to {UPLOAD_LIMIT >> 20} MB"
)


def save_upload(event, folder: Path) -> Path:
    """Store an uploaded scenario file in ``folder`` (of the app's private folder),
    checked: size, format."""
    f = event.target.value
    if len(f.content) > UPLOAD_LIMIT:
        raise tv.ScenarioError(f.name, "", f"file is larger than {UPLOAD_LIMIT >> 20} MB")
    match = UPLOAD_SUFFIX.search(f.name)
    if match is None:
        raise tv.ScenarioError(f.name, "", f"unknown format (upload {either(SUFFIXES)})")
    stem = re.sub(r"[^A-Za-z0-9_.-]", "_", Path(f.name).name)[: -len(match.group(0))] or "up"
    target = folder / f"{stem}{match.group(0).lower()}"
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(f.content)
    return target
