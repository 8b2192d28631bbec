"""Atomic artifact directories, manifests and corruption detection."""

from __future__ import annotations

import json

import pytest

from sparsepilot.artifacts import atomic_directory, verify_artifact, write_manifest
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
        manifest = write_manifest(tmp, stage="test", inputs={"x": "1"}, params={"p": 2},
                                  summary={})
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
    assert data["package_version"] and data["created"].endswith("Z")
    assert list(data["inputs"]) == ["a", "b"]  # sorted keys: equal content, equal bytes
