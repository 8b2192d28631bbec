"""The belief-value study's trainings (issue 15, section 3), one configuration at a time:
SparsePilot and its no-information twin, ``sparsepilot-noinfo``, for two seeds.

A configuration is a profile over ``pipeline/params.yaml``
(``pipeline/profiles/belief-value-<name>.yaml``, also usable alone as ``--profile
belief-value-<name>``; ``default`` has no overrides), applied here over ``--profile``.
The models go to ``<artifacts>/experiments/belief-value-<name>/models`` (the executor of
``params.yaml``); a model already trained on the same inputs, there or in the main
``artifacts/models``, is reused rather than trained again. Each model's manifest holds its
training's seconds. ``benchmarks/belief_value.py`` evaluates them: a separate DVC stage,
so that a change to the evaluation reruns no training.

    python benchmarks/belief_value_models.py --config one-hotspot [--seeds 0 1]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
from pathlib import Path

import yaml

from sparsepilot.agents.train import MODEL_SECTIONS, train_models
from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.config import Params, load_params
from sparsepilot.executor import executor_from

PROFILES = Path(__file__).resolve().parents[1] / "pipeline" / "profiles"
PREFIX = "belief-value-"
TRAINED = ("sparsepilot", "sparsepilot-noinfo")


def configurations() -> list[str]:
    """``default`` and every ``belief-value-<name>`` profile."""
    return ["default"] + sorted(p.stem[len(PREFIX):] for p in PROFILES.glob(f"{PREFIX}*.yaml"))


def params_of(config: str, profile: str | None, seeds: list[int] | None) -> Params:
    """The profile's parameters with the configuration's overrides over them; ``seeds``
    (default: the first two of ``sac.seeds``)."""
    params = load_params(profile=profile)
    if config != "default":
        changes = yaml.safe_load((PROFILES / f"{PREFIX}{config}.yaml").read_text()) or {}
        for section, values in changes.items():
            params = params.replace(section, **values)
    return params.replace("sac", seeds=tuple(seeds or params.sac.seeds[:2]))


def layout_of(main: ArtifactLayout, config: str) -> ArtifactLayout:
    """The configuration's artifacts: its own models and tables, the main scenes, BS maps
    and UAV-map memo (content-addressed, so shared safely)."""
    layout = main.experiments(f"{PREFIX}{config}")
    layout.root.mkdir(parents=True, exist_ok=True)
    for name in ("scenes", "radiomaps", "uav-maps"):
        link = layout.root / name
        if not link.exists():
            os.symlink(os.path.relpath(main.root / name, layout.root), link)
    return layout


def executor_of(params: Params):
    e = params.executor
    return executor_from(e.kind, e.jobs, e.address or None, e.max_retries)


def _same_inputs(manifest_path: Path, params: Params, city: str, steps: int) -> bool:
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    # As the manifest holds them: JSON (tuples read back as lists).
    wanted = json.loads(json.dumps({k: dataclasses.asdict(getattr(params, k))
                                    for k in MODEL_SECTIONS}))
    for section in (manifest.get("params", {}), wanted):
        section.get("sac", {}).pop("seeds", None)  # one model is one seed
        section.get("sac", {}).pop("checkpoint_every", None)  # changes no result
    return (manifest.get("params") == wanted and manifest.get("inputs", {}).get("city") == city
            and manifest.get("summary", {}).get("steps") == steps)


def train(config: str, profile: str | None, seeds: list[int] | None,
          main: ArtifactLayout) -> dict[str, list[float]]:
    """Train what the configuration lacks; link models the main artifacts already hold for
    these inputs. The seconds each training took, per method."""
    params = params_of(config, profile, seeds)
    layout = layout_of(main, config)
    city = params.sac.train_city
    executor = executor_of(params)
    steps = params.sac.total_steps
    seconds: dict[str, list[float]] = {}
    for method in TRAINED:
        todo = []
        for seed in params.sac.seeds:
            here = layout.model(method, seed)
            if _same_inputs(here / "manifest.json", params, city, steps):
                continue
            there = main.model(method, seed)
            if _same_inputs(there / "manifest.json", params, city, steps):
                here.parent.mkdir(parents=True, exist_ok=True)
                if here.is_symlink():
                    here.unlink()
                os.symlink(os.path.relpath(there, here.parent), here)
                continue
            todo.append(seed)
        if todo:
            print(f"training {method}, seeds {todo}, {steps} steps ({executor.kind})",
                  flush=True)
            manifests = train_models(method, city, params, layout.root, todo, steps, executor)
            seconds[method] = [m["summary"]["seconds"] for m in manifests]
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--artifacts", type=Path, default=Path("artifacts"))
    parser.add_argument("--config", choices=configurations(), required=True)
    parser.add_argument("--profile", default=None, help="quick, full or a YAML path")
    parser.add_argument("--seeds", type=int, nargs="+", default=None,
                        help="training seeds (default: the first two of sac.seeds)")
    args = parser.parse_args()
    seconds = train(args.config, args.profile, args.seeds, ArtifactLayout(args.artifacts))
    done = ", ".join(f"{m} {[round(s / 60, 1) for s in t]} min" for m, t in seconds.items())
    print(f"{args.config}: {done or 'every model was already trained'}")


if __name__ == "__main__":
    main()
