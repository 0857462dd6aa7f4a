"""Every record of a Waymo shard is a unit of the batch: its rows, resume per
record, and a damaged, cut or CRC-mismatched record as one error row."""

import socket
import struct

import pytest
from trajeval_viz.data.generate import straight_road, tfrecord, traffic, waymo_scenario

from trajeval_viz.batch import (
    app_command,
    evaluate_file,
    read_results,
    run_batch,
    unit_key,
    units,
)

IDS = ("aaa", "bbb", "ccc", "ddd")


def shard(tmp_path, name="train.tfrecord-00000-of-00001", ids=IDS):
    """A shard of len(ids) records (the straight road; record 2 a 12-agent scene)."""
    recs = [
        waymo_scenario(traffic(12, seed=1) if k == 2 else straight_road(), scenario_id=s)
        for k, s in enumerate(ids)
    ]
    f = tmp_path / name
    f.write_bytes(tfrecord(recs))
    return f, recs


def offsets(recs):
    """The byte offset of each record's header in the shard."""
    out, pos = [], 0
    for r in recs:
        out.append(pos)
        pos += 16 + len(r)
    return out


def test_every_record_is_a_unit_named_file_index_and_id(tmp_path):
    f, recs = shard(tmp_path)
    work, broken = units([f])
    assert not broken and [u[0] for u in work] == [f"{f}#{i}" for i in range(4)]
    for key, path, record in work:
        rows = evaluate_file(path, record=record)
        index = record[0]
        assert {r["scenario"] for r in rows} == {f"{f}#{index} ({IDS[index]})"}
        assert all(not r["error"] for r in rows)
        assert {unit_key(r["scenario"]) for r in rows} == {key}
    # record 2 is its own scenario, read at its offset: 11 opponents of the SDC
    rows = evaluate_file(str(f), record=work[2][2])
    assert len(rows) == 11
    # an ego id, and the refusal of "focal", as for a whole file
    assert {r["ego"] for r in evaluate_file(str(f), ego="5", record=work[2][2])} == {"5"}
    (focal,) = evaluate_file(str(f), ego="focal", record=work[2][2])
    assert "ego: unknown agent id 'focal'" in focal["error"]
    cmd = app_command(rows[0])
    assert cmd.startswith(f"trajeval-viz app {f} --scenario 2 --ego {rows[0]['ego']} --against")


def test_shard_run_resumes_per_record(tmp_path, recwarn):
    f, _ = shard(tmp_path)
    out = tmp_path / "r.csv"
    taken = socket.socket()  # Dask's usual port in use (another run, a notebook's cluster)
    try:
        taken.bind(("127.0.0.1", 8787))
        taken.listen()
    except OSError:
        pass  # in use already
    try:
        first = run_batch([f], out, workers=2)  # one shard, its records spread over both
    finally:
        taken.close()
    assert not [w for w in recwarn if "already in use" in str(w.message)]  # any free port
    assert first["scenarios"] == 4 and first["failed"] == 0
    rows = read_results(out)
    assert sorted({r["scenario"] for r in rows}) == [f"{f}#{i} ({s})" for i, s in enumerate(IDS)]
    # a longer shard under the same name: only the new record runs
    f2, _ = shard(tmp_path, ids=(*IDS, "eee"))
    assert f2 == f
    again = run_batch([f], out, workers=1)
    assert again["scenarios"] == 5 and again["skipped"] == 4
    assert {r["scenario"] for r in read_results(out)} >= {f"{f}#4 (eee)"}


def test_a_damaged_record_is_one_error_row_and_the_next_are_read(tmp_path):
    f, recs = shard(tmp_path)
    data = bytearray(f.read_bytes())
    data[offsets(recs)[1] + 12 + 20] ^= 0xFF  # inside record 1's data: its CRC fails
    f.write_bytes(bytes(data))
    work, broken = units([f])
    assert len(work) == 4 and not broken  # the framing is sound
    rows = {k: evaluate_file(p, record=r) for k, p, r in work}
    (bad,) = rows[f"{f}#1"]
    assert bad["scenario"] == f"{f}#1"
    assert "record[1]: CRC mismatch in the data" in bad["error"]
    for i in (0, 2, 3):
        assert all(not r["error"] for r in rows[f"{f}#{i}"])


@pytest.mark.parametrize("case", ["cut mid-record", "cut in a header", "length crc"])
def test_a_cut_or_broken_framing_keeps_the_records_before_it(tmp_path, case):
    f, recs = shard(tmp_path)
    data = bytearray(f.read_bytes())
    at = offsets(recs)[2]
    if case == "cut mid-record":
        data = data[: at + 12 + len(recs[2]) // 2]
        why = r"record[2]: truncated: "
    elif case == "cut in a header":
        data = data[: at + 5]
        why = "record[2]: truncated: 5 bytes where a header needs 12"
    else:
        data[at] ^= 0x01  # the length no longer matches its CRC
        why = "record[2]: CRC mismatch in the length"
    f.write_bytes(bytes(data))
    work, broken = units([f])
    assert [u[0] for u in work] == [f"{f}#0", f"{f}#1"]
    (row,) = broken
    assert row["scenario"] == f"{f}#2" and why in row["error"]
    out = tmp_path / "r.csv"
    counts = run_batch([f], out, workers=1)
    assert counts["scenarios"] == 3 and counts["failed"] == 1
    got = read_results(out)
    assert [r["scenario"] for r in got if r["error"]] == [f"{f}#2"]
    assert {r["scenario"] for r in got if not r["error"]} == {f"{f}#0 (aaa)", f"{f}#1 (bbb)"}
    # resumed: the error is tried again and replaced, not repeated
    again = run_batch([f], out, workers=1)
    assert again["skipped"] == 2 and again["retried"] == 1
    assert [r["scenario"] for r in read_results(out) if r["error"]] == [f"{f}#2"]


def test_not_a_tfrecord_is_one_error_row(tmp_path):
    f = tmp_path / "x.tfrecord"
    f.write_bytes(struct.pack("<Q", 5) + b"garbage!")
    work, (row,) = units([f])
    assert not work and row["scenario"] == f"{f}#0" and "CRC mismatch" in row["error"]
