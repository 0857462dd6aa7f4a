"""The last bad inputs of issue 23: each exits 2 with one line on stderr and
writes nothing (Ctrl-C during a batch: one line, exit 130, the CSV resumes)."""

import builtins
import io
import math
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from trajeval_viz.data import DATA_DIR

import trajeval_viz as tv
from trajeval_viz.cli import main
from trajeval_viz.limits import PARAM_BOUNDS

EXAMPLES = DATA_DIR / "examples"


def one_line_error(capsys, argv, message, tmp_path=None):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (code, out, err)
    assert err.count("\n") == 1 and err.startswith("trajeval-viz: error: "), err
    assert message in err, err
    if tmp_path is not None:
        assert list(tmp_path.iterdir()) == []  # nothing written


@pytest.mark.parametrize(
    "argv, message",
    [
        (["evaluate", "--set", "ttc_th=1e308"], "params.ttc_th: must be at most 60 s"),
        (["optimize", "--set", "ttc_th=1e308"], "params.ttc_th: must be at most 60 s"),
        (["record", "-o", "{tmp}/r.rrd", "--set", "ttc_th=1e308"], "params.ttc_th: must be at"),
        (["evaluate", "--set", "width=1e300", "--method", "exact"], "params.width: must be at"),
        (["evaluate", "--set", "ttc_th=1e200"], "got 1e+200"),
        (["evaluate", "--set", "d_safe=1e308"], "params.d_safe: must be at most 100 m"),
        (["evaluate", "--set", "length=1e308"], "params.length: must be at most 100 m"),
        (["optimize", "--set", "v_max=1e308"], "params.v_max: must be at most 100 m/s"),
        (["optimize", "--set", "a_min=-1e300"], "params.a_min: must be at least -50 m/s^2"),
        (["batch", "{tmp}", "--out", "{tmp}/r.csv", "--set", "d_safe=1e308"], "params.d_safe"),
        (["evaluate", "--set", "w2=1e308"], "params.w2: must be at most 1e+12 ("),
        (["optimize", "--set", "w1=1e13"], "params.w1: must be at most 1e+12 per s ("),
        (["evaluate", "--set", "beta.M=1e300"], "params.beta.M: must be in [1e-06, 1e+06] ("),
        (["evaluate", "--set", "psi.M=1e-9"], "params.psi.M: must be in [1e-06, 1e+06] ("),
        (["evaluate", "--set", "dt=1e-300"], "horizon / dt = 3e+301 planning steps"),
        (
            ["evaluate", "--method", "exact", "--set", "method=paper"],
            "--method exact and --set method=paper disagree; give one",
        ),
        (
            ["evaluate", "--set", "savgol_window=10001"],
            "params.savgol_window: 10001 samples is longer than the ego's track ego (134 "
            "samples); choose an odd window of at most 133",
        ),
        (
            ["evaluate", str(EXAMPLES / "straight_road.csv"), "--set", "savgol_window=10001"],
            "longer than the ego's track 1 (121 samples)",
        ),
    ],
)
def test_meaningless_parameters_are_one_line(tmp_path, capsys, argv, message):
    one_line_error(capsys, [a.format(tmp=tmp_path) for a in argv], message, tmp_path)


def test_the_same_method_twice_is_no_conflict(capsys):
    assert main(["evaluate", "--method", "exact", "--set", "method=exact"]) == 0
    assert "method exact" in capsys.readouterr().out


