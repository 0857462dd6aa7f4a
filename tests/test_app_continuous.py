"""The debugger shows where the samples lied: a contact between two samples that
both show a gap (continuous=True), on the plot, in the scene and in the words."""

import json

import numpy as np
import pytest
from test_continuous import slipping_scenario


@pytest.fixture()
def app(tmp_path, open_app):
    _, _, _, data = slipping_scenario()
    path = tmp_path / "slip.json"
    path.write_text(json.dumps(data))
    return open_app(path)


def test_a_missed_contact_is_marked_named_and_drawn(app):
    assert app.s.evaluation.worst.max_int < 0  # the samples show only gaps
    assert not app.s.contact_warning and "missed contact" not in app.readout.int_legend.content
    app.params.continuous.value = True
    pair = app.s.evaluation.pair("fast")
    assert pair.missed_contact and app.s.params.continuous
    assert "touch between the samples" in app.readout.explain.content
    first = next(m for m in app.s.moments if m.key == "first_contact")
    assert first.t == pytest.approx(pair.first_contact_t)
    assert any(o.startswith("1st contact") for o in app.readout.jump.options)
    labels = [s["label"] for s in app.readout.int_plot.series]
    t, marks = (
        app.readout.int_plot.data[0],
        app.readout.int_plot.data[labels.index("missed contact")],
    )
    (at,) = np.flatnonzero(np.isfinite(marks))  # one mark, on the zero line
    assert marks[at] == 0.0 and abs(t[at] - pair.first_contact_t) <= 0.5  # the nearest 1 s step
    assert "missed by the samples" in app.readout.int_legend.content
    assert app.scene.handles["labels/contact"].visible  # both zones at the contact time
    assert app.scene.handles["labels/contact_at"].text.startswith("missed contact")
    app.params.continuous.value = False
    assert not app.s.contact_warning and not app.scene.handles["labels/contact"].visible


def test_a_recording_marks_the_missed_contact(tmp_path):
    from test_recording import read, verify

    import trajeval_viz as tv
    from trajeval_viz.recording import record

    sc, _, _, _ = slipping_scenario()
    ev = tv.evaluate(sc, continuous=True)
    pair = ev.pair("fast")
    out = record(ev, tmp_path / "slip.rrd")
    verify(out)
    _, rows, chunks, _ = read(out)
    assert rows["/int/fast/missed"] == 1 and rows["/world/contacts/fast"] == 1
    (chunk,) = [c for c in chunks["/world/contacts/fast"] if not c.is_static]
    batch = chunk.to_record_batch()
    nanoseconds = batch.column("time").cast("int64").to_pylist()[0]
    assert nanoseconds / 1e9 == pytest.approx(pair.first_contact_t, abs=1e-6)
    plain = record(tv.evaluate(sc), tmp_path / "plain.rrd")
    assert "/int/fast/missed" not in read(plain)[1]  # only with the continuous check
