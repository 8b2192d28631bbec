"""Bad input on every command: one line that names the value and the fix, no traceback,
no half-written artifact.

Every case runs on its own copy of one artifact root (the test town's scene, its radio
maps, a tiny trained model, an evaluation with its episode log), damaged as the case
says, and checks:

- the exit code is 1 (our :func:`~sparsepilot.cli.common.guarded`: exactly one line on
  stderr, ``error: ...``) or 2 (a typer/click usage error: a box with exactly one
  message line);
- no traceback, and no exception other than the exit escaped the command;
- the message holds the case's fragments: the bad value and the way to fix it;
- a recursive listing (path and SHA-256 of every file, every folder, every link) of
  the case's whole tmp folder, the artifact root included, is the same before and after.
  The one difference allowed is the radio-map cache's own safe recomputation: new,
  complete cache entries under ``radiomaps/<city>/`` (a data file
  ``<fidelity>-<key32>.<sha16>.bin`` whose SHA-256 begins with the ``sha16`` of its name,
  and the record ``<fidelity>-<key32>.json`` beside it) and a ``radiomaps/<city>/uav/``
  folder to hold them; nothing removed, nothing else changed. No case here needs even
  that today: each fails before a map is computed.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest
from typer.testing import CliRunner

from sparsepilot import __version__
from sparsepilot.agents.train import train_method
from sparsepilot.cli import app

runner = CliRunner()
REPO = Path(__file__).resolve().parents[1]
ENV = {"COLUMNS": "400", "NO_COLOR": "1"}

SAMPLES = ["--set", "radio.samples_per_tx=4000"]
ONE_SEED = ["--set", "sac.seeds=[0]"]
MODEL = Path("models/sparsepilot/seed-0/model.zip")
LOG = Path("logs/cross-city/town__static__default.mcap")
TABLE = Path("eval/cross-city/episodes.parquet")


def _run(args: list[str]):
    return runner.invoke(app, args, env=ENV)


@pytest.fixture(scope="module")
def base(tmp_path_factory, town, small):
    """The test town, its radio maps, a tiny SparsePilot model (seed 0), and a baseline's
    cross-city evaluation with its episode log."""
    root = tmp_path_factory.mktemp("cli-errors")
    shutil.copytree(town.directory, root / "scenes" / "town")
    train_method(
        "sparsepilot", "town", small.replace("radio", samples_per_tx=4000), root, seed=0, steps=120
    )
    art = ["--artifacts", str(root)]
    for args in (
        ["radiomap", "build", "--city", "town", *SAMPLES, *art],
        ["eval", "--city", "town", "--method", "static", "--episodes", "1", *SAMPLES, *art],
    ):
        result = _run(args)
        assert result.exit_code == 0, result.output
    assert (root / MODEL).is_file() and (root / LOG).is_file() and (root / TABLE).is_file()
    return root


# --- damage ---------------------------------------------------------------------------


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _overwrite(path: Path, text: str = "not what it should be\n") -> None:
    path.write_text(text)


def _append(path: Path) -> None:
    with open(path, "a", encoding="utf-8") as fh:
        fh.write("<!-- edited -->\n")


def _remove(path: Path) -> None:
    path.unlink()


def _inputs(tmp: Path) -> None:
    """Files the cases point options at, outside the artifact root."""
    inputs = tmp / "in"
    inputs.mkdir()
    (inputs / "bad.yaml").write_text(": : :\n")
    (inputs / "list.yaml").write_text("- scene\n- radio\n")
    (inputs / "dangling.yaml").symlink_to(inputs / "gone.yaml")
    (inputs / "folder").mkdir()


@dataclass(frozen=True)
class Case:
    """``args`` may hold ``{art}`` (the artifact root) and ``{in}`` (the inputs folder);
    ``damage`` is (a path under the case's tmp folder, what to do to it)."""

    args: tuple[str, ...]
    fragments: tuple[str, ...]
    damage: tuple = ()
    usage: bool = False  # a typer/click usage error: exit 2 and a box
    copy_scene: bool = False  # a copy of the town's scene folder at {in}/scene


def case(id_: str, *args: str, fragments, damage=(), usage=False, copy_scene=False):
    return pytest.param(Case(tuple(args), tuple(fragments), damage, usage, copy_scene), id=id_)


ART = ("--artifacts", "{art}")
SCENE = "art/scenes/town"

#: Commands that read the parameters, with arguments that are otherwise fine.
WITH_PARAMS = {
    "scenes-fetch": ("scenes", "fetch", "--city", "raleigh"),
    "scenes-build": ("scenes", "build", "--city", "raleigh"),
    "scenes-import": ("scenes", "import", "--city", "raleigh"),
    "radiomap-build": ("radiomap", "build", "--city", "town"),
    "radiomap-lattice": ("radiomap", "lattice", "--city", "town"),
    "radiomap-show": ("radiomap", "show", "--city", "town", "--tx", "0,0,120"),
    "train": ("train", "--city", "town", "--steps", "10"),
    "eval": ("eval", "--city", "town", "--method", "static", "--episodes", "1"),
    "figures": ("figures", "--out", "{in}/figures"),
}

#: Bad parameters: (id, options, fragments, usage error).
BAD_PARAMS = [
    (
        "set-unknown-section",
        ("--set", "nosuch.key=1"),
        ("'nosuch.key=1'", "unknown section 'nosuch'", "known: scene, radio"),
        False,
    ),
    ("set-unknown-key", ("--set", "radio.nosuch=1"), ("radio.nosuch",), False),
    (
        "set-negative-cell",
        ("--set", "radio.cell_size_m=-5"),
        ("radio.cell_size_m", "-5", "'radio.cell_size_m=-5'"),
        False,
    ),
    (
        "set-brackets",
        ("--set", "episode.uav_z_range_m=[220,50]"),
        ("episode.uav_z_range_m", "[220", "[low, high]"),
        False,
    ),
    (
        "params-folder",
        ("--params", "{in}/folder"),
        ("'--params'", "in/folder", "is a directory"),
        True,
    ),
    (
        "params-broken-link",
        ("--params", "{in}/dangling.yaml"),
        ("dangling.yaml", "does not exist", "pass --params PATH"),
        False,
    ),
    (
        "params-bad-yaml",
        ("--params", "{in}/bad.yaml"),
        ("bad.yaml", "is not valid YAML", "line 1, column 1"),
        False,
    ),
    (
        "params-list",
        ("--params", "{in}/list.yaml"),
        ("list.yaml", "must hold a mapping of sections", "got list"),
        False,
    ),
    (
        "profile-missing",
        ("--profile", "nosuch"),
        ("profiles/nosuch.yaml", "does not exist", "quick, full"),
        False,
    ),
    ("profile-bad-yaml", ("--profile", "{in}/bad.yaml"), ("bad.yaml", "is not valid YAML"), False),
]

PARAM_CASES = [
    case(f"{command}-{name}", *args, *options, *ART, fragments=fragments, usage=usage)
    for command, args in WITH_PARAMS.items()
    for name, options, fragments, usage in BAD_PARAMS
]

GOTHAM = ("unknown city 'gotham'", "known cities: raleigh")
NO_GOTHAM_SCENE = ("scenes/gotham", "sparsepilot scenes build")
MODEL_HINT = (
    "seed-0/model.zip",
    "train it again: sparsepilot train --method sparsepilot --train-seed 0",
)
EVAL_TOWN = ("eval", "--city", "town", "--episodes", "1", *SAMPLES, *ONE_SEED)

CASES = [
    *PARAM_CASES,
    # --- scenes -----------------------------------------------------------------------
    case(
        "scenes-list-option",
        "scenes",
        "list",
        "--city",
        "gotham",
        fragments=("No such option: --city",),
        usage=True,
    ),
    case("scenes-fetch-city", "scenes", "fetch", "--city", "gotham", *ART, fragments=GOTHAM),
    case(
        "scenes-fetch-bbox",
        "scenes",
        "fetch",
        "--name",
        "x",
        "--bbox",
        "1,2",
        *ART,
        fragments=("--bbox '1,2'", "4 comma-separated numbers", "e.g. --bbox"),
    ),
    case(
        "scenes-fetch-source",
        "scenes",
        "fetch",
        "--city",
        "raleigh",
        "--source",
        "ftp",
        *ART,
        fragments=("--source 'ftp'", "osm, local, scene"),
    ),
    case(
        "scenes-fetch-osm-file",
        "scenes",
        "fetch",
        "--city",
        "raleigh",
        "--osm-file",
        "{in}/missing.osm",
        *ART,
        fragments=("'--osm-file'", "missing.osm", "does not exist"),
        usage=True,
    ),
    case("scenes-build-city", "scenes", "build", "--city", "gotham", *ART, fragments=GOTHAM),
    case(
        "scenes-build-center",
        "scenes",
        "build",
        "--name",
        "x",
        "--center",
        "35",
        *ART,
        fragments=("--center '35'", "2 comma-separated numbers", "e.g. --center"),
    ),
    case(
        "scenes-build-osm-file",
        "scenes",
        "build",
        "--city",
        "raleigh",
        "--osm-file",
        "{in}/missing.osm",
        *ART,
        fragments=("'--osm-file'", "missing.osm", "does not exist"),
        usage=True,
    ),
    case("scenes-import-city", "scenes", "import", "--city", "gotham", *ART, fragments=GOTHAM),
    case(
        "scenes-import-scene-xml",
        "scenes",
        "import",
        "--name",
        "x",
        "--center",
        "35,-80",
        "--scene-xml",
        "{in}/missing.xml",
        *ART,
        fragments=("'--scene-xml'", "missing.xml", "does not exist"),
        usage=True,
    ),
    case(
        "scenes-import-scene-dir",
        "scenes",
        "import",
        "--city",
        "raleigh",
        "--scene-dir",
        "{in}/nowhere",
        *ART,
        fragments=("'--scene-dir'", "in/nowhere", "does not exist"),
        usage=True,
    ),
    case(
        "scenes-fetch-osm-dir",
        "scenes",
        "fetch",
        "--city",
        "raleigh",
        "--osm-dir",
        "{in}/bad.yaml",
        *ART,
        fragments=("'--osm-dir'", "bad.yaml", "is a file"),
        usage=True,
    ),
    case(
        "scenes-import-mesh-removed",
        "scenes",
        "import",
        "--name",
        "x",
        "--center",
        "35,-80",
        "--scene-xml",
        "{in}/scene/scene.xml",
        *ART,
        copy_scene=True,
        damage=(("in/scene/meshes/wall.ply", _remove),),
        fragments=("wall.ply",),
    ),
    case(
        "scenes-import-xml-altered",
        "scenes",
        "import",
        "--name",
        "x",
        "--center",
        "35,-80",
        "--scene-xml",
        "{in}/scene/scene.xml",
        *ART,
        copy_scene=True,
        damage=(("in/scene/scene.xml", _overwrite),),
        fragments=("scene.xml",),
    ),
    case("scenes-show-city", "scenes", "show", "--city", "gotham", *ART, fragments=NO_GOTHAM_SCENE),
    case(
        "scenes-show-parquet-removed",
        "scenes",
        "show",
        "--city",
        "town",
        *ART,
        damage=((f"{SCENE}/buildings.parquet", _remove),),
        fragments=("buildings.parquet", "scenes/town", "rebuild"),
    ),
    case(
        "scenes-show-manifest-truncated",
        "scenes",
        "show",
        "--city",
        "town",
        *ART,
        damage=((f"{SCENE}/manifest.json", _truncate),),
        fragments=("manifest.json", "not valid JSON", "rebuild"),
    ),
    # --- radiomap ---------------------------------------------------------------------
    case(
        "radiomap-build-city",
        "radiomap",
        "build",
        "--city",
        "gotham",
        *ART,
        fragments=NO_GOTHAM_SCENE,
    ),
    case(
        "radiomap-lattice-city",
        "radiomap",
        "lattice",
        "--city",
        "gotham",
        *ART,
        fragments=NO_GOTHAM_SCENE,
    ),
    case(
        "radiomap-lattice-engine",
        "radiomap",
        "lattice",
        "--city",
        "town",
        "--engine",
        "optix",
        *ART,
        fragments=("--engine 'optix'", "embree"),
    ),
    case(
        "radiomap-build-fidelity",
        "radiomap",
        "build",
        "--city",
        "town",
        "--fidelity",
        "best",
        *ART,
        fragments=("--fidelity 'best'", "paper, converged, both"),
    ),
    case(
        "radiomap-build-parquet-removed",
        "radiomap",
        "build",
        "--city",
        "town",
        *SAMPLES,
        *ART,
        damage=((f"{SCENE}/buildings.parquet", _remove),),
        fragments=("buildings.parquet", "rebuild"),
    ),
    case(
        "radiomap-build-xml-altered",
        "radiomap",
        "build",
        "--city",
        "town",
        *SAMPLES,
        *ART,
        damage=((f"{SCENE}/scene.xml", _append),),
        fragments=("scene.xml", "does not match", "rebuild"),
    ),
    case(
        "radiomap-build-manifest-truncated",
        "radiomap",
        "build",
        "--city",
        "town",
        *SAMPLES,
        *ART,
        damage=((f"{SCENE}/manifest.json", _truncate),),
        fragments=("manifest.json", "not valid JSON", "rebuild"),
    ),
    case(
        "radiomap-show-tx-two",
        "radiomap",
        "show",
        "--city",
        "town",
        "--tx",
        "1,2",
        *ART,
        fragments=("--tx '1,2'", "3 comma-separated numbers", "e.g. --tx 0,0,120"),
    ),
    case(
        "radiomap-show-tx-letters",
        "radiomap",
        "show",
        "--city",
        "town",
        "--tx",
        "a,b,c",
        *ART,
        fragments=("--tx 'a,b,c'", "3 comma-separated numbers", "e.g. --tx 0,0,120"),
    ),
    case(
        "radiomap-show-city",
        "radiomap",
        "show",
        "--city",
        "gotham",
        "--tx",
        "0,0,120",
        *ART,
        fragments=NO_GOTHAM_SCENE,
    ),
    case(
        "radiomap-show-kind",
        "radiomap",
        "show",
        "--city",
        "town",
        "--tx",
        "0,0,120",
        "--kind",
        "satellite",
        *SAMPLES,
        *ART,
        fragments=("--kind 'satellite'", "uav, bs"),
    ),
    case(
        "radiomap-show-parquet-removed",
        "radiomap",
        "show",
        "--city",
        "town",
        "--tx",
        "0,0,120",
        *SAMPLES,
        *ART,
        damage=((f"{SCENE}/buildings.parquet", _remove),),
        fragments=("buildings.parquet", "rebuild"),
    ),
    case(
        "radiomap-compare-city",
        "radiomap",
        "compare",
        "--city",
        "gotham",
        *ART,
        fragments=NO_GOTHAM_SCENE,
    ),
    # --- train ------------------------------------------------------------------------
    case(
        "train-city", "train", "--city", "gotham", "--steps", "10", *ART, fragments=NO_GOTHAM_SCENE
    ),
    case(
        "train-method",
        "train",
        "--method",
        "dqn",
        *ART,
        fragments=("--method 'dqn'", "raw-sac, sparsepilot-random, sparsepilot"),
    ),
    case("train-seed", "train", "--train-seed", "-1", *ART, fragments=("--train-seed -1", ">= 0")),
    case(
        "train-steps-zero",
        "train",
        "--steps",
        "0",
        *ART,
        fragments=("'--steps'", "0; it must be at least 1"),
        usage=True,
    ),
    case(
        "train-parquet-removed",
        "train",
        "--city",
        "town",
        "--steps",
        "10",
        *SAMPLES,
        *ART,
        damage=((f"{SCENE}/buildings.parquet", _remove),),
        fragments=("buildings.parquet", "rebuild"),
    ),
    case(
        "train-xml-altered",
        "train",
        "--city",
        "town",
        "--steps",
        "10",
        *SAMPLES,
        *ART,
        damage=((f"{SCENE}/scene.xml", _append),),
        fragments=("scene.xml", "does not match", "rebuild"),
    ),
    # --- eval -------------------------------------------------------------------------
    case(
        "eval-episodes-zero",
        "eval",
        "--city",
        "town",
        "--episodes",
        "0",
        *ART,
        fragments=("'--episodes'", "0; it must be at least 1"),
        usage=True,
    ),
    case(
        "eval-city",
        "eval",
        "--city",
        "gotham",
        "--method",
        "static",
        *ART,
        fragments=("'gotham'", "sparsepilot scenes build --city gotham"),
    ),
    case(
        "eval-study",
        "eval",
        "--study",
        "nosuch",
        *ART,
        fragments=("--study 'nosuch'", "cross-city, probing"),
    ),
    case(
        "eval-method",
        "eval",
        "--city",
        "town",
        "--method",
        "magic",
        *ART,
        fragments=("--method magic", "no such method", "static, random"),
    ),
    case(
        "eval-model-truncated",
        *EVAL_TOWN,
        "--method",
        "sparsepilot",
        *ART,
        damage=((f"art/{MODEL}", _truncate),),
        fragments=MODEL_HINT,
    ),
    case(
        "eval-model-overwritten",
        *EVAL_TOWN,
        "--method",
        "sparsepilot",
        *ART,
        damage=((f"art/{MODEL}", _overwrite),),
        fragments=MODEL_HINT,
    ),
    case(
        "eval-threads-zero",
        "eval",
        "--city",
        "town",
        "--threads",
        "0",
        *ART,
        fragments=("'--threads'", "0; it must be at least 1"),
        usage=True,
    ),
    case(
        "eval-jobs-zero",
        "eval",
        "--city",
        "town",
        "--jobs",
        "-2",
        *ART,
        fragments=("'--jobs'", "-2; it must be at least 1"),
        usage=True,
    ),
    case(
        "eval-model-removed",
        *EVAL_TOWN,
        "--method",
        "sparsepilot",
        *ART,
        damage=((f"art/{MODEL}", _remove),),
        fragments=(
            "seed-0/model.zip",
            "run 'sparsepilot train --method sparsepilot --train-seed 0'",
        ),
    ),
    case(
        "eval-parquet-removed",
        *EVAL_TOWN,
        "--method",
        "static",
        *ART,
        damage=((f"{SCENE}/buildings.parquet", _remove),),
        fragments=("buildings.parquet", "rebuild"),
    ),
    case(
        "eval-xml-altered",
        *EVAL_TOWN,
        "--method",
        "static",
        *ART,
        damage=((f"{SCENE}/scene.xml", _append),),
        fragments=("scene.xml", "does not match", "rebuild"),
    ),
    case(
        "eval-manifest-truncated",
        *EVAL_TOWN,
        "--method",
        "static",
        *ART,
        damage=((f"{SCENE}/manifest.json", _truncate),),
        fragments=("manifest.json", "not valid JSON", "rebuild"),
    ),
    # --- the studies beyond the evaluation's, and the belief-value trainings -----------
    case(
        "eval-belief-config",
        "eval",
        "--study",
        "belief-value",
        "--belief-config",
        "nosuch",
        *ART,
        fragments=(
            "'nosuch'",
            "the configurations: default, one-hotspot",
            "belief-value-nosuch.yaml",
        ),
    ),
    case(
        "eval-belief-value-untrained",
        "eval",
        "--study",
        "belief-value",
        "--belief-config",
        "uniform",
        "--episodes",
        "1",
        *ART,
        fragments=(
            "no sparsepilot model for seed 0",
            "run 'sparsepilot train --belief-config uniform' first",
        ),
    ),
    case(
        "eval-belief-value-summary-none",
        "eval",
        "--study",
        "belief-value-summary",
        *ART,
        fragments=(
            "no belief-value configuration is evaluated",
            "run 'sparsepilot eval --study belief-value --belief-config default' first",
        ),
    ),
    case(
        "eval-theory-methods",
        "eval",
        "--study",
        "theory",
        "--method",
        "static",
        *ART,
        fragments=("the theory study takes no methods", "cities, episodes, seed"),
    ),
    case(
        "eval-theory-delta",
        "eval",
        "--study",
        "theory",
        "--set",
        "theory.delta=2",
        *ART,
        fragments=("theory.delta = 2", "in (0, 1)", "'theory.delta=2'"),
    ),
    case(
        "eval-perfect-information-overlap",
        "eval",
        "--study",
        "perfect-information",
        "--city",
        "town",
        "--set",
        "perfect_information.train_seed=1000",
        *ART,
        fragments=("perfect_information.train_seed = 1000", "set it past 1019"),
    ),
    case(
        "train-belief-config",
        "train",
        "--belief-config",
        "nosuch",
        *ART,
        fragments=("'nosuch'", "the configurations: default, one-hotspot"),
    ),
    case(
        "train-belief-config-method",
        "train",
        "--belief-config",
        "uniform",
        "--method",
        "raw-sac",
        "--steps",
        "10",
        *ART,
        fragments=("--belief-config uniform", "leave out --method, --steps"),
    ),
    # --- figures and report -----------------------------------------------------------
    case(
        "figures-only",
        "figures",
        "--only",
        "fig99",
        "--out",
        "{in}/figures",
        *ART,
        fragments=("--only fig99", "no such figure", "cross_city"),
    ),
    case(
        "figures-table-corrupt",
        "figures",
        "--only",
        "cross_city",
        "--out",
        "{in}/figures",
        *ART,
        damage=((f"art/{TABLE}", _overwrite),),
        fragments=(
            "eval/cross-city/episodes.parquet",
            "damaged",
            "run 'sparsepilot eval --study cross-city' again",
        ),
    ),
    case(
        "report-no-paper",
        "report",
        "--out",
        "{in}/R.md",
        "--figures",
        "{in}/figures",
        *ART,
        fragments=("--paper 'pipeline/paper.yaml'", "does not exist"),
    ),
    case(
        "report-paper-bad-yaml",
        "report",
        "--paper",
        "{in}/bad.yaml",
        "--out",
        "{in}/R.md",
        *ART,
        fragments=("bad.yaml", "is not valid YAML", "line 1, column 1", "pipeline/paper.yaml"),
    ),
    case(
        "report-paper-list",
        "report",
        "--paper",
        "{in}/list.yaml",
        "--out",
        "{in}/R.md",
        *ART,
        fragments=("list.yaml", "mapping", "got list"),
    ),
    case(
        "report-out-folder-missing",
        "report",
        "--paper",
        "{repo}/pipeline/paper.yaml",
        "--out",
        "{in}/nowhere/R.md",
        *ART,
        fragments=("nowhere", "does not exist"),
    ),
    case(
        "report-eval-manifest-corrupt",
        "report",
        "--paper",
        "{repo}/pipeline/paper.yaml",
        "--out",
        "{in}/R.md",
        *ART,
        damage=(("art/eval/cross-city/manifest.json", _truncate),),
        fragments=(
            "eval/cross-city/manifest.json",
            "not valid JSON",
            "rebuild the artifact: sparsepilot eval --study cross-city",
        ),
    ),
    case(
        "report-model-corrupt",
        "report",
        "--paper",
        "{repo}/pipeline/paper.yaml",
        "--out",
        "{in}/R.md",
        *ART,
        damage=((f"art/{MODEL}", _truncate),),
        fragments=(
            "model.zip",
            "does not match its manifest hash",
            "sparsepilot train --method sparsepilot --train-seed 0",
        ),
    ),
    # --- logs -------------------------------------------------------------------------
    case(
        "logs-show-truncated",
        "logs",
        "show",
        f"{{art}}/{LOG}",
        damage=((f"art/{LOG}", _truncate),),
        fragments=("town__static__default.mcap", "damaged"),
    ),
    case(
        "logs-show-overwritten",
        "logs",
        "show",
        f"{{art}}/{LOG}",
        damage=((f"art/{LOG}", _overwrite),),
        fragments=("town__static__default.mcap", "not an MCAP file"),
    ),
    case(
        "logs-show-missing",
        "logs",
        "show",
        "{in}/missing.mcap",
        fragments=("missing.mcap", "no episode log"),
    ),
    case(
        "logs-show-folder",
        "logs",
        "show",
        "{in}/folder",
        fragments=("in/folder", "is a directory"),
        usage=True,
    ),
    case(
        "logs-replay-truncated",
        "logs",
        "replay",
        f"{{art}}/{LOG}",
        *ART,
        damage=((f"art/{LOG}", _truncate),),
        fragments=("town__static__default.mcap", "damaged"),
    ),
    case(
        "logs-replay-table-corrupt",
        "logs",
        "replay",
        f"{{art}}/{LOG}",
        *ART,
        damage=((f"art/{TABLE}", _overwrite),),
        fragments=(
            "eval/cross-city/episodes.parquet",
            "damaged",
            "run 'sparsepilot eval --study cross-city' again, or pass --table",
        ),
    ),
    case(
        "logs-replay-table-missing",
        "logs",
        "replay",
        f"{{art}}/{LOG}",
        "--table",
        "{in}/missing.parquet",
        *ART,
        fragments=("missing.parquet", "--table"),
    ),
    case(
        "logs-layout-out",
        "logs",
        "layout",
        "--out",
        "{in}/bad.yaml/layout.json",
        fragments=("cannot write the layout to", "bad.yaml/layout.json"),
    ),
    # --- quickstart -------------------------------------------------------------------
    case(
        "quickstart-repo",
        "quickstart",
        "--repo",
        "{in}/folder",
        "--out",
        "{in}/quick",
        fragments=("in/folder holds no dvc.yaml", "from a clone of the sparsepilot"),
    ),
    # --- the root ---------------------------------------------------------------------
    case("root-command", "radiomaps", fragments=("No such command 'radiomaps'",), usage=True),
    case(
        "root-option", "--verson", fragments=("No such option: --verson", "--version"), usage=True
    ),
]


# --- checks ---------------------------------------------------------------------------


def _listing(root: Path) -> dict[str, str]:
    """Every folder, link and file (with its SHA-256) under ``root``."""
    found = {}
    for path in sorted(root.rglob("*")):
        key = path.relative_to(root).as_posix()
        if path.is_symlink():
            found[key] = f"-> {os.readlink(path)}"
        elif path.is_dir():
            found[key + "/"] = "dir"
        else:
            found[key] = hashlib.sha256(path.read_bytes()).hexdigest()
    return found


CACHE_ENTRY = re.compile(
    r"art/radiomaps/[^/]+/(uav/)?(paper|converged)-[0-9a-f]{32}"
    r"(\.json|\.(?P<sha>[0-9a-f]{16})\.bin)"
)


def _cache_recomputation(before: dict[str, str], after: dict[str, str]) -> set[str]:
    """The changes the radio-map cache may make: new complete entries (a data file whose
    SHA-256 begins with the 16 hex digits in its name, and a record beside such a data
    file), and the ``uav/`` folder that holds them. Nothing removed, nothing else changed."""
    added = set(after) - set(before)
    data = {
        key
        for key in added
        if (m := CACHE_ENTRY.fullmatch(key)) and m["sha"] and after[key].startswith(m["sha"])
    }
    stems = {key.split(".")[0] for key in data}
    records = {
        key
        for key in added
        if CACHE_ENTRY.fullmatch(key)
        and key.endswith(".json")
        and key.removesuffix(".json") in stems
    }
    folders = {key for key in added if re.fullmatch(r"art/radiomaps/[^/]+/uav/", key)}
    return data | records | folders


def test_the_cache_allowance_is_narrow():
    stem = "art/radiomaps/town/uav/paper-" + "a" * 32
    good, bad = "1" * 64, "2" * 16
    before = {"art/radiomaps/town/": "dir"}
    after = {
        **before,
        "art/radiomaps/town/uav/": "dir",
        f"{stem}.{good[:16]}.bin": good,
        f"{stem}.json": "r",
        f"{stem[:-1]}b.json": "r",  # a record without its data
        f"{stem}.{bad}.bin": good[:-1] + "0",  # data that does not match its name
        "art/radiomaps/town/.x.tmp-1": "t",
        "art/models/m/seed-0/": "dir",
    }
    assert _cache_recomputation(before, after) == {
        "art/radiomaps/town/uav/",
        f"{stem}.{good[:16]}.bin",
        f"{stem}.json",
    }


def _message(result, usage: bool) -> str:
    """The one line that explains the error."""
    if usage:
        assert result.exit_code == 2, result.output
        box = [line.strip("│ ") for line in result.output.splitlines() if line.startswith("│")]
        assert len(box) == 1, result.output
        return box[0]
    assert result.exit_code == 1, result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.output
    assert "error" not in result.stdout, result.output
    return lines[0]


@pytest.mark.parametrize("bad", CASES)
def test_bad_input_is_one_line_and_leaves_nothing(bad: Case, base, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # relative defaults (REPRODUCTION.md, paper_figures/) land here
    shutil.copytree(base, tmp_path / "art", symlinks=True)
    _inputs(tmp_path)
    if bad.copy_scene:
        shutil.copytree(base / "scenes" / "town", tmp_path / "in" / "scene")
    for where, damage in bad.damage:
        damage(tmp_path / where)
    where = {"art": tmp_path / "art", "in": tmp_path / "in", "repo": REPO}
    args = [a.format(**where) for a in bad.args]
    before = _listing(tmp_path)

    result = _run(args)

    assert "Traceback" not in result.output, result.output
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    message = _message(result, bad.usage)
    print(f"\n{' '.join(bad.args)}\n    {message}")
    for fragment in bad.fragments:
        fragment = fragment.format(**where)
        assert fragment in message, message
    after = _listing(tmp_path)
    changed = {k for k in set(before) | set(after) if before.get(k) != after.get(k)}
    assert changed <= _cache_recomputation(before, after), sorted(changed)


def test_a_message_keeps_its_brackets(tmp_path):
    """Rich markup would swallow ``[low, high]`` and ``[dBm]``; the message is printed as
    text."""
    result = _run(
        [
            "radiomap",
            "build",
            "--city",
            "town",
            "--set",
            "episode.uav_z_range_m=[220, 50]",
            "--artifacts",
            str(tmp_path),
        ]
    )
    message = _message(result, usage=False)
    assert "[220" in message and "[low, high]" in message, message


def test_version_is_printed():
    result = _run(["--version"])
    assert result.exit_code == 0 and result.output == f"sparsepilot {__version__}\n"


def test_every_command_has_a_case():
    """Each command of the CLI is tried."""
    commands = set()
    for group in app.registered_groups:
        for command in group.typer_instance.registered_commands:
            commands.add(f"{group.name}-{command.name}")
    commands |= {c.name for c in app.registered_commands}
    root = ("train", "eval", "figures", "report", "quickstart")
    tried = {
        p.id.split("-")[0] if p.id.split("-")[0] in root else "-".join(p.id.split("-")[:2])
        for p in CASES
    }
    assert commands <= tried, sorted(commands - tried)
