"""Batch evaluation of many scenario files on Dask, streamed to CSV or parquet.

One row per ego-other pair (``COLUMNS``); a file that cannot be read or
evaluated becomes one row with ``error`` filled, and an ego with nothing to
evaluate (no opponent) one row with ``other`` empty and no error. Results are
written as each scenario finishes, so memory stays flat, and a re-run with the
same output skips the scenarios already in it, except the failed ones: their
error rows are replaced by the new attempt.

Output safety: a CSV gets each scenario's rows in one flushed write (a
trailing partial line left by a kill is dropped when resuming). A parquet
output is rewritten whole, atomically (temporary file, then rename), from
finished part files kept in ``OUT.parts/`` while the run lasts, so it is
always a complete file.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import socket
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from .measures import SUMMARY_KEYS, measure, worst_first
from .scenario.errors import ScenarioError
from .scenario.names import SUFFIXES, detect, is_av2_map, is_tfrecord
from .scenario.readers import BY_FORMAT

INT_COLUMNS = ("max_int", "t_max_int", "min_gap", "overlap_s", "c_safe")
PAIR_COLUMNS = (*INT_COLUMNS, *SUMMARY_KEYS)
COLUMNS = (
    "scenario",
    "ego",
    "other",
    "other_type",
    *PAIR_COLUMNS,
    "j_long_max",
    "j_lat_max",
    "c_longi",
    "c_lat",
    "t_global",
    "q",
    "method",
    "params",
    "error",
)
NUMERIC = COLUMNS[COLUMNS.index("max_int") : COLUMNS.index("q") + 1]
NEAR = 5.0  # m, --near: all-pairs rows only for zones that come this close
# units (files, records) per task at most: Dask's own work per task, in the one
# process that schedules and writes for every worker, spread over them (chunks)
CHUNK = 8
CONNECT_TIMEOUT = 5.0  # s to reach an existing --scheduler
# The local cluster's settings while it starts. Its workers' memory: Dask starts
# them with MALLOC_TRIM_THRESHOLD_=64 KiB (memory handed back to the system as soon
# as it is freed), which also fixes glibc's mmap threshold at 128 KiB, so every
# array above that is a fresh mmap whose pages fault in again: a record then took
# 17 ms of system time (page faults) beside 35 ms of user time in a worker, 0.4 ms
# in one process. Up to 16 MiB come from the heap here, kept up to 64 MiB free.
# Its background work, made rare: without a dashboard, the workers' statistical
# profiler (a stack sample every 10 ms) and the scheduler's system and GIL monitors
# serve nothing, and the event-loop watchdog (every 20 ms) and the memory monitor
# (100 ms) need not run so often. An idle cluster of 2 workers took 6% of a core in
# this process and 8% in the workers with Dask's defaults, 1% each so (docs/batch.md,
# "Measured rates"). A variable already in the environment wins, as in Dask.
LOCAL_CONFIG = {
    "distributed.nanny.pre-spawn-environ": {
        "MALLOC_MMAP_THRESHOLD_": 16 * 2**20,
        "MALLOC_TRIM_THRESHOLD_": 64 * 2**20,
        "OMP_NUM_THREADS": 1,  # one thread per worker, numpy's libraries too (Dask's own)
        "MKL_NUM_THREADS": 1,
        "OPENBLAS_NUM_THREADS": 1,
    },
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "500ms",
}
DASK_MISSING = (
    "batch needs Dask, from the optional 'batch' extra: pip install 'trajeval-viz[batch]'"
)


class BatchError(RuntimeError):
    """The batch cannot run (Dask missing, scheduler unreachable): one line."""


def discover(inputs: Iterable[str | Path], exclude: Iterable[Path] = ()) -> list[Path]:
    """Every scenario file under ``inputs`` (files or folders), sorted; map archives,
    sessions and ``exclude`` (the output itself) are left out."""
    skip = {Path(p).resolve() for p in exclude}
    found: set[Path] = set()
    for item in inputs:
        p = Path(item)
        if not p.exists():
            raise ScenarioError(str(p), "", "no such file or folder")
        files = [p] if p.is_file() else [f for f in p.rglob("*") if f.is_file()]
        for f in files:
            fmt = detect(f)
            if fmt is None or f.resolve() in skip:
                continue
            looks_like = BY_FORMAT[fmt].looks_like
            if p.is_dir() and looks_like is not None and not looks_like(f):
                continue  # other XML in a folder (maps, configs) is not a scenario
            if is_av2_map(f) or f.name.endswith(".session.json"):
                continue
            if any(part.endswith(".parts") for part in f.parts) or _is_results(f):
                continue
            found.add(f)
    return sorted(found)


def _is_results(f: Path) -> bool:
    """A results file of an earlier batch run (not a scenario)."""
    try:
        if f.suffix.lower() == ".csv":
            with f.open(encoding="utf-8", errors="replace") as fh:
                return fh.readline().startswith("scenario,ego,other,")
        if f.suffix.lower() == ".parquet":
            import pyarrow.parquet as pq

            return pq.read_schema(f).names[:3] == list(COLUMNS[:3])
    except Exception:  # noqa: BLE001 - unreadable: let the evaluation report it
        return False
    return False


# one unit of work: (key, file, record), record = (index, offset, length, count) of
# a tfrecord's record (None: the whole file); the key names it in the results
Unit = tuple[str, str, "tuple[int, int, int, int] | None"]
RECORD_KEY = re.compile(r"^(?P<file>.+)#(?P<index>\d+)(?: \((?P<id>.*)\))?$")


def units(files: Iterable[Path]) -> tuple[list[Unit], list[dict[str, Any]]]:
    """The units of work of ``files``: one per file, one per record of a tfrecord
    (key ``FILE#INDEX``); and the error rows of tfrecords whose framing breaks (a
    cut, a length CRC mismatch: one row naming that record, those before it kept)."""
    from .limits import MAX_FILE_MIB

    out: list[Unit] = []
    broken: list[dict[str, Any]] = []
    for f in files:
        if not is_tfrecord(f):
            out.append((str(f), str(f), None))
            continue
        from .scenario.waymo import record_spans

        spans, err = record_spans(f, limit=MAX_FILE_MIB * 2**20)
        out += [
            (f"{f}#{i}", str(f), (i, offset, length, len(spans)))
            for i, (offset, length) in enumerate(spans)
        ]
        if err is not None:
            broken.append(_error_row(f"{f}#{len(spans)}", str(err), "", "{}"))
    return out, broken


def unit_key(scenario: str) -> str:
    """The unit key of a ``scenario`` column: ``FILE#INDEX`` of ``FILE#INDEX (ID)``."""
    m = RECORD_KEY.match(scenario or "")
    if m and is_tfrecord(m["file"]):
        return f"{m['file']}#{m['index']}"
    return scenario