def test_every_method_is_finite_and_quiet_at_the_bounds():
    """At the largest magnitudes the bounds allow, every metric is finite and no
    numpy warning is raised (beyond them the zones' arithmetic overflowed)."""
    sc = tv.load_scenario("intersection_yield")
    most = {k: (-b if k == "a_min" else b) for k, (b, *_) in PARAM_BOUNDS.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for method in ("paper", "paper-literal", "exact"):
            ev = tv.evaluate(sc, method=method, **most)
            values = [ev.q, ev.c_safe, ev.c_longi, ev.c_lat, ev.t_global]
            values += [p.max_int for p in ev.pairs]
            assert np.isfinite(values).all(), (method, values)
        res = tv.optimize(sc, particles=6, iterations=3, v_max=100.0, a_min=-50.0, a_max=50.0)
        assert np.isfinite(res.after.q)


def test_q_and_its_shares_stay_finite_at_the_bounds_of_the_weights_and_shapes():
    """The largest weights with the steepest shaping (a vast overlap, jerks far over
    their thresholds): Q is a float, each term's share a number, and the 'why'
    line prints a percentage (w2 = 1e308 printed 'nan%' before the bounds)."""
    from trajeval_viz.limits import MAX_WEIGHT, SHAPE_BOUNDS

    low, high = SHAPE_BOUNDS
    sc = tv.load_scenario("intersection_yield")
    shapes = [
        {"beta": {"M": high, "p": high, "alpha": low}, "psi": {"M": low, "p": high}},
        {"beta": {"M": high, "p": high, "alpha": high}, "psi": {"M": high, "p": high}},
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for shape in shapes:
            ev = tv.evaluate(
                sc, w1=MAX_WEIGHT, w2=MAX_WEIGHT, ttc_th=60.0, tau_long=0.01, tau_lat=0.01, **shape
            )
            assert math.isfinite(ev.q) and ev.q > 0
            shares = list(ev.term_shares.values())
            assert np.isfinite(shares).all() and sum(shares) == pytest.approx(1.0)
            why = ev.explain()
            assert "nan" not in why and "inf" not in why and "dominates Q (" in why


def test_a_footprint_in_a_file_above_the_bound_names_the_agent(tmp_path, capsys):
    text = (DATA_DIR / "intersection_yield.json").read_text()
    bad = tmp_path / "huge.json"
    bad.write_text(text.replace('"length": 4.5', '"length": 1e300', 1))
    assert text.count('"length": 4.5') >= 1
    one_line_error(capsys, ["evaluate", str(bad)], "length: must be at most 100 m")


def test_a_fifo_is_refused_not_read(tmp_path, capsys):
    fifo = tmp_path / "some_fifo.json"
    os.mkfifo(fifo)
    one_line_error(capsys, ["evaluate", str(fifo)], "some_fifo.json: not a regular file")


@pytest.fixture
def unreadable(monkeypatch):
    """``deny(name)``: opening any file called ``name`` raises PermissionError, as
    for a file without read permission (tests run as root, whom chmod does not stop)."""
    real = io.open

    def deny(name: str) -> None:
        def guarded(file, *args, **kwargs):
            if isinstance(file, str | os.PathLike) and Path(file).name == name:
                raise PermissionError(13, "Permission denied", str(file))
            return real(file, *args, **kwargs)

        monkeypatch.setattr(io, "open", guarded)
        monkeypatch.setattr(builtins, "open", guarded)

    return deny


@pytest.mark.parametrize(
    "source",
    [
        DATA_DIR / "intersection_yield.json",
        EXAMPLES / "straight_road.csv",
        EXAMPLES / "scenario_straight_road.parquet",  # its map is the unreadable one
        "x.tfrecord",
        "x.pkl",
        "x.xml",
    ],
)
def test_an_unreadable_file_is_one_line(tmp_path, capsys, unreadable, source):
    path = tmp_path / Path(source).name
    if isinstance(source, Path):
        shutil.copy(source, path)
    else:
        path.write_bytes(b"\0" * 64)
    denied = path.name
    if path.suffix == ".parquet":
        denied = "log_map_archive_x.json"
        (tmp_path / denied).write_text("{}")
    unreadable(denied)
    one_line_error(capsys, ["evaluate", str(path)], f"{denied}: cannot read it (Permission denied)")


def test_a_folder_where_the_av2_map_should_be(tmp_path, capsys):
    shutil.copy(EXAMPLES / "scenario_straight_road.parquet", tmp_path)
    (tmp_path / "log_map_archive_x.json").mkdir()
    one_line_error(
        capsys,
        ["evaluate", str(tmp_path / "scenario_straight_road.parquet")],
        "log_map_archive_x.json: is a directory, not a map",
    )


UNWRITABLE = Path("/sys")  # not writable even by root


@pytest.mark.skipif(os.access(UNWRITABLE, os.W_OK) and os.getuid() != 0, reason="needs /sys")
@pytest.mark.parametrize(
    "argv, flag",
    [
        (["record", "-o", "/sys/r.rrd"], "--output /sys/r.rrd"),
        (["optimize", "--out", "/sys/o.json"], "--out /sys/o.json"),
        (["batch", str(DATA_DIR), "--out", "/sys/r.csv"], "--out /sys/r.csv"),
    ],
)
def test_an_output_that_cannot_be_written_is_refused_before_any_work(capsys, argv, flag):
    started = time.perf_counter()
    one_line_error(capsys, argv, f"{flag}: cannot write there (Permission denied)")
    assert time.perf_counter() - started < 1.0  # refused before the work


def test_a_half_written_scenario_is_never_left(tmp_path, monkeypatch):
    from trajeval_viz.scenario import native

    sc = tv.load_scenario("straight_road")
    out = tmp_path / "o.json"
    out.write_text("old")

    def fail(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(native, "scenario_to_dict", fail)
    with pytest.raises(OSError):
        native.save_native(sc, out, overwrite=True)
    assert out.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["o.json"]


def test_resuming_a_batch_with_another_set_is_refused(tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    folder = tmp_path / "in"
    folder.mkdir()
    shutil.copy(DATA_DIR / "straight_road.json", folder / "a.json")
    out = tmp_path / "r.csv"
    assert main(["batch", str(folder), "--out", str(out), "--workers", "1"]) == 0
    shutil.copy(DATA_DIR / "intersection_yield.json", folder / "b.json")
    before = out.read_text()
    capsys.readouterr()
    code = main(["batch", str(folder), "--out", str(out), "--set", "ttc_th=3", "--workers", "1"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert f"{out} holds 2 rows with no --set, this run has --set ttc_th=3" in err
    assert out.read_text() == before
    # so is another --types: the rows would hold other opponents
    assert main(["batch", str(folder), "--out", str(out), "--types", "Car", "--workers", "1"]) == 2
    assert "this run has --types car: resume with the same" in capsys.readouterr().err
    assert out.read_text() == before
    # the same --set resumes
    assert main(["batch", str(folder), "--out", str(out), "--workers", "1"]) == 0
    assert out.read_text().count("\n") > before.count("\n")


def test_ctrl_c_during_a_batch_is_one_line_and_the_csv_resumes(tmp_path):
    pytest.importorskip("dask.distributed")
    folder = tmp_path / "in"
    folder.mkdir()
    for i in range(40):
        shutil.copy(DATA_DIR / "intersection_yield.json", folder / f"s{i:02d}.json")
    out = tmp_path / "r.csv"
    argv = [sys.executable, "-m", "trajeval_viz", "batch", str(folder), "--out", str(out)]
    proc = subprocess.Popen(
        argv + ["--workers", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, signalled as a terminal does
    )
    deadline = time.monotonic() + 60
    while not (out.exists() and out.read_text().count("\n") >= 3):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    last = err.strip().splitlines()[-1]
    assert last == (
        f"trajeval-viz: interrupted; the finished scenarios are in {out}: run the same "
        "command to resume"
    )
    rows = out.read_text().count("\n") - 1
    assert 2 <= rows < 40
    done = subprocess.run(argv + ["--workers", "1"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert f"40 scenarios ({rows} already in {out}" in done.stdout
    assert out.read_text().count("\n") == 41
