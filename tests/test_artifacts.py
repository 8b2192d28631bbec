"""The artifact store: its layout, the "run X first" errors, atomic directories and files,
manifests and corruption detection."""

from __future__ import annotations

import json
import os
import stat

import pytest

from sparsepilot.artifacts import (
    ArtifactLayout,
    atomic_directory,
    atomic_file,
    atomic_write_bytes,
    belief_train_command,
    eval_command,
    verify_artifact,
    write_manifest,
)
from sparsepilot.errors import ArtifactError


def test_failed_write_leaves_nothing_and_keeps_the_old(tmp_path):
    final = tmp_path / "scene"
    with atomic_directory(final) as tmp:
        (tmp / "a.txt").write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_directory(final) as tmp:
            (tmp / "a.txt").write_text("new")
            raise RuntimeError("interrupted")
    assert (final / "a.txt").read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["scene"]  # no temporary left behind


def test_manifest_detects_corruption_and_missing_files(tmp_path):
    with atomic_directory(tmp_path / "art") as tmp:
        (tmp / "data.bin").write_bytes(b"\x00" * 100)
        manifest = write_manifest(tmp, stage="test", inputs={"x": "1"}, params={"p": 2}, summary={})
    assert set(manifest["files"]) == {"data.bin"}
    assert verify_artifact(tmp_path / "art")["stage"] == "test"
    (tmp_path / "art" / "data.bin").write_bytes(b"\x01" * 100)
    with pytest.raises(ArtifactError, match="does not match its manifest"):
        verify_artifact(tmp_path / "art")
    (tmp_path / "art" / "data.bin").unlink()
    with pytest.raises(ArtifactError, match="lacks 'data.bin'"):
        verify_artifact(tmp_path / "art")
    (tmp_path / "art" / "manifest.json").write_text("{")
    with pytest.raises(ArtifactError, match="not valid JSON"):
        verify_artifact(tmp_path / "art")
    with pytest.raises(ArtifactError, match="no manifest.json"):
        verify_artifact(tmp_path)


def test_manifest_records_version_and_is_canonical(tmp_path):
    with atomic_directory(tmp_path / "a") as tmp:
        write_manifest(tmp, stage="s", inputs={"b": 1, "a": 2}, params={}, summary={})
    text = (tmp_path / "a" / "manifest.json").read_text()
    data = json.loads(text)
    assert data["package_version"] and "created" not in data  # no time of day
    assert list(data["inputs"]) == ["a", "b"]  # sorted keys: equal content, equal bytes


# --- the layout -----------------------------------------------------------------------


def test_layout_keeps_the_on_disk_layout(tmp_path):
    """Every artifact kind's place, spelt out: existing artifact roots must stay readable."""
    layout = ArtifactLayout(tmp_path)
    assert layout.osm("raleigh") == tmp_path / "osm/raleigh"
    assert layout.scene("raleigh") == tmp_path / "scenes/raleigh"
    assert layout.radiomaps("raleigh") == tmp_path / "radiomaps/raleigh"
    assert layout.uav_maps("raleigh") == tmp_path / "uav-maps/raleigh"
    assert layout.models("sparsepilot") == tmp_path / "models/sparsepilot"
    assert layout.model("sparsepilot", 2) == tmp_path / "models/sparsepilot/seed-2"
    assert layout.eval("cross-city") == tmp_path / "eval/cross-city"
    assert layout.episodes("cross-city") == tmp_path / "eval/cross-city/episodes.parquet"
    assert layout.logs("cross-city") == tmp_path / "logs/cross-city"
    assert layout.views("raleigh") == tmp_path / "views/raleigh"
    assert layout.experiments("load-covered") == ArtifactLayout(
        tmp_path / "experiments/load-covered"
    )
    assert ArtifactLayout(str(tmp_path)).root == tmp_path


def test_layout_lists_what_is_there(tmp_path):
    layout = ArtifactLayout(tmp_path)
    assert layout.studies() == layout.trained_methods() == layout.model_seeds("x") == []
    for folder in (
        "eval/probing",
        "eval/cross-city",
        "eval/.horizon.tmp-1",
        "models/sparsepilot/seed-10",
        "models/sparsepilot/seed-2",
        "models/sparsepilot/seed-x",
        "models/sparsepilot/.seed-3.tmp-1",
        "models/raw-sac/seed-0",
    ):
        (tmp_path / folder).mkdir(parents=True)
    (tmp_path / "eval" / "notes.txt").write_text("not a study")
    assert layout.studies() == ["cross-city", "probing"]  # a write in progress is no study
    assert layout.trained_methods() == ["raw-sac", "sparsepilot"]
    assert layout.model_seeds("sparsepilot") == [2, 10]


def _message(call) -> str:
    with pytest.raises(ArtifactError) as info:
        call()
    return str(info.value)