def scenario_ref(scenario: str) -> tuple[str, str | None]:
    """The file and record index (None: not a record) a ``scenario`` column names."""
    m = RECORD_KEY.match(scenario or "")
    if m and is_tfrecord(m["file"]):
        return m["file"], m["index"]
    return scenario, None


def evaluate_file(
    path: str,
    ego: str = "AV",
    changes: dict[str, Any] | None = None,
    types: tuple[str, ...] | None = None,
    record: tuple[int, int, int, int] | None = None,
    pairs: str = "ego",
    near: float = NEAR,
) -> list[dict[str, Any]]:
    """All rows of one scenario file, or of one ``record`` (index, offset, length,
    count) of a tfrecord (runs on a worker; never raises for bad input).

    ego: ``"AV"`` the scenario's own ego (AV for Argoverse 2, the file's ``ego``
    for native JSON, the first track for INTERACTION), ``"focal"`` the Argoverse
    2 focal track, ``"all"`` every non-candidate agent in turn, or an agent id.
    types: only opponents of these agent types (default: every type).
    pairs: ``"ego"`` (those egos against every other agent) or ``"all"`` (every
    unordered pair whose zones come within ``near`` m, :func:`near_rows`; ego
    is then not used).
    """

    changes = changes or {}
    params_text = changes_text(changes, types, pairs, near)
    method = changes.get("method", "")
    name = str(path) if record is None else f"{path}#{record[0]}"
    try:
        sc = _read(path, ego, record)
        if record is not None:
            name = f"{name} ({sc.name})"
        sc = sc.with_params(**changes) if changes else sc
        sc = sc.of_types(types) if types else sc
        method = sc.params.method
        if pairs == "all":
            return near_rows(sc, near, name, params_text)
        if ego == "all":
            egos = [a.id for a in sc.actors if a.t.size >= 3]
        elif ego in ("AV", "focal"):
            egos = [sc.ego]
        else:
            sc.agent(ego)
            egos = [ego]
        from .scan import ego_pairs

        rows = []
        for e in egos:
            ep = ego_pairs(sc, e)  # the rows evaluate(sc, ego=e) gives
            pairs = ego_pair_rows(ep, name, method, params_text)
            rows += pairs or [
                {
                    **dict.fromkeys(COLUMNS),
                    **pairs_common(ep, name, method, params_text),
                    "other": "",
                    "other_type": "",
                }
            ]
        return rows or [_error_row(name, "", method, params_text)]  # ego "all", no agent
    except Exception as err:  # noqa: BLE001 - a bad file is a row, the batch goes on
        text = str(err) if isinstance(err, ScenarioError) else f"{type(err).__name__}: {err}"
        return [_error_row(name, text, method, params_text)]


