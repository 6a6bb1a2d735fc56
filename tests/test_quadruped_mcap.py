"""The quadruped's run as MCAP (aquawalk.quadruped.mcap_log; walk --robot quadruped --log-format
mcap) read back with the mcap library: every column on its channel, every body's pose, the scene
and the plan's events, the provenance."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from aquawalk.cli.main import main
from aquawalk.quadruped.mcap_log import LOG_CHANNELS, TOPICS
from aquawalk.quadruped.walk import COLUMNS

pytestmark = pytest.mark.slow


def _read(path: Path) -> dict[str, Any]:
    out: dict[str, Any] = {"json": {}, "decoded": {}}
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None
        out["topics"] = {ch.topic for ch in summary.channels.values()}
        out["metadata"] = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    with open(path, "rb") as fh:
        for _schema, channel, message in make_reader(fh).iter_messages():
            if channel.message_encoding == "json":
                out["json"].setdefault(channel.topic, []).append(json.loads(message.data))
    drawn = [t for t in out["topics"] if t not in LOG_CHANNELS]
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _schema, channel, _message, decoded in reader.iter_decoded_messages(topics=drawn):
            out["decoded"].setdefault(channel.topic, []).append(decoded)
    return out


def test_walk_quadruped_as_mcap(tmp_path: Path) -> None:
    out = tmp_path / "q"
    argv = ["walk", "--robot", "quadruped", "--duration", "2", "--log-format", "mcap", "--out", str(out)]
    assert main(argv) == 0
    read = _read(out / "log.mcap")
    assert read["topics"] == set(TOPICS)
    # every column of the CSV log on exactly one channel
    placed = [c for cols in LOG_CHANNELS.values() for c in cols]
    assert sorted(placed) == sorted(c for c in COLUMNS if c != "t")
    rows = read["json"]["/trunk"]
    n = len(rows)
    assert n == len(read["decoded"]["/tf"]) == len(read["decoded"]["/scene"]) and n > 400
    # the trunk's frame in /tf is where the log says the trunk is
    last_tf = {t.child_frame_id: t for t in read["decoded"]["/tf"][-1].transforms}
    trunk = last_tf["trunk"].translation
    np.testing.assert_allclose([trunk.x, trunk.y, trunk.z], [rows[-1][k] for k in ("x", "y", "z")], atol=1e-9)
    # the feet's frames carry the feet: a foot body's origin within a leg's length of its log column
    legs = read["json"]["/legs"][-1]
    assert abs(last_tf["trunk"].translation.x - legs["fl_foot_x"]) < 0.4
    # the scene: the support polygon of the feet in contact, the CoM, the Uzmp
    scene = {e.id: e for e in read["decoded"]["/scene"][-1].entities}
    assert {"flow", "support_polygon", "com", "uzmp"} <= set(scene)
    n_down = sum(legs[f"{k}_contact"] > 0 for k in ("fl", "fr", "hl", "hr"))
    assert len(scene["support_polygon"].lines[0].points) == n_down
    # the plan's lift-offs within the run, and the provenance
    texts = [m.message for m in read["decoded"]["/events"]]
    assert any("lifts off" in t for t in texts)
    meta = read["metadata"]["aquawalk"]
    assert "start_time_utc" in meta and "aquawalk_version" in meta


def test_parquet_is_refused_for_the_quadruped(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["walk", "--robot", "quadruped", "--log-format", "parquet", "--out", str(tmp_path / "x")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--log-format" in err[0]
