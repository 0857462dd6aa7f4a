"""How the panels talk without calling each other: the state they share (set by
one panel's controls, read by others) and the named events one panel publishes
and others handle.

A handler runs synchronously on the publisher's thread, in the order of
subscription, exactly as a direct call would: viser callbacks and background
workers publish from their own threads, and each handler keeps the locking it
had as a method (the session's lock, a worker's request).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import trajeval_viz as tv


@dataclass
class Shared:
    """What one panel's controls set and other panels read."""

    auto: bool = False  # auto re-optimization is on (Params tab)
    following: bool = False  # the camera follows the ego (Readout tab)
    speed: float = 1.0  # the playback speed factor (Scenario tab)
    settings: dict[str, Any] = field(default_factory=dict)  # swarm, as optimize() keywords

    def mirror(self, handles: Iterable[Any], name: str, read: Callable[[], Any]) -> None:
        """Keep the field ``name`` equal to ``read()``: now and after every update of
        any of ``handles`` (muted or not: a copy of the controls, not a handler)."""

        def update(_event: object = None) -> None:
            setattr(self, name, read())

        update()
        for handle in handles:
            handle.on_update(update)


@dataclass(frozen=True)
class ParamsChanged:
    """Parameters were accepted (their keys): the live re-optimization follows."""

    names: frozenset[str]


@dataclass(frozen=True)
class CompareStale:
    """The compared tracks changed: the Compare tab re-evaluates them, in the
    background or, ``now``, on the publisher's thread before it goes on."""

    now: bool = False


@dataclass(frozen=True)
class PlanShown:
    """A run made elsewhere than the Optimize tab (auto re-optimization) is shown."""

    result: tv.OptimizationResult
    note: str


@dataclass(frozen=True)
class GoToTime:
    """Move the time to ``t`` (s), snapped to the shown track's steps."""

    t: float


@dataclass(frozen=True)
class FocusWorst:
    """Move the time to the worst moment and frame the action there."""


Event = ParamsChanged | CompareStale | PlanShown | GoToTime | FocusWorst
E = TypeVar("E", ParamsChanged, CompareStale, PlanShown, GoToTime, FocusWorst)


class Bus:
    """A synchronous event bus: :meth:`publish` calls every handler of the
    event's type in turn; an event nobody handles is a wiring error."""

    def __init__(self) -> None:
        self._handlers: dict[type, list[Callable[[Any], None]]] = {}
        self._lock = threading.Lock()

    def subscribe(self, kind: type[E], handler: Callable[[E], None]) -> None:
        with self._lock:
            self._handlers.setdefault(kind, []).append(handler)

    def publish(self, event: Event) -> None:
        with self._lock:
            handlers = tuple(self._handlers.get(type(event), ()))
        if not handlers:
            raise LookupError(f"no panel handles {type(event).__name__}")
        for handler in handlers:
            handler(event)