def near_rows(sc, near: float, name: str, params: str) -> list[dict[str, Any]]:
    """The rows of every pair of ``sc`` whose zones come within ``near`` m (m) or
    overlap (:mod:`.scan`), each as ``evaluate`` with the pair's first agent by
    id as the ego gives it; one row with ``ego`` and ``other`` empty when no pair
    is near. The first row carries ``_unit_steps``: the pair-steps of every pair
    considered."""
    from .scan import id_order, near_pairs

    found, egos = near_pairs(sc, near)
    method = sc.params.method
    rows = []
    for ep in egos:
        if ep.error is not None:  # an ego evaluate does not take
            error = _error_row(name, str(ep.error), method, params)
            rows += [{**error, "ego": a, "other": b} for a, b in found.near if a == ep.ego]
            continue
        rows += ego_pair_rows(ep, name, method, params)
    rows.sort(key=lambda r: (id_order(r["ego"]), id_order(r["other"])))
    if not rows:
        rows = [{**_error_row(name, "", method, params), "ego": ""}]
    rows[0]["_unit_steps"] = found.pair_steps
    return rows


def pairs_common(ep, scenario: str, method: str, params: str) -> dict[str, Any]:
    """The columns of a :class:`~.scan.EgoPairs` that do not depend on the opponent."""
    import numpy as np

    return {
        "scenario": scenario,
        "ego": ep.ego,
        "method": method,
        "params": params,
        "error": "",
        "j_long_max": float(np.abs(ep.terms.j_long).max()),
        "j_lat_max": float(np.abs(ep.terms.j_lat).max()),
        "c_longi": ep.terms.c_longi,
        "c_lat": ep.terms.c_lat,
        "t_global": ep.terms.t_global,
        "q": ep.q,
    }


def ego_pair_rows(ep, scenario: str, method: str, params: str) -> list[dict[str, Any]]:
    """The rows (``COLUMNS``, plus ``_steps``: the pair's time steps) of the pairs of a
    :class:`~.scan.EgoPairs`, as :func:`pair_rows` gives them from ``evaluate``."""
    common = pairs_common(ep, scenario, method, params)
    return [
        {
            **common,
            "other": other.id,
            "other_type": other.type,
            "_steps": steps,
            **{k: values.get(k) for k in PAIR_COLUMNS},
        }
        for other, steps, values in ep.pairs
    ]


def _read(path: str, ego: str, record: tuple[int, int, int, int] | None):
    """The scenario of a file, or of one record of a tfrecord (its map left out)."""
    if record is None:
        from .scenario import load_scenario

        return load_scenario(path, **({"ego": "focal"} if ego == "focal" else {}))
    from .scenario.waymo import load_record

    index, offset, length, count = record
    chosen = None if ego in ("AV", "all") else ego  # "focal" is refused, as load_scenario does
    return load_record(path, index, (offset, length), count, ego=chosen, with_map=False)


def changes_text(
    changes: dict[str, Any] | None,
    types: tuple[str, ...] | None = None,
    pairs: str = "ego",
    near: float = 0.0,
) -> str:
    """The ``params`` column: a run's parameter changes (and its ``--types``, under
    ``types``; with ``--pairs all``, ``pairs`` and ``near``) as sorted JSON."""
    made = dict(changes or {})
    if types:
        made["types"] = sorted({t.lower() for t in types})
    if pairs != "ego":
        made |= {"pairs": pairs, "near": float(near)}
    return json.dumps(made, sort_keys=True)


def _as_set(text: str) -> str:
    """A ``params`` column as the ``--set`` options that made it."""
    try:
        changes = json.loads(text)
    except (TypeError, json.JSONDecodeError):
        return repr(text)
    if not isinstance(changes, dict) or not changes:
        return "no --set"
    flat = [
        (f"{k}.{sub}", v) if isinstance(value, dict) else (k, value)
        for k, value in sorted(changes.items())
        for sub, v in (value.items() if isinstance(value, dict) else [(None, value)])
    ]
    named = {"types": lambda v: ",".join(v), "pairs": str, "near": lambda v: f"{v:g}"}
    return " ".join(
        f"--{k} {named[k](v)}" if k in named else f"--set {k}={'none' if v is None else v}"
        for k, v in flat
    )


