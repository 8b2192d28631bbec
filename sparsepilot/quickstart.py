"""A first run of the whole pipeline in minutes: the quick profile in a project of its own.

The repository's ``dvc repro`` runs the full profile, and its committed ``dvc.lock`` is the
record of that run, so a first try must not touch it. :func:`quickstart_project` copies
the repository's tracked files (code, ``dvc.yaml``, ``pipeline/``) into a folder of its
own, points it at the quick profile (``pipeline/profiles/quick.yaml``), builds only that
profile's cities, trains one belief-value configuration, and makes it a git repository, which DVC
needs. :func:`run_quickstart` then runs ``dvc repro`` there: scenes, maps, trainings,
every study, the figures and the report, exactly as the full pipeline does, only smaller.
A second call resumes: DVC reruns only what is missing or stale.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

from .artifacts import atomic_directory
from .errors import ArtifactError, ConfigError

__all__ = ["QuickstartProject", "quickstart_project", "run_quickstart"]

#: The parameter profile the quickstart runs (``pipeline/profiles/<name>.yaml``).
QUICK_PROFILE = "quick"
#: The belief-value configurations the quickstart trains (the full run trains six).
QUICK_BELIEF_VALUE = ("default",)
#: The experiments the quickstart trains and evaluates (the full run: every one of
#: ``pipeline/run.yaml``).
QUICK_EXPERIMENTS = ("default",)
#: The file marking a folder as a quickstart project (so a second call resumes it).
_MARKER = ".sparsepilot-quickstart"
#: What the full run wrote, which the quickstart writes anew.
_FULL_RUN_OUTPUTS = ("artifacts", "paper_figures", "dvc.lock", "REPRODUCTION.md")


@dataclass(frozen=True)
class QuickstartProject:
    """A quickstart project folder and where its results appear."""

    root: Path

    @property
    def report(self) -> Path:
        """The reproduction report ``dvc repro`` writes last."""
        return self.root / "REPRODUCTION.md"

    @property
    def figures(self) -> Path:
        """The folder of the paper's figures."""
        return self.root / "paper_figures"

    @property
    def artifacts(self) -> Path:
        """The artifact root: scenes, maps, models, every study's tables."""
        return self.root / "artifacts"


def _git(args: Sequence[str], cwd: Path) -> str:
    done = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        raise ConfigError(f"git {' '.join(args)} failed in {cwd}: {done.stderr.strip()}")
    return done.stdout


def _tracked_files(repo: Path) -> list[str]:
    """The repository's files as git sees them: tracked, and untracked but not ignored."""
    listed = _git(["ls-files", "-co", "--exclude-standard", "-z"], repo).split("\0")
    return [name for name in listed if name and (repo / name).is_file()]


def _point_at_quick_profile(root: Path, repo: Path, scene_dir: Path | None) -> None:
    run_file = root / "pipeline" / "run.yaml"
    run = yaml.safe_load(run_file.read_text())
    run.update(
        profile=QUICK_PROFILE,
        belief_value=list(QUICK_BELIEF_VALUE),
        experiments=list(QUICK_EXPERIMENTS),
    )
    if scene_dir is not None:
        run["scenes"] = {"source": "scene", "args": f"--scene-dir {scene_dir.resolve()}"}
    else:
        args = str(run["scenes"].get("args", ""))
        if run["scenes"].get("source") == "scene" and "--scene-dir" in args:
            # A relative scene folder is relative to the repository, not to the copy.
            given = Path(args.split("--scene-dir", 1)[1].split()[0])
            run["scenes"]["args"] = f"--scene-dir {(repo / given).resolve()}"
    run_file.write_text(yaml.safe_dump(run, sort_keys=False))
    # dvc.yaml builds the scenes and maps of params.yaml's eval.cities: only the
    # profile's own cities here.
    profile = yaml.safe_load((root / "pipeline" / "profiles" / f"{QUICK_PROFILE}.yaml").read_text())
    params_file = root / "pipeline" / "params.yaml"
    params = yaml.safe_load(params_file.read_text())
    params["eval"]["cities"] = list(profile["eval"]["cities"])
    params_file.write_text(yaml.safe_dump(params, sort_keys=False))


def quickstart_project(repo: Path, dest: Path, scene_dir: Path | None = None) -> QuickstartProject:
    """The quickstart project at ``dest``, made from the repository at ``repo`` if new.

    Parameters
    ----------
    repo
        A clone of the sparsepilot repository (the folder holding ``dvc.yaml``).
    dest
        The project folder. Made whole or not at all; an existing quickstart project is
        returned as it is, so that a second run resumes it.
    scene_dir
        A folder of existing Sionna scenes (``<city>/<city>.xml``) to build from; default:
        the scene source of the repository's ``pipeline/run.yaml``.

    Raises
    ------
    ConfigError
        ``repo`` is not a clone of the repository, or git fails.
    ArtifactError
        ``dest`` exists but is not a quickstart project.
    """
    repo, dest = repo.resolve(), dest.resolve()
    if not (repo / "dvc.yaml").is_file() or not (repo / "pipeline" / "run.yaml").is_file():
        raise ConfigError(
            f"{repo} holds no dvc.yaml and pipeline/run.yaml: run the "
            f"quickstart from a clone of the sparsepilot repository."
        )
    if dest.exists():
        if not (dest / _MARKER).is_file():
            raise ArtifactError(
                f"{dest} exists and is not a quickstart project: choose "
                f"another --out folder or remove it."
            )
        return QuickstartProject(dest)
    if scene_dir is not None and not scene_dir.is_dir():
        raise ConfigError(
            f"--scene-dir {scene_dir}: no such folder; give a folder of "
            f"Sionna scenes (<city>/<city>.xml)."
        )
    files = _tracked_files(repo)
    with atomic_directory(dest) as tmp:
        for name in files:
            if Path(name).parts[0] in _FULL_RUN_OUTPUTS:
                continue  # the full run's outputs and lock: the quickstart makes its own
            target = tmp / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(repo / name, target)
        (tmp / _MARKER).write_text(f"made from {repo}\n")
        _point_at_quick_profile(tmp, repo, scene_dir)
        _git(["init", "-q"], tmp)
        _git(["add", "-A"], tmp)
        _git(
            [
                "-c",
                "user.name=sparsepilot",
                "-c",
                "user.email=quickstart@localhost",
                "commit",
                "-qm",
                "sparsepilot quickstart",
            ],
            tmp,
        )
    return QuickstartProject(dest)


def run_quickstart(project: QuickstartProject) -> int:
    """Run ``dvc repro`` in ``project``; its output goes to this process's terminal.

    Returns
    -------
    int
        DVC's exit status (0: every stage, the figures and the report are up to date).
    """
    if shutil.which("dvc") is None:
        raise ConfigError("dvc is not installed: pip install -e '.[pipeline]'.")
    return subprocess.run(["dvc", "repro"], cwd=project.root).returncode