def test_require_names_the_command_that_makes_each_input(tmp_path):
    layout = ArtifactLayout(tmp_path)
    scenes = tmp_path / "scenes"
    assert _message(lambda: layout.require_scene("raleigh")) == (
        f"no scene for 'raleigh' in {scenes / 'raleigh'}: run 'sparsepilot scenes build "
        f"--city raleigh' (or 'scenes import') first."
    )
    assert _message(lambda: layout.require_radiomaps("raleigh")) == (
        f"no radio maps for 'raleigh' in {tmp_path / 'radiomaps/raleigh'}: run 'sparsepilot "
        f"radiomap build --city raleigh' first."
    )
    model = tmp_path / "models/sparsepilot/seed-0/model.zip"
    assert _message(lambda: layout.require_model("sparsepilot", 0)) == (
        f"method 'sparsepilot' needs the trained model {model}: run 'sparsepilot train "
        f"--method sparsepilot --train-seed 0' first."
    )
    assert _message(
        lambda: layout.require_model("sparsepilot", 0, needed_by="method 'sparsepilot-blind'")
    ).startswith("method 'sparsepilot-blind' needs the trained model")
    assert _message(lambda: layout.require_trained("raw-sac")) == (
        f"no trained 'raw-sac' in {tmp_path / 'models/raw-sac'}: run 'sparsepilot train "
        f"--method raw-sac' first."
    )
    assert _message(lambda: layout.require_training_curves("raw-sac", 1)) == (
        f"no training curve at {tmp_path / 'models/raw-sac/seed-1/episodes.csv'}: run "
        f"'sparsepilot train --method raw-sac --train-seed 1' first."
    )
    assert _message(lambda: layout.require_eval("horizon")) == (
        f"no episodes.parquet of the horizon study in {tmp_path / 'eval/horizon'}: run "
        f"'sparsepilot eval --study horizon' first."
    )
    assert _message(lambda: layout.require_eval("cross-city", needed_by="the fairness study")) == (
        f"the fairness study reads {layout.episodes('cross-city')}: run "
        f"'sparsepilot eval --study cross-city' first."
    )
    # Every study is a `sparsepilot eval` study; the belief-value study's names its
    # configuration, and its trainings are `sparsepilot train`'s.
    assert "run 'sparsepilot eval --study theory' first." in _message(
        lambda: layout.require_eval("theory", "lemma1.parquet")
    )
    assert eval_command("belief-value", belief_config="uniform") == (
        "sparsepilot eval --study belief-value --belief-config uniform"
    )
    assert belief_train_command("uniform") == "sparsepilot train --belief-config uniform"
    assert _message(lambda: layout.require_logs("cross-city", ["*__static__default.mcap"])) == (
        f"no episode log like *__static__default.mcap in "
        f"{tmp_path / 'logs/cross-city'} (the cross-city study writes "
        f"them): run 'sparsepilot eval --study cross-city' first."
    )


def test_require_returns_what_is_there(tmp_path):
    layout = ArtifactLayout(tmp_path)
    for folder in (layout.scene("town"), layout.radiomaps("town")):
        folder.mkdir(parents=True)
        (folder / "manifest.json").write_text("{}")
    assert layout.require_scene("town") == layout.scene("town")
    assert layout.require_radiomaps("town") == layout.radiomaps("town")
    layout.model("m", 4).mkdir(parents=True)
    for name in ("model.zip", "episodes.csv", "updates.csv"):
        (layout.model("m", 4) / name).write_text("")
    assert layout.require_model("m", 4) == layout.model("m", 4) / "model.zip"
    assert layout.require_trained("m") == [4]
    assert layout.require_training_curves("m", 4) == (
        layout.model("m", 4) / "episodes.csv",
        layout.model("m", 4) / "updates.csv",
    )
    layout.logs("s").mkdir(parents=True)
    for name in ("b__static__default.mcap", "a__greedy__default.mcap", "a__x__default.mcap"):
        (layout.logs("s") / name).write_text("")
    assert [p.name for p in layout.require_logs("s", ["*__static__*", "*__greedy__*"])] == [
        "a__greedy__default.mcap",
        "b__static__default.mcap",
    ]


# --- the atomic writer ----------------------------------------------------------------


def test_atomic_file_replaces_whole_or_not_at_all(tmp_path):
    path = tmp_path / "deep" / "table.csv"
    atomic_write_bytes(path, b"old")  # makes its folder
    with pytest.raises(RuntimeError):
        with atomic_file(path) as fh:
            fh.write(b"half of the new")
            raise RuntimeError("interrupted")
    assert path.read_bytes() == b"old"
    assert [p.name for p in path.parent.iterdir()] == ["table.csv"]  # no temporary left
    with atomic_file(path) as fh:
        fh.write(b"new")
        assert path.read_bytes() == b"old"  # a reader sees the old file until the rename
    assert path.read_bytes() == b"new"


def test_atomic_file_takes_its_mode_from_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        atomic_write_bytes(tmp_path / "a.bin", b"x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.bin").stat().st_mode) == 0o640  # not mkstemp's 0600