def _ego_columns(ev, scenario: str, params: str) -> dict[str, Any]:
    """The columns of an evaluation that do not depend on the opponent."""
    from dataclasses import replace

    d = replace(ev, pairs=()).to_dict()  # its JSON, without the per-step series
    return {
        "scenario": scenario,
        "ego": d["ego"],
        "method": ev.params.method,
        "params": params,
        "error": "",
        **{k: d["comfort"][k] for k in ("j_long_max", "j_lat_max", "c_longi", "c_lat")},
        "t_global": d["t_global"],
        "q": d["q"],
    }


def nothing_row(ev, scenario: str, params: str = "{}") -> dict[str, Any]:
    """The row of an ego with no opponent: its comfort, T_global and Q; ``other``
    empty and no error (a distinct, successful status)."""
    return {
        **dict.fromkeys(COLUMNS),
        **_ego_columns(ev, scenario, params),
        "other": "",
        "other_type": "",
    }


def is_nothing(row: dict[str, Any]) -> bool:
    """A row of an ego with nothing to evaluate (see :func:`nothing_row`)."""
    return not row.get("error") and not row.get("other")


def pair_rows(ev, scenario: str, params: str = "{}") -> list[dict[str, Any]]:
    """The rows (``COLUMNS``, plus ``_steps``: the pair's time steps) of one evaluation:
    the summaries of its JSON (``PairResult.to_dict``), read without building its
    per-step lists."""
    common = _ego_columns(ev, scenario, params)
    return [
        {
            **common,
            "other": pr.other,
            "other_type": pr.other_type,
            "_steps": pr.t.size,
            **{k: getattr(pr, k) for k in INT_COLUMNS},
            **{k: pr.summary.get(k) for k in SUMMARY_KEYS},  # a measure is None when off
        }
        for pr in ev.pairs
    ]


def _error_row(path: str, error: str, method: str, params: str) -> dict[str, Any]:
    """A row with only the file's columns and ``error`` (empty: nothing to evaluate)."""
    row = dict.fromkeys(COLUMNS)
    row.update(scenario=str(path), method=method, params=params, error=error.replace("\n", " "))
    row["other"] = "" if not error else None
    return row


def scenario_status(rows: Iterable[dict[str, Any]]) -> tuple[set[str], set[str]]:
    """The units (:func:`unit_key` of the scenario column) of ``rows`` that are done
    (a row without error) and those that failed (only error rows)."""
    done, seen = set(), set()
    for r in rows:
        k = unit_key(r["scenario"])
        seen.add(k)
        if not r.get("error"):
            done.add(k)
    return done, seen - done


def check_same_changes(
    out: Path,
    made: dict[str, int],
    changes: dict[str, Any] | None,
    types: tuple[str, ...] | None = None,
    pairs: str = "ego",
    near: float = 0.0,
) -> None:
    """Refuse to resume ``out`` when its rows were made with other parameter changes,
    ``--types`` or ``--pairs``/``--near`` (``made``: the count of rows per ``params``
    column) than this run's."""
    mine = changes_text(changes, types, pairs, near)
    other = {text: n for text, n in made.items() if text != mine}
    if other:
        rows = ", ".join(f"{n} rows with {_as_set(text)}" for text, n in sorted(other.items()))
        raise BatchError(
            f"{out} holds {rows}, this run has {_as_set(mine)}: resume with the same "
            "--set/--method/--types/--pairs/--near, or write to another --out"
        )


# --- output ----------------------------------------------------------------------


class CsvSink:
    """Appends rows to a CSV, one flushed write per scenario. Nothing is created
    until the first write."""

    def __init__(self, path: Path):
        self.path = path
        self.fh = None
        rows = self._existing()
        self.done, self.failed = scenario_status(rows)
        self.made = Counter(r.get("params") or "{}" for r in rows)

    def _existing(self) -> list[dict[str, str]]:
        if not self.path.exists():
            return []
        text = self.path.read_text(encoding="utf-8", errors="replace")
        if text and not text.startswith(",".join(COLUMNS)):
            raise ScenarioError(
                str(self.path),
                "",
                "exists and is not a trajeval-viz results file; refusing to append to it",
            )
        if text and not text.endswith("\n"):  # a partial line from an interrupted write
            text = text[: text.rfind("\n") + 1]
            self.path.write_text(text, encoding="utf-8")
        return list(csv.DictReader(io.StringIO(text)))

    def forget(self, scenarios: set[str]) -> None:
        """Drop the rows of ``scenarios`` (failed ones about to be tried again),
        rewriting the file atomically."""
        if not scenarios:
            return
        keep = [r for r in self._existing() if unit_key(r["scenario"]) not in scenarios]
        buf = io.StringIO()
        buf.write(",".join(COLUMNS) + "\n")  # as written, so the file reads the same
        csv.DictWriter(buf, fieldnames=COLUMNS).writerows(keep)
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(buf.getvalue(), encoding="utf-8", newline="")
        tmp.replace(self.path)
        self.failed -= scenarios

    def write(self, rows: list[dict[str, Any]] | str) -> None:
        """Append one scenario's rows, or their :func:`csv_text` (made on a worker)."""
        if self.fh is None:
            new = not self.path.exists() or self.path.stat().st_size == 0
            self.fh = self.path.open("a", newline="", encoding="utf-8")
            if new:
                self.fh.write(",".join(COLUMNS) + "\n")
        self.fh.write(rows if isinstance(rows, str) else csv_text(rows))
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def close(self) -> None:
        if self.fh is not None:
            self.fh.close()


