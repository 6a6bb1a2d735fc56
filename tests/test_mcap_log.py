"""MCAP logs read back with the mcap library: channels, message counts and values against the CSV."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from aquawalk.cli.main import main
from aquawalk.experiments.mcap_log import TOPICS, read_mcap_channels, write_mcap
from aquawalk.experiments.walk import run_walk
from aquawalk.params import Params


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    out = tmp_path_factory.mktemp("mcap")
    res = run_walk(Params(), duration_s=3.0)
    csv = res.run.log.to_csv(out / "log.csv")
    mcap = write_mcap(res.run.log, out / "log.mcap", Params(), metadata={"seed": 0})
    return csv, mcap


def test_channels_and_counts(logs: tuple[Path, Path]) -> None:
    csv, mcap = logs
    rows = len(pd.read_csv(csv))
    counts = read_mcap_channels(mcap)
    assert set(counts) == set(TOPICS)
    assert counts["/robot"] == 1
    frame = pd.read_csv(csv)
    for topic in ("/tf", "/joint_states", "/com", "/balance", "/contact_forces", "/fluid_velocity"):
        assert counts[topic] == rows
    assert counts["/uzmp"] == int(frame["uzmp_true"].notna().sum())
    with open(mcap, "rb") as fh:
        summary = make_reader(fh).get_summary()
    assert summary is not None
    schemas = {ch.topic: summary.schemas[ch.schema_id].name for ch in summary.channels.values()}
    assert schemas["/tf"] == "foxglove.FrameTransforms"
    assert schemas["/joint_states"] == "foxglove.JointStates"
    assert schemas["/robot"] == "foxglove.SceneUpdate"
    assert schemas["/balance"] == "aquawalk.Balance"


def test_values_match_the_csv(logs: tuple[Path, Path]) -> None:
    csv, mcap = logs
    frame = pd.read_csv(csv)
    k = len(frame) // 2
    seen: dict[str, object] = {}
    with open(mcap, "rb") as fh:
        reader = make_reader(fh)
        balance = [m for _s, _c, m in reader.iter_messages(topics=["/balance"])]
    assert balance[k].log_time == pytest.approx(frame["t"][k] * 1e9, abs=1e3)
    bal = json.loads(balance[k].data)
    assert bal["com_x"] == pytest.approx(frame["x"][k], rel=1e-6, abs=1e-9)
    assert bal["uzmp_ref"] == pytest.approx(frame["uzmp_ref"][k], rel=1e-6, abs=1e-9)
    with open(mcap, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        n = {"/joint_states": 0, "/tf": 0}
        for _schema, channel, _message, decoded in reader.iter_decoded_messages(topics=list(n)):
            if n[channel.topic] == k:
                seen[channel.topic] = decoded
            n[channel.topic] += 1
    js = seen["/joint_states"]
    positions = {j.name: j.position for j in js.joints}  # type: ignore[attr-defined]
    assert positions["L1"] == pytest.approx(frame["L1"][k], rel=1e-6)
    tf = seen["/tf"]
    trunk = [t for t in tf.transforms if t.child_frame_id == "trunk"]  # type: ignore[attr-defined]
    assert len(trunk) == 1
    assert trunk[0].translation.x == pytest.approx(frame["x"][k], abs=1e-6)


def test_walk_writes_mcap_on_request(tmp_path: Path) -> None:
    assert main(["walk", "--duration", "1", "--out", str(tmp_path), "--log-format", "mcap"]) == 0
    counts = read_mcap_channels(tmp_path / "log.mcap")
    assert counts["/joint_states"] == 251  # 1 s at the 4 ms controller period, both ends
    assert not (tmp_path / "log.csv").exists()


def test_every_log_column_is_documented() -> None:
    from aquawalk.experiments.runner import LOG_COLUMNS
    from aquawalk.planning.plan import BASE_COLUMNS, FLUID_COLUMNS, GAIT_COLUMNS
    from aquawalk.sim.simulator import LOG_COLUMNS as SIM_COLUMNS

    doc = (Path(__file__).parents[1] / "docs" / "logs.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`([A-Za-z0-9_]+)`", doc))
    for columns in (LOG_COLUMNS, SIM_COLUMNS, BASE_COLUMNS + GAIT_COLUMNS + FLUID_COLUMNS):
        assert [c for c in columns if c not in named] == []
