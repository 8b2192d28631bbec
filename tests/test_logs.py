"""MCAP episode logs: schemas, round trip, metric replay and the ``logs`` commands."""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import gymnasium
import jsonschema
import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader
from typer.testing import CliRunner

from sparsepilot.cli import app
from sparsepilot.env import ENV_ID
from sparsepilot.errors import ArtifactError
from sparsepilot.evaluation.methods import policy_for
from sparsepilot.evaluation.metrics import METRICS, episode_metrics
from sparsepilot.evaluation.replay import check_replay, replay_metrics
from sparsepilot.evaluation.rollout import run_episode
from sparsepilot.logs import EpisodeLogWriter, layout_path, log_channels, read_log
from sparsepilot.logs.schemas import SCHEMAS, TOPIC_SCHEMAS
from sparsepilot.logs.writer import BELIEF_FIELDS, FRAME_ID
from sparsepilot.methods import METHODS

runner = CliRunner()
SEEDS = (3, 7)


@pytest.fixture(scope="module")
def records(town, small):
    env = gymnasium.make(ENV_ID, scene=town, params=small)
    method = METHODS["random"]
    return [
        run_episode(env, method, policy_for(method, Path("unused"), -1), seed) for seed in SEEDS
    ]


@pytest.fixture(scope="module")
def run(small, town):
    return {
        "study": "cross-city",
        "city": "town",
        "method": "random",
        "variant": "default",
        "train_seed": -1,
        "params_hash": "abc123",
        "code_version": "test",
        "threshold_dbm": small.coverage.threshold_dbm,
        "percentile": float(small.reward.percentile),
        "rss_floor_dbm": -140.0,
        "load_users": "all",
        "half_size_m": town.half_size_m,
        "grid_size": small.probing.grid_size,
    }


def _metrics(record, run):
    return episode_metrics(
        record,
        run["threshold_dbm"],
        run["percentile"],
        floor_dbm=run["rss_floor_dbm"],
        load_users=run["load_users"],
    )


@pytest.fixture(scope="module")
def log_path(tmp_path_factory, records, run, town):
    path = tmp_path_factory.mktemp("logs") / "town" / "random.mcap"
    with EpisodeLogWriter(path, scene=town, run=run) as log:
        for record in records:
            log.write_episode(record, _metrics(record, run))
    return path


@pytest.fixture(scope="module")
def messages(log_path):
    with open(log_path, "rb") as fh:
        reader = make_reader(fh)
        return [(schema, channel, message) for schema, channel, message in reader.iter_messages()]


def _table(records, run, path: Path, alter: dict | None = None) -> Path:
    rows = [
        {
            "city": run["city"],
            "method": r.method,
            "variant": run["variant"],
            "train_seed": run["train_seed"],
            "seed": r.seed,
            **_metrics(r, run),
        }
        for r in records
    ]
    frame = pd.DataFrame(rows)
    if alter:
        frame.loc[frame["seed"] == alter["seed"], alter["metric"]] += alter["by"]
    frame.to_parquet(path)
    return path


# --- the file -----------------------------------------------------------------------------


def test_messages_validate_against_their_schemas(messages):
    validators = {}
    for schema, channel, message in messages:
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        if schema.id not in validators:
            spec = json.loads(schema.data)
            assert spec == SCHEMAS[schema.name]
            cls = jsonschema.validators.validator_for(spec, jsonschema.Draft202012Validator)
            cls.check_schema(spec)
            validators[schema.id] = cls(spec)
        validators[schema.id].validate(json.loads(message.data))


def test_channels_schemas_and_counts(messages, log_path, records):
    steps = sum(len(r.steps) for r in records)
    counts = {}
    for schema, channel, _ in messages:
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        expected = {
            "/scene/buildings": "foxglove.SceneUpdate",
            "/scene/network": "foxglove.SceneUpdate",
            "/belief": "foxglove.Grid",
        }
        assert schema.name == expected.get(channel.topic, schema.name)
    assert counts == {
        "/run": 1,
        "/scene/buildings": 1,
        "/episode": len(records),
        "/step": steps,
        "/scene/network": steps + len(records),
        "/belief": steps,
    }
    assert log_channels(log_path) == counts