def csv_text(rows: list[dict[str, Any]]) -> str:
    """The CSV lines of ``rows`` (``COLUMNS``, no header), as a CSV output holds them."""
    buf = io.StringIO()
    csv.writer(buf).writerows([_csv_value(r.get(k)) for k in COLUMNS] for r in rows)
    return buf.getvalue()


def _csv_value(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, float) and not math.isfinite(v):
        return repr(v)
    return v


class ParquetSink:
    """Keeps finished scenarios as part files; rewrites OUT atomically on each flush.
    Nothing is created until the first write."""

    def __init__(self, path: Path, flush_every: float = 5.0):
        import pyarrow.parquet as pq

        self.pq = pq
        self.path, self.parts = path, path.with_name(path.name + ".parts")
        self.flush_every, self._last = flush_every, time.monotonic()
        if path.exists():
            try:
                names = pq.read_schema(path).names
            except Exception:  # noqa: BLE001 - any unreadable file is refused the same way
                names = []
            if names != list(COLUMNS):
                raise ScenarioError(
                    str(path),
                    "",
                    "exists and is not a trajeval-viz results file; refusing to overwrite it",
                )
        rows = [r for f in self._files() for r in self._status_rows(f)]
        self.done, self.failed = scenario_status(rows)
        self.made = Counter(r.get("params") or "{}" for r in rows)
        self._count = len(list(self.parts.glob("*.parquet")))

    def _files(self) -> list[Path]:
        """The output and the part files of an interrupted run."""
        return ([self.path] if self.path.exists() else []) + sorted(self.parts.glob("*.parquet"))

    def _status_rows(self, f: Path) -> list[dict[str, Any]]:
        return self.pq.read_table(f, columns=["scenario", "error", "params"]).to_pylist()

    def forget(self, scenarios: set[str]) -> None:
        """Drop the rows of ``scenarios`` (failed ones about to be tried again) from
        the output and the part files, each rewritten atomically."""
        if not scenarios:
            return
        import pyarrow as pa

        for f in self._files():
            table = self.pq.read_table(f)
            names = table.column("scenario").to_pylist()
            keep = pa.array([unit_key(v) not in scenarios for v in names], type=pa.bool_())
            tmp = f.with_name(f.name + ".tmp")
            self.pq.write_table(table.filter(keep), tmp)
            tmp.replace(f)
        self.failed -= scenarios

    def write(self, rows: list[dict[str, Any]]) -> None:
        self.parts.mkdir(exist_ok=True)
        self.pq.write_table(_table(rows), self.parts / f"{self._count:08d}.parquet")
        self._count += 1
        if time.monotonic() - self._last > self.flush_every:
            self.flush()

    def flush(self) -> None:
        """Rewrite OUT with the part files. Its cost grows with OUT, so the interval
        between flushes grows too: at least 10 times the last flush's duration (a
        long run spends at most a tenth of this process's time rewriting OUT)."""
        import pyarrow as pa

        if not self.parts.exists():
            return
        started = time.monotonic()
        tables = [self.pq.read_table(self.path)] if self.path.exists() else []
        parts = sorted(self.parts.glob("*.parquet"))
        tables += [self.pq.read_table(p) for p in parts]
        if not tables:
            tables = [_table([])]
        tmp = self.path.with_name(self.path.name + ".tmp")
        self.pq.write_table(pa.concat_tables(tables), tmp)
        tmp.replace(self.path)
        for p in parts:
            p.unlink()
        self._last = time.monotonic()
        self.flush_every = max(self.flush_every, 10 * (self._last - started))

    def close(self) -> None:
        self.flush()
        if self.parts.exists() and not any(self.parts.iterdir()):
            self.parts.rmdir()


