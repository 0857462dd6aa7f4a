"""Batch evaluation of many scenario files on Dask, streamed to CSV or parquet.

One row per ego-other pair (``COLUMNS``); a file that cannot be read or
evaluated becomes one row with ``error`` filled. Results are written as each
scenario finishes, so memory stays flat, and a re-run with the same output
skips the scenarios already in it.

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
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from .scenario.errors import ScenarioError

COLUMNS = (
    "scenario",
    "ego",
    "other",
    "max_int",
    "t_max_int",
    "min_gap",
    "overlap_s",
    "c_safe",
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
NUMERIC = COLUMNS[3:14]  # max_int ... q
SUFFIXES = (".json", ".csv", ".parquet")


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
            if f.suffix.lower() not in SUFFIXES or f.resolve() in skip:
                continue
            if f.name.startswith("log_map_archive_") or f.name.endswith(".session.json"):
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


def evaluate_file(
    path: str, ego: str = "AV", changes: dict[str, Any] | None = None
) -> list[dict[str, Any]]:
    """All rows of one scenario file (runs on a worker; never raises for bad input).

    ego: ``"AV"`` the scenario's own ego (AV for Argoverse 2, the file's ``ego``
    for native JSON, the first track for INTERACTION), ``"focal"`` the Argoverse
    2 focal track, ``"all"`` every non-candidate agent in turn, or an agent id.
    """
    from .evaluation import CANDIDATE, evaluate
    from .scenario import load_scenario

    changes = changes or {}
    params_text = json.dumps(changes, sort_keys=True)
    method = changes.get("method", "")
    try:
        sc = load_scenario(path, **({"ego": "focal"} if ego == "focal" else {}))
        sc = sc.with_params(**changes) if changes else sc
        method = sc.params.method
        if ego == "all":
            egos = [a.id for a in sc.agents if a.type != CANDIDATE and a.t.size >= 3]
        elif ego in ("AV", "focal"):
            egos = [sc.ego]
        else:
            sc.agent(ego)
            egos = [ego]
        rows = []
        for e in egos:
            rows += pair_rows(evaluate(sc, ego=e), str(path), params_text)
        return rows or [_error_row(path, "no opponents to evaluate", method, params_text)]
    except Exception as err:  # noqa: BLE001 - a bad file is a row, the batch goes on
        text = str(err) if isinstance(err, ScenarioError) else f"{type(err).__name__}: {err}"
        return [_error_row(path, text, method, params_text)]


def pair_rows(ev, scenario: str, params: str = "{}") -> list[dict[str, Any]]:
    """The rows (``COLUMNS``, plus ``_steps``: the pair's time steps) of one evaluation."""
    d = ev.to_dict()
    common = {
        "scenario": scenario,
        "ego": d["ego"],
        "method": ev.params.method,
        "params": params,
        "error": "",
        **{k: d["comfort"][k] for k in ("j_long_max", "j_lat_max", "c_longi", "c_lat")},
        "t_global": d["t_global"],
        "q": d["q"],
    }
    return [
        {
            **common,
            "other": pr["other"],
            "_steps": len(pr["t"]),
            **{k: pr[k] for k in ("max_int", "t_max_int", "min_gap", "overlap_s", "c_safe")},
        }
        for pr in d["pairs"]
    ]


def _error_row(path: str, error: str, method: str, params: str) -> dict[str, Any]:
    row = dict.fromkeys(COLUMNS)
    row.update(scenario=str(path), method=method, params=params, error=error.replace("\n", " "))
    return row


# --- output ----------------------------------------------------------------------


class CsvSink:
    """Appends rows to a CSV, one flushed write per scenario."""

    def __init__(self, path: Path):
        self.path = path
        self.done = self._existing()
        new = not path.exists() or path.stat().st_size == 0
        self.fh = path.open("a", newline="", encoding="utf-8")
        if new:
            self.fh.write(",".join(COLUMNS) + "\n")
            self.fh.flush()

    def _existing(self) -> set[str]:
        if not self.path.exists():
            return set()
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
        return {r["scenario"] for r in csv.DictReader(io.StringIO(text))}

    def write(self, rows: list[dict[str, Any]]) -> None:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=COLUMNS)
        for r in rows:
            writer.writerow({k: _csv_value(r.get(k)) for k in COLUMNS})
        self.fh.write(buf.getvalue())
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def close(self) -> None:
        self.fh.close()


