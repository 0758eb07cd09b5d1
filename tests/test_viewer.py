"""The 3-D view (stewart.figures.viewer, the extra ``viewer``): recordings written to .rrd files and
read back with rerun's own reader, entity by entity and value by value.

Every socket read of the live HIL case is bounded by the client's timeout.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import stewart
from stewart import hil
from stewart.figures import viewer

rr = pytest.importorskip("rerun")
from rerun.chunk import RrdReader  # noqa: E402


def read(path: Path) -> dict[str, dict[str, np.ndarray]]:
    """Entity -> column -> values, from the recording as rerun reads it: time-indexed rows
    sorted by ``time`` (s), static rows under ``static:`` + the column's name."""
    import pyarrow as pa

    cols: dict[str, dict[str, list[Any]]] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        batch = chunk.to_record_batch()
        entity = cols.setdefault(chunk.entity_path.lstrip("/"), {})
        for name in batch.schema.names:
            if name == "rerun.controls.RowId":
                continue
            column = batch.column(name)
            if name == "time":
                values = (np.asarray(column.cast(pa.int64())) * 1e-9).tolist()
            else:
                values = column.to_pylist()
            key = f"static:{name}" if chunk.is_static else name
            entity.setdefault(key, []).extend(values)
    out: dict[str, dict[str, np.ndarray]] = {}
    for entity, columns in cols.items():
        order = np.argsort(columns["time"], kind="stable") if "time" in columns else None
        out[entity] = {}
        for key, values in columns.items():
            if order is not None and not key.startswith("static:"):
                values = [values[i] for i in order]
            try:
                out[entity][key] = np.asarray(values, dtype=float)
            except (TypeError, ValueError):
                out[entity][key] = np.asarray(values, dtype=object)
    return out


def seconds(col: np.ndarray) -> np.ndarray:
    return np.asarray(col, dtype=float)


@pytest.fixture(scope="module")
def run() -> tuple[stewart.Platform, stewart.SimulationResult]:
    p = stewart.Platform.default()
    r = stewart.simulate(
        p,
        stewart.Trajectory.case2_printed(),
        stewart.Controller.pd_plus(kp=4000.0, kd=150.0),
        duration=0.2,
    )
    return p, r


def test_a_result_round_trips_through_an_rrd(
    run: tuple[stewart.Platform, stewart.SimulationResult], tmp_path: Path
) -> None:
    """Every tick's pose, legs, margins and signals come back from the file as logged."""
    p, r = run
    path = tmp_path / "run.rrd"
    r.to_rerun(path).disconnect()
    got = read(path)
    n = len(r)
    for entity in ("world/base/joints", "world/platform/joints", "world/platform", "world/legs"):
        assert entity in got, sorted(got)
    base = np.asarray(list(got["world/base/joints"]["static:Points3D:positions"][0]), dtype=float)
    assert np.allclose(base, p.base_joints, atol=1e-6)  # stored as f32
    top = got["world/platform/joints"]["static:Points3D:positions"][0]
    assert np.allclose(np.asarray(list(top), dtype=float), p.platform_joints, atol=1e-6)
    # The pose: one transform a tick, on the time line.
    tf = got["world/platform"]
    t = seconds(tf["time"])
    assert len(t) == n and np.allclose(t, r.time, atol=1e-9)
    trans = np.asarray([list(x) for x in tf["Transform3D:translation"]], dtype=float)
    assert np.allclose(trans.reshape(n, 3), r.pose[:, :3], atol=1e-6)
    mats = np.asarray([list(x) for x in tf["Transform3D:mat3x3"]], dtype=float).reshape(n, 3, 3)
    # rerun stores 3×3 matrices column-major: its transpose is the rotation.
    rot = np.stack([stewart.rotation_matrix(a) for a in r.pose[:, 3:]])
    assert np.allclose(mats.transpose(0, 2, 1), rot, atol=1e-6)
    # The legs: six strips a tick whose lengths are the recorded leg lengths, coloured by margin.
    legs = got["world/legs"]
    strips = np.asarray(legs["LineStrips3D:strips"], dtype=float).reshape(n, 6, 2, 3)
    assert np.allclose(strips[:, :, 0], p.base_joints, atol=1e-6)
    lengths = np.linalg.norm(strips[:, :, 1] - strips[:, :, 0], axis=2)
    assert lengths.shape == (n, 6) and np.allclose(lengths, r.q, atol=1e-5)
    colors = np.asarray([list(c) for c in legs["LineStrips3D:colors"]], dtype=np.uint32)
    expect = viewer.margin_colors(viewer.leg_margin(p, r.q)).reshape(n, 6, 4)
    packed = (
        (expect[..., 0].astype(np.uint32) << 24)
        | (expect[..., 1].astype(np.uint32) << 16)
        | (expect[..., 2].astype(np.uint32) << 8)
        | expect[..., 3]
    )
    assert np.array_equal(colors.reshape(n, 6), packed)
    # The signals: six series a tick, equal to the result's arrays.
    for name, key in (("leg_length", "q"), ("force", "force"), ("leg_rate", "qd")):
        s = got[f"signals/{name}"]
        values = np.asarray([list(x) for x in s["Scalars:scalars"]], dtype=float)
        assert np.array_equal(values, r.arrays[key]), name
        assert list(s["static:SeriesLines:names"][0]) == viewer.LEGS
    err = np.asarray([list(x) for x in got["signals/error"]["Scalars:scalars"]], dtype=float)
    assert np.allclose(err, r.error, atol=0, rtol=0)
    margin = np.asarray([list(x) for x in got["signals/leg_margin"]["Scalars:scalars"]])
    assert np.allclose(margin, viewer.leg_margin(p, r.q)) and (margin > 0).all()
    assert str(np.ravel(got["run"]["static:TextDocument:text"])[0]).startswith("completed")


