"""The one exception every scenario reader raises."""

from __future__ import annotations


class ScenarioError(ValueError):
    """Bad scenario input, naming the file, the field and (when known) the index.

    ``str(err)`` is one line: ``FILE: FIELD[INDEX]: what is wrong``; without a
    file (``""``: a value given directly, not read from one) ``FIELD[INDEX]: ...``.
    """

    def __init__(self, file: str, field: str, message: str, index: int | str | None = None):
        self.file, self.field, self.index, self.problem = str(file), field, index, message
        where = field if index is None else f"{field}[{index}]"
        parts = [part for part in (self.file, where if field else "", message) if part]
        super().__init__(": ".join(parts))