def test_timestamps_are_synthetic_and_monotonic(messages, records):
    horizon = len(records[0].steps)
    steps = [(json.loads(m.data), m.log_time) for _, c, m in messages if c.topic == "/step"]
    for step, ns in steps:
        assert ns == (step["episode"] * (horizon + 1) + step["t"]) * 10**9
    times = [m.log_time for _, _, m in messages]
    assert times == sorted(times)


def test_foxglove_views(messages, records, run, town):
    half, n = run["half_size_m"], run["grid_size"]
    grids = [json.loads(m.data) for _, c, m in messages if c.topic == "/belief"]
    first = grids[0]
    assert first["pose"]["position"] == {"x": -half, "y": -half, "z": 0.0}
    assert first["cell_size"] == {"x": 2 * half / n, "y": 2 * half / n}
    assert [f["name"] for f in first["fields"]] == ["outage", "deficiency", "uncertainty"]
    data = np.frombuffer(base64.b64decode(first["data"]), "<f4").reshape(n, n, 3)
    np.testing.assert_array_equal(data, records[0].steps[0].belief)

    network = [json.loads(m.data) for _, c, m in messages if c.topic == "/scene/network"]
    ids = [tuple(e["id"] for e in u["entities"]) for u in network]
    assert len(set(ids)) == 1  # stable ids: Foxglove replaces, not accumulates
    users = network[1]["entities"][0]["spheres"]  # after the first step of episode 0
    covered = records[0].steps[0].best_rss_dbm >= run["threshold_dbm"]
    assert [s["color"]["g"] > s["color"]["r"] for s in users] == covered.tolist()

    (buildings,) = [json.loads(m.data) for _, c, m in messages if c.topic == "/scene/buildings"]
    triangles = buildings["entities"][0]["triangles"][0]
    mesh = town.mesh()
    assert len(triangles["indices"]) == 3 * int((mesh.material != 0).sum())
    assert max(triangles["indices"]) < len(triangles["points"])


def test_each_step_counts_its_reports(messages, records):
    steps = [json.loads(m.data) for _, c, m in messages if c.topic == "/step"]
    for step in steps:
        assert step["reports"] == len(step["probed_users"]) == len(step["reported_rss_dbm"])
    assert sum(s["reports"] for s in steps) == sum(r.probing_measurements for r in records)


def test_no_buildings_channel_without_a_scene(tmp_path, records, run):
    path = tmp_path / "bare.mcap"
    with EpisodeLogWriter(path, scene=None, run=run) as log:
        log.write_episode(records[0], _metrics(records[0], run))
    assert "/scene/buildings" not in log_channels(path)
    assert len(read_log(path).episodes) == 1


def test_writer_leaves_nothing_when_the_body_raises(tmp_path, records, run):
    path = tmp_path / "failed.mcap"
    with pytest.raises(RuntimeError, match="boom"):
        with EpisodeLogWriter(path, scene=None, run=run) as log:
            log.write_episode(records[0], _metrics(records[0], run))
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_writer_needs_the_run_keys(tmp_path):
    with pytest.raises(ArtifactError, match="params_hash"):
        EpisodeLogWriter(tmp_path / "x.mcap", scene=None, run={"study": "s"})


# --- the Foxglove layout -------------------------------------------------------------------


def _panels(node) -> list[str]:
    """The panel ids of a layout tree (a panel id, or a split of two subtrees)."""
    if isinstance(node, str):
        return [node]
    return _panels(node["first"]) + _panels(node["second"])


