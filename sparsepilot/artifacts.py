"""The artifact store: where every stage's output lives, how it is written, and what a
missing one tells the user.

Layout (:class:`ArtifactLayout`, under one root, ``artifacts/`` by default)::

    osm/<place>/                 fetched OSM buildings, or the record of an existing scene
    scenes/<city>/               a scene: footprints, mesh, Mitsuba XML, features, manifest
    radiomaps/<city>/            the city's BS maps (the radio-map stage's output; DVC tracks)
    uav-maps/<city>/             the UAV-map memo training and evaluation fill (safe to delete)
    models/<method>/seed-<s>/    one trained model, its training curves and manifest
    eval/<study>/                a study's episodes, tables and manifest
    logs/<study>/                a study's MCAP episode logs
    views/<city>/                the pictures of ``sparsepilot radiomap show`` and ``compare``
    experiments/<name>/          a whole artifact root of its own, for a side experiment

Every stage writes its outputs into a temporary sibling directory and renames it into
place only when all files are written (:func:`atomic_directory`); a single file goes the
same way (:func:`atomic_file`), so an interrupted or failed run never leaves a
half-written artifact. The manifest records the hashes of the inputs, the parameters
read, the package version, and the hash of every file written, so a corrupted or stale
artifact is detected by :func:`verify_artifact`. An artifact a stage needs but cannot find
is an :class:`~sparsepilot.errors.ArtifactError` naming the command that makes it
(``ArtifactLayout.require_*``).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import uuid
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

from .errors import ArtifactError

__all__ = [
    "MANIFEST",
    "MODEL_FILE",
    "EPISODES_FILE",
    "ArtifactLayout",
    "train_command",
    "belief_train_command",
    "eval_command",
    "run_first",
    "sha256_bytes",
    "sha256_file",
    "atomic_directory",
    "atomic_file",
    "atomic_write_bytes",
    "write_manifest",
    "read_manifest",
    "verify_artifact",
    "json_bytes",
    "read_table",
]

MANIFEST = "manifest.json"
#: A trained model's SB3 archive, in its ``models/<method>/seed-<s>/`` folder.
MODEL_FILE = "model.zip"
#: A study's table of episodes (one row per episode), in its ``eval/<study>/`` folder.
EPISODES_FILE = "episodes.parquet"


def train_command(method: str, seed: int | None = None) -> str:
    """The command that trains ``method`` (one ``seed``, or every seed of ``sac.seeds``)."""
    return f"sparsepilot train --method {method}" + (
        "" if seed is None else f" --train-seed {seed}"
    )


def belief_train_command(config: str) -> str:
    """The command that trains the models of the belief-value configuration ``config``."""
    return f"sparsepilot train --belief-config {config}"


def eval_command(study: str, belief_config: str | None = None) -> str:
    """The command that writes ``study``'s ``eval/`` (and ``logs/``) folders; for the
    belief-value study, ``belief_config``'s."""
    config = "" if belief_config is None else f" --belief-config {belief_config}"
    return f"sparsepilot eval --study {study}{config}"


def run_first(what: str, command: str) -> ArtifactError:
    """``"<what>: run '<command>' first."``: the error for an input a stage lacks."""
    return ArtifactError(f"{what}: run '{command}' first.")


