"""Versioned artifacts: atomic directory writes, content hashes and manifests.

Every stage writes its outputs into a temporary sibling directory and renames it into
place only when all files are written, so an interrupted or failed run never leaves a
half-written artifact. The manifest records the hashes of the inputs, the parameters
read, the package version, and the hash of every file written, so a corrupted or stale
artifact is detected by :func:`verify_artifact`.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from .errors import ArtifactError

__all__ = ["MANIFEST", "sha256_bytes", "sha256_file", "atomic_directory",
           "atomic_write_bytes", "write_manifest", "read_manifest", "verify_artifact",
           "json_bytes", "model_dir", "read_table"]

MANIFEST = "manifest.json"


def model_dir(artifacts: str | Path, method: str, seed: int) -> Path:
    """``<artifacts>/models/<method>/seed-<seed>``: one trained model, its curves, manifest."""
    return Path(artifacts) / "models" / method / f"seed-{int(seed)}"


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def json_bytes(obj: Any) -> bytes:
    """Canonical JSON (sorted keys, fixed indentation): equal content, equal bytes."""
    return (json.dumps(obj, indent=2, sort_keys=True, ensure_ascii=False) + "\n").encode()


@contextmanager
def atomic_directory(final: str | Path) -> Iterator[Path]:
    """Yield an empty temporary directory that replaces ``final`` on success.

    On an exception the temporary directory is removed and ``final`` is left as it was.
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-", dir=final.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private; artifacts are ordinary folders
    try:
        yield tmp
        if final.exists():
            old = final.with_name(f".{final.name}.old-{os.getpid()}")
            os.replace(final, old)
            os.replace(tmp, final)
            shutil.rmtree(old)
        else:
            os.replace(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all: a temporary sibling, flushed to disk,
    renamed into place (readable by all, as an ordinary file)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp-", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 would hide a shared cache
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_table(path: str | Path, remake: str):
    """A parquet table; a damaged one is an :class:`ArtifactError` that says ``remake``
    (e.g. "run 'sparsepilot eval --study cross-city' again")."""
    import pandas as pd

    try:
        return pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises its own types for a damaged file
        raise ArtifactError(f"cannot read {str(path)!r}, a damaged file "
                            f"({type(exc).__name__}): {remake}.") from None


def write_manifest(directory: Path, *, stage: str, inputs: dict[str, Any],
                   params: dict[str, Any], summary: dict[str, Any]) -> dict[str, Any]:
    """Write ``manifest.json`` for the files already in ``directory``.

    Only ``created`` varies between two runs on the same inputs.
    """
    from . import __version__

    files = {p.relative_to(directory).as_posix(): sha256_file(p)
             for p in sorted(directory.rglob("*")) if p.is_file() and p.name != MANIFEST}
    manifest = {
        "stage": stage,
        "package_version": __version__,
        "created": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "inputs": inputs,
        "params": params,
        "summary": summary,
        "files": files,
    }
    (directory / MANIFEST).write_bytes(json_bytes(manifest))
    return manifest


def read_manifest(directory: str | Path) -> dict[str, Any]:
    path = Path(directory) / MANIFEST
    if not path.is_file():
        raise ArtifactError(f"artifact {str(directory)!r} has no {MANIFEST}; "
                            f"rebuild it with the stage that writes it.")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ArtifactError(f"{str(path)!r} is not valid JSON ({exc}); rebuild the artifact.") \
            from exc


def verify_artifact(directory: str | Path) -> dict[str, Any]:
    """Check every file against the manifest's hashes; return the manifest.

    Raises
    ------
    ArtifactError
        If a file is missing or its content changed since it was written.
    """
    directory = Path(directory)
    manifest = read_manifest(directory)
    for name, digest in manifest.get("files", {}).items():
        path = directory / name
        if not path.is_file():
            raise ArtifactError(f"artifact {str(directory)!r} lacks {name!r}; rebuild it.")
        if sha256_file(path) != digest:
            raise ArtifactError(f"artifact file {str(path)!r} does not match its manifest "
                                f"hash (corrupted or edited); rebuild the artifact.")
    return manifest