def _message_path(path: str) -> tuple[str, list[str]]:
    """A Foxglove message path's topic and field names (filters, slices and modifiers
    left out): ``/step{episode==0}.coverage`` -> ``("/step", ["coverage"])``."""
    topic, rest = re.fullmatch(r"(/[^.{\[]+)(.*)", path).groups()
    rest = re.sub(r"\{[^}]*\}|\[[^\]]*\]", "", rest)
    return topic, [f for f in rest.split(".") if f and not f.startswith("@")]


def _schema_of(schema: dict, fields: list[str]) -> dict | None:
    for name in fields:
        while schema.get("type") == "array":
            schema = schema["items"]
        if name not in schema.get("properties", {}):
            return None
        schema = schema["properties"][name]
    return schema


def test_the_layout_names_only_what_the_logs_hold(log_path, messages):
    layout = json.loads(layout_path().read_text(encoding="utf-8"))
    config = layout["configById"]
    assert sorted(_panels(layout["layout"])) == sorted(config)
    assert {panel.split("!")[0] for panel in config} == {"3D", "Plot", "RawMessages"}
    channels = log_channels(log_path)
    first = {}
    for _, channel, message in messages:
        first.setdefault(channel.topic, json.loads(message.data))

    scenes = {k: v for k, v in config.items() if k.startswith("3D!")}
    for panel in scenes.values():
        assert panel["followTf"] == FRAME_ID
        assert all(layer["frameId"] == FRAME_ID for layer in panel["layers"].values())
        for topic, settings in panel["topics"].items():
            assert topic in channels, topic
            assert TOPIC_SCHEMAS[topic] in ("foxglove.SceneUpdate", "foxglove.Grid"), topic
            if TOPIC_SCHEMAS[topic] == "foxglove.Grid":
                assert settings["colorField"] in BELIEF_FIELDS
                assert settings["colorField"] in [f["name"] for f in first[topic]["fields"]]
    shown = {t for panel in scenes.values() for t, c in panel["topics"].items() if c["visible"]}
    assert shown == {"/scene/buildings", "/scene/network", "/belief"}

    paths = [
        (p["value"], True) for k, v in config.items() if k.startswith("Plot!") for p in v["paths"]
    ]
    paths += [(v["topicPath"], False) for k, v in config.items() if k.startswith("RawMessages!")]
    assert {"/step.coverage", "/step.reports"} <= {p for p, _ in paths}
    for path, plotted in paths:
        topic, fields = _message_path(path)
        assert topic in channels, path
        schema = _schema_of(SCHEMAS[TOPIC_SCHEMAS[topic]], fields)
        assert schema is not None, path
        value = first[topic]
        for name in fields:
            value = value[name]
        if plotted:
            assert schema["type"] in ("number", "integer") and isinstance(value, int | float)


def test_cli_layout(tmp_path):
    printed = runner.invoke(app, ["logs", "layout"], terminal_width=400)
    assert printed.exit_code == 0 and printed.output.strip() == str(layout_path())
    out = tmp_path / "foxglove" / "sparsepilot.json"
    written = runner.invoke(app, ["logs", "layout", "--out", str(out)], terminal_width=200)
    assert written.exit_code == 0, written.output
    assert out.read_bytes() == layout_path().read_bytes()


# --- reading back and replaying -------------------------------------------------------------


def test_round_trip_equals_the_records(log_path, records, run):
    log = read_log(log_path)
    assert {k: log.run[k] for k in run} == run
    assert len(log.episodes) == len(records)
    for (got, metrics), want in zip(log.episodes, records):
        assert metrics == pytest.approx(_metrics(want, run))
        for field in (
            "method",
            "seed",
            "initial_coverage",
            "n_transmitters",
            "probing_measurements",
        ):
            assert getattr(got, field) == getattr(want, field)
        for field in ("users", "initial_uavs", "initial_best_rss_dbm", "initial_serving"):
            np.testing.assert_array_equal(getattr(got, field), getattr(want, field))
        assert len(got.steps) == len(want.steps)
        for a, b in zip(got.steps, want.steps):
            for field in vars(b):
                x, y = getattr(a, field), getattr(b, field)
                if isinstance(y, np.ndarray):
                    np.testing.assert_array_equal(x, y)
                    assert x.dtype == y.dtype
                else:
                    assert x == y, field