def _table(rows: list[dict[str, Any]]):
    import pyarrow as pa

    cols = {}
    for k in COLUMNS:
        values = [r.get(k) for r in rows]
        cols[k] = pa.array(values, type=pa.float64() if k in NUMERIC else pa.string())
    return pa.table(cols)


def open_sink(path: Path):
    if path.suffix.lower() == ".csv":
        return CsvSink(path)
    if path.suffix.lower() == ".parquet":
        return ParquetSink(path)
    raise ScenarioError(str(path), "--out", "must end in .csv or .parquet")


# --- running ----------------------------------------------------------------------


def run_batch(
    inputs: Iterable[str | Path],
    out: str | Path,
    *,
    ego: str = "AV",
    changes: dict[str, Any] | None = None,
    types: tuple[str, ...] | None = None,
    pairs: str = "ego",
    near: float = NEAR,
    workers: int = 2,
    scheduler: str | None = None,
    progress: Callable[[int, int, int, int], None] | None = None,
) -> dict[str, int]:
    """Evaluate every scenario under ``inputs`` on Dask and stream rows to ``out``.

    The unit of work is a file, or one record of a tfrecord (:func:`units`).
    pairs: ``"ego"`` the ego against every other agent, ``"all"`` every pair of
    agents whose zones come within ``near`` m (:mod:`.scan`). A local cluster
    of ``workers`` processes unless ``scheduler`` names an existing one. Units
    already in ``out`` are skipped, except failed ones (only error rows), which
    run again and replace their rows. progress(done, total, rows, pair_steps)
    after each unit. Returns counts: scenarios (units), skipped (done in
    ``out``), retried (failed in ``out``, run again), rows, errors (error rows),
    failed (units of this run with only error rows), nothing (units with nothing
    to evaluate), pair_steps (time steps over all pairs considered). Raises
    :class:`BatchError` when Dask is missing or ``scheduler`` does not answer;
    nothing is written then.
    """
    try:
        from dask.distributed import LocalCluster
    except ImportError:
        raise BatchError(DASK_MISSING) from None
    out, inputs = Path(out), list(inputs)
    files = discover(inputs, exclude=[out])
    if not files:
        names = ", ".join(str(i) for i in inputs)
        raise ScenarioError(names, "", f"no scenario files ({', '.join(SUFFIXES)}) found")
    sink = open_sink(out)
    check_same_changes(out, sink.made, changes, types, pairs, near)
    work, broken = units(files)
    todo = [u for u in work if u[0] not in sink.done]
    params_text = changes_text(changes, types, pairs, near)
    for r in broken:
        r["params"] = params_text
    retry = sink.failed & ({u[0] for u in todo} | {r["scenario"] for r in broken})
    counts = dict.fromkeys(("rows", "errors", "failed", "nothing", "pair_steps"), 0)
    counts |= {
        "scenarios": len(work) + len(broken),
        "skipped": len(work) - len(todo),
        "retried": len(retry),
    }
    if not todo and not broken:
        return counts
    client = connect(scheduler) if scheduler else None
    cluster = None
    sink.forget(retry)
    try:
        for r in broken:  # a tfrecord whose framing breaks: known without a worker
            _written(sink, [r], counts)
        if client is None:
            from dask.distributed import Client

            cluster = _local_cluster(LocalCluster, workers)
            client = Client(cluster)
        task = (ego, changes, types, pairs, near)
        _stream(client, todo, task, max(4 * max(workers, 1), 8), sink, counts, progress)
    finally:
        if client is not None:
            client.close()
        sink.close()
        if cluster is not None:
            cluster.close()
    return counts


def unit_result(
    path: str, task: tuple, record: tuple[int, int, int, int] | None, as_text: bool
) -> tuple[list[dict[str, Any]] | str, dict[str, int]]:
    """What a worker sends back for one unit: its rows (:func:`evaluate_file` with
    ``task`` = (ego, changes, types, pairs, near)), as :func:`csv_text` when
    ``as_text`` (a CSV output: formatted here, on the worker, not in the one
    process that writes for every worker), and their :func:`tally`."""
    ego, changes, types, pairs, near = task
    rows = evaluate_file(path, ego, changes, types, record, pairs, near)
    return (csv_text(rows) if as_text else rows), tally(rows)