@dataclass(frozen=True)
class ArtifactLayout:
    """Every artifact's place under one root; nothing else builds an artifact path.

    The path methods only name a place (nothing is created or checked); the ``require_*``
    methods check that a stage's input is there and otherwise raise an
    :class:`~sparsepilot.errors.ArtifactError` naming the command that makes it; the
    listings (:meth:`studies`, :meth:`trained_methods`, :meth:`model_seeds`) say what is
    there.

    Attributes
    ----------
    root
        The artifacts folder (``--artifacts``, ``artifacts/`` by default).
    """

    root: Path

    def __post_init__(self) -> None:
        object.__setattr__(self, "root", Path(self.root))  # a str root is a common slip

    # --- places ---------------------------------------------------------------------------
    def osm(self, name: str) -> Path:
        """``osm/<name>/``: a place's fetched OSM buildings (GeoParquet, WGS84) and query, or
        the record of the existing scene it imports."""
        return self.root / "osm" / name

    def scene(self, city: str) -> Path:
        """``scenes/<city>/``: a scene artifact (footprints, mesh, XML, features, BS sites)."""
        return self.root / "scenes" / city

    def radiomaps(self, city: str) -> Path:
        """``radiomaps/<city>/``: the city's BS-map cache and the radio-map stage's manifest."""
        return self.root / "radiomaps" / city

    def uav_maps(self, city: str) -> Path:
        """``uav-maps/<city>/``: the UAV-map cache that training and evaluation fill as UAVs
        move, or ``radiomap build --uav-lattice`` precomputes; a memo, safe to delete."""
        return self.root / "uav-maps" / city

    def models(self, method: str) -> Path:
        """``models/<method>/``: one folder per training seed (:meth:`model`)."""
        return self.root / "models" / method

    def model(self, method: str, seed: int) -> Path:
        """``models/<method>/seed-<seed>/``: one trained model (:data:`MODEL_FILE`), its
        curves (``episodes.csv``, ``updates.csv``) and manifest."""
        return self.models(method) / f"seed-{int(seed)}"

    def checkpoint(self, method: str, seed: int) -> Path:
        """``checkpoints/<method>/seed-<seed>/``: the newest state of a training in progress
        (:func:`sparsepilot.agents.sac.train_sac`), removed once its model is written; kept
        apart from ``models/``, which DVC clears before it reruns the training stage."""
        return self.root / "checkpoints" / method / f"seed-{int(seed)}"

    def eval(self, study: str) -> Path:
        """``eval/<study>/``: a study's episodes (:data:`EPISODES_FILE`), tables, manifest."""
        return self.root / "eval" / study

    def episodes(self, study: str) -> Path:
        """``eval/<study>/episodes.parquet``: one row per episode of the study."""
        return self.eval(study) / EPISODES_FILE

    def logs(self, study: str) -> Path:
        """``logs/<study>/``: one MCAP episode log per (city, method, variant, seed)."""
        return self.root / "logs" / study

    def views(self, city: str) -> Path:
        """``views/<city>/``: pictures drawn on request (``radiomap show``, ``compare``)."""
        return self.root / "views" / city

    def experiments(self, name: str) -> ArtifactLayout:
        """``experiments/<name>/``: the artifact root of a side experiment (a whole layout
        of its own, e.g. a run with other parameters to compare against)."""
        return ArtifactLayout(self.root / "experiments" / name)

    # --- listings -------------------------------------------------------------------------
    def studies(self) -> list[str]:
        """The studies with an ``eval/`` folder, by name (unfinished writes, hidden, left
        out)."""
        return _names(self.root / "eval")

    def trained_methods(self) -> list[str]:
        """The methods with a ``models/`` folder, by name."""
        return _names(self.root / "models")

    def model_seeds(self, method: str) -> list[int]:
        """The training seeds of ``method`` with a model folder, ascending."""
        names = (
            n.removeprefix("seed-") for n in _names(self.models(method)) if n.startswith("seed-")
        )
        return sorted(int(n) for n in names if n.isdigit())

    # --- inputs a stage needs -------------------------------------------------------------
    def require_scene(self, city: str) -> Path:
        """:meth:`scene`, or an error naming the command that builds it."""
        path = self.scene(city)
        if not (path / MANIFEST).is_file():
            raise ArtifactError(
                f"no scene for {city!r} in {path}: run 'sparsepilot scenes "
                f"build --city {city}' (or 'scenes import') first."
            )
        return path

    def require_radiomaps(self, city: str) -> Path:
        """:meth:`radiomaps` with the radio-map stage's manifest, or an error naming the
        command that computes the BS maps."""
        path = self.radiomaps(city)
        if not (path / MANIFEST).is_file():
            raise run_first(
                f"no radio maps for {city!r} in {path}", f"sparsepilot radiomap build --city {city}"
            )
        return path

    def require_model(self, method: str, seed: int, *, needed_by: str | None = None) -> Path:
        """``models/<method>/seed-<seed>/model.zip``, or an error naming the command that
        trains it; ``needed_by`` names who needs it (default: ``method 'method'``)."""
        path = self.model(method, seed) / MODEL_FILE
        if not path.is_file():
            who = needed_by or f"method {method!r}"
            raise run_first(f"{who} needs the trained model {path}", train_command(method, seed))
        return path

    def require_trained(self, method: str) -> list[int]:
        """:meth:`model_seeds`, or an error naming the command that trains ``method`` where
        no seed is trained."""
        seeds = self.model_seeds(method)
        if not seeds:
            raise run_first(
                f"no trained {method!r} in {self.models(method)}", train_command(method)
            )
        return seeds

    def require_training_curves(self, method: str, seed: int) -> tuple[Path, Path]:
        """A trained model's ``episodes.csv`` (episode returns) and ``updates.csv`` (losses),
        or an error naming the command that trains it."""
        folder = self.model(method, seed)
        paths = (folder / "episodes.csv", folder / "updates.csv")
        for path in paths:
            if not path.is_file():
                raise run_first(f"no training curve at {path}", train_command(method, seed))
        return paths

    def require_eval(
        self, study: str, file: str = EPISODES_FILE, *, needed_by: str | None = None
    ) -> Path:
        """``eval/<study>/<file>``, or an error naming the command that runs ``study``;
        ``needed_by`` names who reads it (a derived study, the report)."""
        path = self.eval(study) / file
        if not path.is_file():
            what = (
                f"{needed_by} reads {path}"
                if needed_by
                else f"no {file} of the {study} study in {path.parent}"
            )
            raise run_first(what, eval_command(study))
        return path

    def require_logs(self, study: str, patterns: Iterable[str]) -> list[Path]:
        """The episode logs in ``logs/<study>/`` whose names match one of ``patterns``
        (globs), sorted; an error naming the command that writes them where none does."""
        folder, patterns = self.logs(study), list(patterns)
        found = sorted({p for pattern in patterns for p in folder.glob(pattern)})
        if not found:
            raise run_first(
                f"no episode log like {', '.join(patterns)} in {folder} (the "
                f"{study} study writes them)",
                eval_command(study),
            )
        return found


