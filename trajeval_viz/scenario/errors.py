"""The one exception every scenario reader raises."""

from __future__ import annotations


class ScenarioError(ValueError):
    """Bad scenario input, naming the file, the field and (when known) the index.

    ``str(err)`` is one line: ``FILE: FIELD[INDEX]: what is wrong``.
    """

    def __init__(self, file: str, field: str, message: str, index: int | str | None = None):
        self.file, self.field, self.index, self.problem = str(file), field, index, message
        where = field if index is None else f"{field}[{index}]"
        super().__init__(f"{self.file}: {where}: {message}" if field else f"{self.file}: {message}")