def chunks(todo: list[Unit], workers: int, largest: int = CHUNK) -> Iterator[list[Unit]]:
    """``todo`` in the tasks it is sent as: up to ``largest`` units each while many
    remain, then fewer (a quarter of the remainder per worker), the last ones one
    by one, so that no worker waits long on another's last task."""
    i = 0
    while i < len(todo):
        size = max(1, min(largest, (len(todo) - i) // (4 * max(workers, 1))))
        yield todo[i : i + size]
        i += size


def unit_results(units: list[tuple[str, Any]], task: tuple, as_text: bool) -> list[tuple]:
    """:func:`unit_result` of each (path, record) of one task, in order."""
    return [unit_result(path, task, record, as_text) for path, record in units]


def _stream(client, todo: list[Unit], task: tuple, window: int, sink, counts, progress) -> None:
    """Run ``todo`` on ``client`` in :func:`chunks`, at most ``window`` tasks in
    flight, writing each unit's rows to ``sink`` as its task finishes."""
    from dask.distributed import as_completed

    workers = len(client.scheduler_info().get("workers", {}))
    pending = chunks(todo, workers)
    as_text = isinstance(sink, CsvSink)

    def submit(chunk: list[Unit]):
        units = [(path, record) for _, path, record in chunk]
        return client.submit(unit_results, units, task, as_text, pure=False)

    running = as_completed([submit(c) for c in _take(pending, window)])
    finished = 0
    with _interrupt_flag() as interrupted:
        while not running.is_empty():
            if interrupted.is_set():
                raise KeyboardInterrupt  # here, outside any call into Dask
            batch = running.next_batch(block=False)
            if not batch:  # wait as as_completed does: woken by the next result
                with running.thread_condition:
                    running.thread_condition.wait(timeout=0.1)
                continue
            for fut in batch:
                results = fut.result()
                fut.release()
                for rows, tallied in results:
                    _written(sink, rows, counts, tallied)
                    finished += 1
                    if progress:
                        progress(finished, len(todo), counts["rows"], counts["pair_steps"])
                for c in _take(pending, 1):
                    running.add(submit(c))


def tally(rows: list[dict[str, Any]]) -> dict[str, int]:
    """One unit's counts: rows, errors (error rows), failed (1 if only error rows),
    nothing (1 if nothing to evaluate), pair_steps."""
    return {
        "rows": len(rows),
        "errors": sum(1 for r in rows if r.get("error")),
        "failed": int(all(r.get("error") for r in rows)),
        "nothing": int(all(is_nothing(r) for r in rows)),
        # an all-pairs unit's first row carries the pair-steps of every pair considered
        "pair_steps": rows[0].get("_unit_steps") or sum(r.get("_steps") or 0 for r in rows),
    }


def _written(
    sink,
    rows: list[dict[str, Any]] | str,
    counts: dict[str, int],
    tallied: dict[str, int] | None = None,
) -> None:
    """Write one unit's rows (or their CSV text, with their ``tallied`` counts) and
    count them."""
    sink.write(rows)
    for key, value in (tallied or tally(rows)).items():
        counts[key] += value


@contextmanager
def _interrupt_flag() -> Iterator[threading.Event]:
    """While the block runs, SIGINT (Ctrl-C) sets the event instead of raising
    KeyboardInterrupt wherever the main thread is (inside Dask's own waits, that
    leaves an error logged by its event loop); the block raises it itself."""
    import signal

    flag = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return
    before = signal.signal(signal.SIGINT, lambda *_: flag.set())
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, before)


def _local_cluster(local_cluster, workers: int):
    """A cluster of ``workers`` processes (``LOCAL_CONFIG``) that ignore SIGINT:
    Ctrl-C reaches the whole process group, and only this process answers it (it
    stops the run; the workers would each print a traceback)."""
    import signal

    import dask

    def start():
        with dask.config.set(LOCAL_CONFIG):  # read as the scheduler and workers start
            return local_cluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                # the scheduler's HTTP server (health checks, no dashboard) on any free
                # port: a run beside another cluster neither clashes on 8787 nor warns
                scheduler_kwargs={"dashboard_address": ":0"},
            )

    if threading.current_thread() is not threading.main_thread():
        return start()
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited by the processes
    try:
        return start()
    finally:
        signal.signal(signal.SIGINT, before)