def _names(folder: Path) -> list[str]:
    """The sub-folders of ``folder`` by name, sorted; none if it does not exist. A hidden
    one is a write in progress (:func:`atomic_directory`)."""
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir() if p.is_dir() and not p.name.startswith("."))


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


@contextmanager
def atomic_file(path: str | Path) -> Iterator[BinaryIO]:
    """Yield a binary file that replaces ``path`` whole, or not at all.

    The file is a temporary sibling of ``path`` (hidden, named uniquely per writer, so
    concurrent writers of one path never share it), created with the mode ``open`` gives
    (``0o666`` less the umask: readable by all, like any artifact; ``mkstemp``'s ``0600``
    would hide a shared cache from other users). On a clean exit it is flushed to disk and
    renamed onto ``path`` (atomic on a POSIX file system: a reader sees the old file or
    the new one); on an exception it is removed and ``path`` is left as it was. The folder
    of ``path`` is created if missing.

    Parameters
    ----------
    path
        The file to write (replaced if it exists).

    Yields
    ------
    BinaryIO
        The temporary file, open for writing; keep it open as long as the write lasts
        (e.g. a log written episode by episode).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:12]}")
    fh = open(tmp, "xb")  # outside the try: a name that is not ours is never removed
    try:
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all (:func:`atomic_file`)."""
    with atomic_file(path) as fh:
        fh.write(data)


def read_table(path: str | Path, remake: str):
    """A parquet table; a damaged one is an :class:`ArtifactError` that says ``remake``
    (e.g. "run 'sparsepilot eval --study cross-city' again")."""
    import pandas as pd

    try:
        return pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises its own types for a damaged file
        raise ArtifactError(
            f"cannot read {str(path)!r}, a damaged file ({type(exc).__name__}): {remake}."
        ) from None


def write_manifest(
    directory: Path,
    *,
    stage: str,
    inputs: dict[str, Any],
    params: dict[str, Any],
    summary: dict[str, Any],
) -> dict[str, Any]:
    """Write ``manifest.json`` for the files already in ``directory``.

    It holds no time of day, so that a stage whose outputs are themselves deterministic
    (a scene, its BS maps) rebuilds byte for byte: DVC then sees the same hash and reruns
    nothing after it, e.g. on a machine that pulled the trained models but rebuilt the
    scenes. Timings (``summary["seconds"]``) belong only to stages whose outputs vary anyway.
    """
    from . import __version__

    files = {
        p.relative_to(directory).as_posix(): sha256_file(p)
        for p in sorted(directory.rglob("*"))
        if p.is_file() and p.name != MANIFEST
    }
    manifest = {
        "stage": stage,
        "package_version": __version__,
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
        raise ArtifactError(
            f"artifact {str(directory)!r} has no {MANIFEST}; "
            f"rebuild it with the stage that writes it."
        )
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ArtifactError(
            f"{str(path)!r} is not valid JSON ({exc}); rebuild the artifact."
        ) from exc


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
            raise ArtifactError(
                f"artifact file {str(path)!r} does not match its manifest "
                f"hash (corrupted or edited); rebuild the artifact."
            )
    return manifest