def test_the_margin_colours_run_from_green_to_red() -> None:
    p = stewart.Platform.default()
    lo, hi = p.stroke
    q = np.array(
        [0.5 * (lo + hi), lo + 0.25 * (hi - lo), lo, hi, hi + 0.01, lo + 0.125 * (hi - lo)]
    )
    m = viewer.leg_margin(p, q)
    assert np.allclose(m[:4], [1.0, 0.5, 0.0, 0.0]) and m[4] < 0
    c = viewer.margin_colors(m)
    assert c[0].tolist() == [0, 255, 0, 255] and c[1].tolist() == [0, 255, 0, 255]
    assert c[2].tolist() == [255, 0, 0, 255] and c[4].tolist() == [255, 0, 0, 255]
    assert c[5].tolist() == [255, 255, 0, 255]  # a quarter of the way: yellow


def test_every_thins_the_ticks_and_bad_input_is_refused(
    run: tuple[stewart.Platform, stewart.SimulationResult], tmp_path: Path
) -> None:
    p, r = run
    path = tmp_path / "thin.rrd"
    viewer.log_result(r, path=path, every=10).disconnect()
    t = seconds(read(path)["world/platform"]["time"])
    assert np.allclose(t, r.time[::10], atol=1e-9)
    with pytest.raises(stewart.InputError, match="every"):
        viewer.log_result(r, path=tmp_path / "x.rrd", every=0)
    summary = stewart.simulate(
        p,
        stewart.Trajectory.case2_printed(),
        stewart.Controller.pd_plus(kp=4000.0, kd=150.0),
        duration=0.01,
        record="summary",
    )
    with pytest.raises(stewart.InputError, match="record='full'"):
        summary.to_rerun(tmp_path / "y.rrd")


def test_a_live_hil_session_is_logged_as_it_runs(tmp_path: Path) -> None:
    """The client logs every second measurement as it runs; the file holds those ticks with
    the measured leg lengths and poses, and the commands sent."""
    p = stewart.Platform.default().with_ideal_actuators()
    traj = stewart.Trajectory.case2_printed()
    path = tmp_path / "live.rrd"
    sent: dict[int, np.ndarray] = {}
    with hil.Server(p, trajectory=traj, duration=0.1, idle_timeout=5.0) as server:
        with hil.Client(server.address, timeout=2.0) as client:
            with viewer.LiveView(p, trajectory=traj, path=path, every=2) as view:

                def tick(m: hil.MeasurementPacket, u: np.ndarray) -> None:
                    sent[m.seq] = (m, np.array(u))
                    view.log(m, u)

                got = client.run(
                    p, traj, stewart.Controller.pd_plus(kp=4000.0, kd=150.0), on_tick=tick
                )
        assert server.wait(5.0)
    assert len(got) == 101
    rec = read(path)
    t = seconds(rec["world/platform"]["time"])
    kept = sorted(k for k in sent if k % 2 == 0)
    assert np.allclose(t, [sent[k][0].time for k in kept], atol=1e-9)
    q = np.asarray([list(x) for x in rec["signals/leg_length"]["Scalars:scalars"]], dtype=float)
    assert np.array_equal(q, np.stack([sent[k][0].q for k in kept]))
    f = np.asarray([list(x) for x in rec["signals/force"]["Scalars:scalars"]], dtype=float)
    assert np.array_equal(f, np.stack([sent[k][1] for k in kept]))
    pos = np.asarray([list(x) for x in rec["world/platform"]["Transform3D:translation"]])
    assert np.allclose(pos.reshape(-1, 3), np.stack([sent[k][0].position for k in kept]), atol=1e-6)
    # The session's own record, replayed, holds the same leg lengths at the same times.
    replay = tmp_path / "replay.rrd"
    server.session.result.to_rerun(replay, platform=p).disconnect()
    rq = np.asarray([list(x) for x in read(replay)["signals/leg_length"]["Scalars:scalars"]])
    assert np.array_equal(rq[::2][: len(kept)], q)


def test_stewart_run_writes_a_recording(tmp_path: Path) -> None:
    path = tmp_path / "case2.rrd"
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "stewart",
            "run",
            "case2",
            "--out",
            str(tmp_path / "o"),
            "--rerun",
            str(path),
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    rec = read(path)
    r = stewart.load(tmp_path / "o" / "result.npz")
    q = np.asarray([list(x) for x in rec["signals/leg_length"]["Scalars:scalars"]])
    assert np.array_equal(q, r.q)
