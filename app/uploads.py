"""Uploaded files (scenarios, planner outputs, sessions): the size limit, the
name endings the readers take, and where an upload is stored."""

from __future__ import annotations

import re
from pathlib import Path

import trajeval_viz as tv
from trajeval_viz.scenario.names import ENDING, SUFFIXES

UPLOAD_LIMIT = 50 * 1024 * 1024  # bytes
UPLOAD_SUFFIX = ENDING  # the name endings the readers take


def save_upload(event, folder: Path) -> Path:
    """Store an uploaded scenario file in ``folder`` (of the app's private folder),
    checked: size, format."""
    f = event.target.value
    if len(f.content) > UPLOAD_LIMIT:
        raise tv.ScenarioError(f.name, "", f"file is larger than {UPLOAD_LIMIT >> 20} MB")
    match = UPLOAD_SUFFIX.search(f.name)
    if match is None:
        known = f"{', '.join(SUFFIXES[:-1])} or {SUFFIXES[-1]}"
        raise tv.ScenarioError(f.name, "", f"unknown format (upload {known})")
    stem = re.sub(r"[^A-Za-z0-9_.-]", "_", Path(f.name).name)[: -len(match.group(0))] or "up"
    target = folder / f"{stem}{match.group(0).lower()}"
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(f.content)
    return target