def _csv_value(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, float) and not math.isfinite(v):
        return repr(v)
    return v


class ParquetSink:
    """Keeps finished scenarios as part files; rewrites OUT atomically on each flush."""

    def __init__(self, path: Path, flush_every: float = 5.0):
        import pyarrow.parquet as pq

        self.pq = pq
        self.path, self.parts = path, path.with_name(path.name + ".parts")
        self.parts.mkdir(exist_ok=True)
        self.flush_every, self._last = flush_every, time.monotonic()
        self.done: set[str] = set()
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
            self.done |= set(pq.read_table(path, columns=["scenario"]).column(0).to_pylist())
        for part in self.parts.glob("*.parquet"):
            self.done |= set(pq.read_table(part, columns=["scenario"]).column(0).to_pylist())
        self._count = len(list(self.parts.glob("*.parquet")))

    def write(self, rows: list[dict[str, Any]]) -> None:
        self.pq.write_table(_table(rows), self.parts / f"{self._count:08d}.parquet")
        self._count += 1
        if time.monotonic() - self._last > self.flush_every:
            self.flush()

    def flush(self) -> None:
        import pyarrow as pa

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
    workers: int = 2,
    scheduler: str | None = None,
    progress: Callable[[int, int, int], None] | None = None,
) -> dict[str, int]:
    """Evaluate every scenario under ``inputs`` on Dask and stream rows to ``out``.

    A local cluster of ``workers`` processes unless ``scheduler`` names an
    existing one. Returns counts: scenarios, skipped (already in ``out``),
    rows, errors, pair_steps (time steps evaluated over all pairs).
    """
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ScenarioError(
            "--scheduler", "", "batch needs Dask: pip install 'trajeval-viz[batch]'"
        ) from None
    out = Path(out)
    files = discover(inputs, exclude=[out])
    sink = open_sink(out)
    todo = [f for f in files if str(f) not in sink.done]
    counts = {
        "scenarios": len(files),
        "skipped": len(files) - len(todo),
        "rows": 0,
        "errors": 0,
        "pair_steps": 0,
    }
    cluster = None
    if not todo:
        sink.close()
        return counts
    try:
        if scheduler:
            client = Client(scheduler, timeout="20s")
        else:
            cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
            client = Client(cluster)
        window = max(4 * max(workers, 1), 8)  # bounded number of tasks in flight
        pending = iter(todo)
        running = as_completed(
            [
                client.submit(evaluate_file, str(f), ego, changes, pure=False)
                for f in _take(pending, window)
            ]
        )
        finished = 0
        for fut in running:
            rows = fut.result()
            fut.release()
            sink.write(rows)
            finished += 1
            counts["rows"] += len(rows)
            counts["errors"] += sum(1 for r in rows if r.get("error"))
            counts["pair_steps"] += sum(r.get("_steps") or 0 for r in rows)
            if progress:
                progress(finished, len(todo), counts["rows"])
            for f in _take(pending, 1):
                running.add(client.submit(evaluate_file, str(f), ego, changes, pure=False))
        client.close()
    finally:
        sink.close()
        if cluster is not None:
            cluster.close()
    return counts


def _take(it, n: int) -> list:
    out = []
    for _ in range(n):
        try:
            out.append(next(it))
        except StopIteration:
            break
    return out


def text_progress(done: int, total: int, rows: int, stream=sys.stderr) -> None:
    """A one-line progress bar on stderr."""
    width = 30
    filled = int(width * done / max(total, 1))
    stream.write(
        f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} scenarios, {rows} rows"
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
    """The ``n`` rows with the largest ``by`` (error rows and empty values left out)."""
    if by not in NUMERIC:
        raise ScenarioError("--by", by, f"must be one of {', '.join(NUMERIC)}")
    rows = [r for r in read_results(path) if not r.get("error") and r.get(by) is not None]
    return sorted(rows, key=lambda r: -r[by])[:n]


def app_command(row: dict[str, Any]) -> str:
    """The command line that opens this interaction in the debugger at its worst time."""
    import shlex

    t = row.get("t_max_int")
    return (
        f"trajeval-viz app {shlex.quote(str(row['scenario']))} --ego {shlex.quote(str(row['ego']))}"
        f" --against {shlex.quote(str(row['other']))}"
        + (f" --time {t:.2f}" if t is not None else "")
    )
