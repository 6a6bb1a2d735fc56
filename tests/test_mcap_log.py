"""MCAP logs read back with the mcap library: every CSV column on a channel, the scene the 3D
panel draws, the run's events as log messages, and timestamps from the run's start."""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import re
import time
import types
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from aquawalk.cli.main import main
from aquawalk.control.controller import ControllerConfig
from aquawalk.experiments.mcap_log import (
    FLOW_ARROW_M_PER_MPS,
    SCENE_ENTITIES,
    STATIC_ENTITIES,
    TOPICS,
    footholds,
    mcap_run_options,
    read_mcap_channels,
    run_events,
    write_mcap,
)
from aquawalk.experiments.recover import run_recover, sweep_case_params
from aquawalk.experiments.runner import LOG_COLUMNS, LoopRun
from aquawalk.params import Params

#: schemas Foxglove's 3D panel draws
DRAWABLE = {"foxglove.SceneUpdate", "foxglove.FrameTransforms", "foxglove.FrameTransform"}


@dataclasses.dataclass
class Run:
    csv: Path
    mcap: Path
    run: LoopRun
    params: Params


def _read(mcap: Path) -> dict[str, Any]:
    """The file's schemas by topic, its JSON messages, its decoded foxglove messages, its metadata."""
    out: dict[str, Any] = {"json": {}, "decoded": {}, "log_time": {}}
    with open(mcap, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        out["summary"] = summary
        out["schemas"] = {ch.topic: summary.schemas[ch.schema_id].name for ch in summary.channels.values()}
        out["metadata"] = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        for _schema, channel, message in reader.iter_messages():
            out["log_time"].setdefault(channel.topic, []).append(message.log_time)
            if channel.message_encoding == "json":
                out["json"].setdefault(channel.topic, []).append(json.loads(message.data))
        fh.seek(0)
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        topics = ["/robot", "/scene", "/scene/static", "/events"]
        for _schema, channel, _message, decoded in reader.iter_decoded_messages(topics=topics):
            out["decoded"].setdefault(channel.topic, []).append(decoded)
    return out


@pytest.fixture(scope="module")
def pushed(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """Two seconds standing on the boom in the paper's first push (from t = 0, 1.5 s): one step."""
    out = tmp_path_factory.mktemp("mcap")
    res = run_recover(Params(), duration_s=2.0)
    csv = res.run.log.to_csv(out / "log.csv")
    mcap = write_mcap(
        res.run.log, out / "log.mcap", res.params, metadata={"seed": 0}, **mcap_run_options(res.run)
    )
    return Run(csv=csv, mcap=mcap, run=res.run, params=res.params)


@pytest.fixture(scope="module")
def read(pushed: Run) -> dict[str, Any]:
    return _read(pushed.mcap)


def test_every_csv_column_is_on_a_channel_under_its_name(pushed: Run, read: dict[str, Any]) -> None:
    frame = pd.read_csv(pushed.csv)
    fields: dict[str, str] = {}
    for topic, messages in read["json"].items():
        assert len(messages) == len(frame), topic
        for name in messages[0]:
            if name != "t":
                assert name not in fields, (name, topic, fields.get(name))  # one channel a column
                fields[name] = topic
    assert sorted(fields) == sorted(c for c in frame.columns if c != "t")
    for k in (0, len(frame) // 2, len(frame) - 1):
        for name, topic in fields.items():
            got, want = read["json"][topic][k][name], frame[name][k]
            if pd.isna(want):
                assert got is None, (name, k)
            else:
                assert got == pytest.approx(want, rel=1e-6, abs=1e-9), (name, k)
        for topic in read["json"]:
            assert read["json"][topic][k]["t"] == pytest.approx(frame["t"][k], abs=1e-6)


def test_the_scene_is_drawable(pushed: Run, read: dict[str, Any]) -> None:
    schemas = read["schemas"]
    assert set(schemas) == set(TOPICS)
    for topic in ("/tf", "/robot", "/scene", "/scene/static"):
        assert schemas[topic] in DRAWABLE, topic
    assert {"/com", "/uzmp", "/joint_states"}.isdisjoint(schemas)  # points the 3D panel does not draw
    (static,) = read["decoded"]["/scene/static"]
    ents = {e.id: e for e in static.entities}
    assert sorted(ents) == sorted(STATIC_ENTITIES)
    assert len(ents["floor"].cubes) == 1 and ents["floor"].frame_id == "world"
    plan = footholds(pushed.run.log)
    assert len(plan) == 3  # each foot's first stance, then the step's touch-down
    assert sorted(c.pose.position.x for c in ents["footstep_plan"].cubes) == pytest.approx(
        sorted(x for _k, _t, x in plan)
    )
    (robot,) = read["decoded"]["/robot"]
    assert any(e.frame_id == "trunk" and (e.cubes or e.cylinders) for e in robot.entities)
    frame = pd.read_csv(pushed.csv)
    k = len(frame) // 2
    with open(pushed.mcap, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        tf = [d for _s, _c, _m, d in reader.iter_decoded_messages(topics=["/tf"])]
    assert len(tf) == len(frame)
    (trunk,) = [f for f in tf[k].transforms if f.child_frame_id == "trunk"]
    assert trunk.parent_frame_id == "world" and trunk.translation.x == pytest.approx(frame["x"][k], abs=1e-6)

    scene = read["decoded"]["/scene"]
    assert len(scene) == len(frame)
    k_push = int(np.searchsorted(frame["t"], 0.75))  # the push at its peak
    k_still = len(frame) - 1  # after the push
    for k in (k_push, k_still):
        ents = {e.id: e for e in scene[k].entities}
        assert sorted(ents) == sorted(SCENE_ENTITIES)
        (com, com_ref) = ents["com"].spheres
        assert (com.pose.position.x, com.pose.position.z) == pytest.approx((frame["x"][k], frame["z"][k]))
        assert com_ref.pose.position.x == pytest.approx(frame["com_ref_x"][k])
        assert ents["uzmp"].spheres[0].pose.position.x == pytest.approx(frame["uzmp_true"][k])
        (support,) = ents["support_region"].cubes
        lo, hi = frame["support_true_lower"][k], frame["support_true_upper"][k]
        assert support.pose.position.x == pytest.approx(0.5 * (lo + hi))
        assert support.size.x == pytest.approx(hi - lo)
        assert len(ents["support_plan"].cubes) == 1
    arrow = {e.id: e for e in scene[k_push].entities}["flow"].arrows
    assert len(arrow) == 1
    speed = math.hypot(frame["current_x"][k_push], frame["current_y"][k_push], frame["current_z"][k_push])
    assert speed == pytest.approx(0.15, rel=1e-3)
    assert arrow[0].shaft_length + arrow[0].head_length == pytest.approx(FLOW_ARROW_M_PER_MPS * speed)
    q = arrow[0].pose.orientation  # +x turned onto the current, -x: half a turn about an axis in y-z
    assert abs(q.w) < 1e-6 and math.hypot(q.y, q.z) == pytest.approx(1.0)
    assert {e.id: e for e in scene[k_still].entities}["flow"].arrows == []  # still water, no arrow


def _events(read: dict[str, Any]) -> list[tuple[int, int, str]]:
    assert read["schemas"]["/events"] == "foxglove.Log"
    ev = read["decoded"]["/events"]
    return [(e.timestamp.seconds * 1_000_000_000 + e.timestamp.nanos, e.level, e.message) for e in ev]


def test_push_and_step_events(pushed: Run, read: dict[str, Any]) -> None:
    start = round(pushed.run.started_unix_s * 1e9)
    events = _events(read)
    assert read["log_time"]["/events"] == [ns for ns, _l, _m in events]
    frame = pd.read_csv(pushed.csv)
    stance = np.diff(np.nan_to_num(frame["foot_2_stance"].to_numpy()))
    i_lift = np.flatnonzero(stance < 0)[0] + 1
    i_land = np.flatnonzero(stance[i_lift:] > 0)[0] + i_lift + 1  # the foot's next touch-down
    lift, land = float(frame["t"][i_lift]), float(frame["t"][i_land])
    want = [(0.0, 3, "push 1: the water pushed to (-0.150"), (lift, 2, "step 1: foot 2 lifts off")]
    want += [(1.5, 2, "push 1 ends"), (land, 2, "step 1: foot 2 touches down")]
    assert len(events) == len(want)
    for (ns, level, message), (t, w_level, w_text) in zip(events, want, strict=True):
        assert ns - start == pytest.approx(t * 1e9, abs=1e3)
        assert level == w_level and message.startswith(w_text), message  # 2 INFO, 3 WARNING


def test_a_free_mount_fall_is_an_error_event(tmp_path: Path) -> None:
    """The paper's strategy on the free mount in a 0.3 m/s push from ahead: its foot slides."""
    case = types.SimpleNamespace(
        duration_s=1.0, peak_velocity_mps=-0.3, mount="free", thrust=False, push_start_s=0.5
    )
    params = sweep_case_params(case, Params().with_overrides(robot={"mount": "free"}))
    res = run_recover(params, duration_s=4.0, config=ControllerConfig(strategy="paper"))
    assert res.run.fell
    mcap = write_mcap(res.run.log, tmp_path / "log.mcap", res.params, **mcap_run_options(res.run))
    events = _events(_read(mcap))
    ns, level, message = events[-1]
    assert level == 4 and message.startswith(f"fell ({res.run.fall_reason})")  # 4 ERROR
    assert res.run.fall_message is not None and res.run.fall_message in message
    t_end = res.run.log["t"][-1]
    assert ns == round(res.run.started_unix_s * 1e9) + round(t_end * 1e9)
    assert all(lv != 4 for _ns, lv, _m in events[:-1])


def test_the_event_writer() -> None:
    """Events from a log and the run's ending: none before a push's start, an interruption last."""
    params = Params().with_overrides(
        current={"pulse_start": [0.2], "pulse_rise": [0.1], "pulse_duration": [0.5], "pulse_peak_x": [0.1],
                 "pulse_peak_y": [0.0], "pulse_peak_z": [0.0]}
    )  # fmt: skip
    cols = LOG_COLUMNS
    t = np.arange(0.0, 0.6001, 0.004)
    data = np.zeros((t.size, len(cols)))
    data[:, cols.index("t")] = t
    data[:, cols.index("foot_1_stance")] = 1.0
    data[:, cols.index("foot_2_stance")] = np.where((t > 0.1) & (t < 0.45), 0.0, 1.0)
    from aquawalk.experiments.runner import RunLog

    log = RunLog(cols, data)
    texts = [(round(e[0], 3), e[1], e[2].split(":")[0]) for e in run_events(log, params, interrupted=True)]
    assert texts == [
        (0.104, "INFO", "step 1"),
        (0.2, "WARNING", "push 1"),
        (0.452, "INFO", "step 1"),
        (0.6, "WARNING", "interrupted"),
    ]  # the push ends at 0.7 s, after the log
    fell = run_events(log, params, fall=("tipped", "the trunk leaned 0.5 rad"), interrupted=False)
    assert fell[-1] == (pytest.approx(0.6), "ERROR", "fell (tipped): the trunk leaned 0.5 rad")
    data[:, cols.index("foot_2_stance")] = np.where((t > 0.1) & (t < 0.25), 0.0, 1.0)
    short = [e[2].split(":")[0] for e in run_events(RunLog(cols, data), params)]
    assert short == ["push 1"]  # a foot off the floor for less than 0.2 s: no step


def test_timestamps_from_the_run_start(pushed: Run, read: dict[str, Any]) -> None:
    start = pushed.run.started_unix_s
    assert abs(start - time.time()) < 3600  # the run was written just now, not in 1970
    start_ns = round(start * 1e9)
    stats = read["summary"].statistics
    assert stats.message_start_time == start_ns
    t = pd.read_csv(pushed.csv)["t"].to_numpy()
    for topic in ("/tf", "/scene", "/trunk"):
        assert np.allclose(np.array(read["log_time"][topic]) - start_ns, t * 1e9, atol=1e3), topic
    stamp = read["decoded"]["/scene"][-1].entities[0].timestamp
    assert stamp.seconds * 1_000_000_000 + stamp.nanos == start_ns + round(t[-1] * 1e9)
    meta = read["metadata"]["aquawalk"]
    assert meta["seed"] == "0"
    when = datetime.datetime.fromisoformat(meta["start_time_utc"])
    assert when.timestamp() == pytest.approx(start, abs=1e-3)


def test_walk_writes_mcap_on_request(tmp_path: Path) -> None:
    before = time.time()
    assert main(["walk", "--duration", "1", "--out", str(tmp_path), "--log-format", "mcap"]) == 0
    counts = read_mcap_channels(tmp_path / "log.mcap")
    assert counts["/trunk"] == counts["/tf"] == counts["/scene"] == 251  # 1 s at the 4 ms period, both ends
    assert not (tmp_path / "log.csv").exists()
    with open(tmp_path / "log.mcap", "rb") as fh:
        summary = make_reader(fh).get_summary()
    assert summary is not None and summary.statistics is not None
    assert before <= summary.statistics.message_start_time * 1e-9 <= time.time()


def test_every_log_column_is_documented() -> None:
    from aquawalk.planning.plan import BASE_COLUMNS, FLUID_COLUMNS, GAIT_COLUMNS
    from aquawalk.sim.simulator import LOG_COLUMNS as SIM_COLUMNS

    doc = (Path(__file__).parents[1] / "docs" / "logs.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`([A-Za-z0-9_]+)`", doc))
    for columns in (LOG_COLUMNS, SIM_COLUMNS, BASE_COLUMNS + GAIT_COLUMNS + FLUID_COLUMNS):
        assert [c for c in columns if c not in named] == []