def test_replay_equals_the_original_metrics(log_path, records, run):
    replayed = replay_metrics(read_log(log_path))
    assert replayed[["city", "method", "variant"]].drop_duplicates().values.tolist() == [
        ["town", "random", "default"]
    ]
    assert replayed["seed"].tolist() == list(SEEDS)
    for record, (_, row) in zip(records, replayed.iterrows()):
        want = _metrics(record, run)
        assert {k: row[k] for k in want} == pytest.approx(want, nan_ok=True)


def test_check_replay_finds_an_altered_value_and_a_missing_row(log_path, records, run, tmp_path):
    replayed = replay_metrics(read_log(log_path))
    table = pd.read_parquet(_table(records, run, tmp_path / "ok.parquet"))
    assert check_replay(replayed, table).empty
    altered = table.copy()
    altered.loc[altered["seed"] == SEEDS[1], "coverage"] += 0.5
    bad = check_replay(replayed, altered)
    assert bad[["seed", "metric"]].values.tolist() == [[SEEDS[1], "coverage"]]
    missing = check_replay(replayed, table[table["seed"] != SEEDS[0]])
    assert missing[["seed", "metric"]].values.tolist() == [[SEEDS[0], "<row>"]]
    assert set(METRICS) <= set(replayed.columns)


def test_read_log_refuses_foreign_files(tmp_path, log_path):
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(log_path.read_bytes()[: log_path.stat().st_size // 2])
    with pytest.raises(ArtifactError, match="cut.mcap"):
        read_log(cut)
    text = tmp_path / "notes.mcap"
    text.write_text("not an mcap file")
    with pytest.raises(ArtifactError, match="notes.mcap"):
        read_log(text)
    with pytest.raises(ArtifactError, match="nothing.mcap"):
        read_log(tmp_path / "nothing.mcap")
    # valid MCAP, but not an episode log
    from mcap.writer import Writer

    other = tmp_path / "other.mcap"
    with open(other, "wb") as fh:
        writer = Writer(fh)
        writer.start()
        writer.finish()
    with pytest.raises(ArtifactError, match="no /run"):
        read_log(other)


# --- the commands ---------------------------------------------------------------------------


def test_cli_show(log_path):
    result = runner.invoke(app, ["logs", "show", str(log_path)], terminal_width=200)
    assert result.exit_code == 0, result.output
    for text in ("cross-city", "/scene/network", "/belief", "2 episodes", str(SEEDS[1])):
        assert text in result.output


def test_cli_replay_default_table_and_mismatch(log_path, records, run, tmp_path):
    artifacts = tmp_path / "artifacts"
    default = artifacts / "eval" / run["study"] / "episodes.parquet"
    default.parent.mkdir(parents=True)
    _table(records, run, default)
    ok = runner.invoke(
        app, ["logs", "replay", str(log_path), "--artifacts", str(artifacts)], terminal_width=200
    )
    assert ok.exit_code == 0, ok.output
    assert "all 2 episodes match" in ok.output

    bad = _table(
        records,
        run,
        tmp_path / "bad.parquet",
        alter={"seed": SEEDS[0], "metric": "mean_rss_dbm", "by": 1.0},
    )
    result = runner.invoke(
        app, ["logs", "replay", str(log_path), "--table", str(bad)], terminal_width=200
    )
    assert result.exit_code == 1
    assert f"seed {SEEDS[0]}" in result.output and "mean_rss_dbm differs" in result.output


def test_cli_replay_refuses_a_non_mcap_file(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x00" * 64)
    result = runner.invoke(app, ["logs", "replay", str(junk)], terminal_width=200)
    assert result.exit_code == 1
    assert "junk.mcap" in result.output and "error" in result.output
    missing = runner.invoke(app, ["logs", "replay", str(tmp_path / "absent.mcap")])
    assert missing.exit_code == 1