def connect(scheduler: str, timeout: float = CONNECT_TIMEOUT):
    """A Dask client of the scheduler at ``scheduler`` (``tcp://HOST:PORT`` or
    ``HOST:PORT``); :class:`BatchError` in at most about ``timeout`` s if it does
    not answer. A TCP address is probed first, so a closed port fails at once."""
    from dask.distributed import Client

    address = scheduler if "://" in scheduler else f"tcp://{scheduler}"
    parts = urlsplit(address)
    try:
        host, port = parts.hostname, parts.port or 8786
    except ValueError:
        raise BatchError(f"--scheduler {scheduler}: not an address tcp://HOST:PORT") from None
    if parts.scheme == "tcp" and host:
        try:
            socket.create_connection((host, port), timeout=timeout).close()
        except OSError as err:
            raise BatchError(f"--scheduler {scheduler}: cannot connect ({err})") from None
    # Client's own timeout does not cover a server that accepts and never answers:
    # wait for it in a daemon thread, which cannot keep the process alive.
    result: dict[str, Any] = {}

    def attempt() -> None:
        try:
            result["client"] = Client(address, timeout=f"{timeout}s")
        except Exception as err:  # noqa: BLE001 - reported below as one line
            result["error"] = err

    thread = threading.Thread(target=attempt, daemon=True)
    thread.start()
    thread.join(timeout + 1.0)
    if "client" in result:
        return result["client"]
    why = f" ({result['error']})" if "error" in result else ""
    raise BatchError(
        f"--scheduler {scheduler}: no Dask scheduler answered within {timeout:g} s{why}"
    )


def _take(it, n: int) -> list:
    out = []
    for _ in range(n):
        try:
            out.append(next(it))
        except StopIteration:
            break
    return out


class TextProgress:
    """A one-line progress bar on stderr: units done (files or records), rows, and
    pair-steps per second since the first unit finished."""

    def __init__(self, stream=None):
        self.stream, self.first = stream, None

    def __call__(self, done: int, total: int, rows: int, pair_steps: int = 0) -> None:
        stream = self.stream or sys.stderr
        now = time.perf_counter()
        if self.first is None:
            self.first = (now, pair_steps)
        t0, s0 = self.first
        rate = f", {(pair_steps - s0) / (now - t0):,.0f} pair-steps/s" if now > t0 else ""
        width = 30
        filled = int(width * done / max(total, 1))
        stream.write(
            f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} records, {rows} rows{rate}"
        )
        if done == total:
            stream.write("\n")
        stream.flush()


# --- reading results ----------------------------------------------------------------


def read_results(path: str | Path) -> list[dict[str, Any]]:
    """Rows of a results CSV or parquet, numbers as floats (None where empty)."""
    p = Path(path)
    if not p.exists():
        raise ScenarioError(str(p), "", "no such file")
    if p.suffix.lower() == ".parquet":
        import pyarrow.parquet as pq

        try:
            names = pq.read_schema(p).names
        except Exception:  # noqa: BLE001 - any unreadable file is refused the same way
            names = []
        if names != list(COLUMNS):
            raise ScenarioError(str(p), "", "not a trajeval-viz results file")
        return pq.read_table(p).to_pylist()
    if p.suffix.lower() != ".csv":
        raise ScenarioError(str(p), "", "results must be .csv or .parquet")
    with p.open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        if reader.fieldnames is None or "scenario" not in reader.fieldnames:
            raise ScenarioError(str(p), "header", "not a trajeval-viz results file")
        rows = []
        for r in reader:
            for k in NUMERIC:
                v = r.get(k, "")
                try:
                    r[k] = float(v) if v not in ("", None) else None
                except ValueError:
                    raise ScenarioError(
                        str(p), k, f"not a number: {v!r}", reader.line_num
                    ) from None
            rows.append(r)
    return rows


def top(path: str | Path, by: str = "max_int", n: int = 20) -> list[dict[str, Any]]:
    """The ``n`` rows with the worst ``by``, worst first: the smallest of a measure
    whose higher values are better (min_ttc, pet, headways), else the largest
    (error rows and empty values left out)."""
    if by not in NUMERIC:
        raise ScenarioError("--by", by, f"must be one of {', '.join(NUMERIC)}")
    rows = [r for r in read_results(path) if not r.get("error") and r.get(by) is not None]
    order = worst_first(by)
    return sorted(rows, key=lambda r: order(r[by]))[:n]


def time_of(by: str) -> str:
    """The column that tells when a row's ``by`` value is reached (t_max_int when none)."""
    m = measure(by)
    return m.at if m is not None and m.at else "t_max_int"


def app_command(row: dict[str, Any], by: str = "max_int") -> str:
    """The command line that opens this interaction in the debugger at the time of
    its ``by`` value (its worst Int by default); a tfrecord's record by its index
    (``--scenario``)."""
    import shlex

    t, other = row.get(time_of(by)), row.get("other")
    file, index = scenario_ref(str(row["scenario"]))
    return (
        f"trajeval-viz app {shlex.quote(file)}"
        + (f" --scenario {index}" if index is not None else "")
        + f" --ego {shlex.quote(str(row['ego']))}"
        + (f" --against {shlex.quote(str(other))}" if other else "")
        + (f" --time {t:.2f}" if t is not None else "")
    )
