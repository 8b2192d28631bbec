"""``sparsepilot train``: SAC for a method in a city, with a progress bar; or a
belief-value configuration's models."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from ..errors import ConfigError
from ..methods import TRAINED
from .common import (
    ARTIFACTS_OPTION,
    JOBS_OPTION,
    PARAMS_OPTION,
    PROFILE_OPTION,
    RAY_ADDRESS_OPTION,
    RAY_OPTION,
    SET_OPTION,
    THREADS_OPTION,
    at_least,
    console,
    executor_from_options,
    guarded,
    params_from_options,
    set_torch_threads,
)


def train(method: str | None = typer.Option(None, "--method", help=f"One of "
                                            f"{', '.join(TRAINED)} [default: sparsepilot]."),
          belief_config: str | None = typer.Option(
              None, "--belief-config", help="Train a belief-value configuration's SparsePilot "
              "and its twin trained without reports (default, or <name> of "
              "pipeline/profiles/belief-value-<name>.yaml), the first belief_value.train_seeds "
              "of sac.seeds, into artifacts/experiments/belief-value-<name>/models/."),
          city: str | None = typer.Option(None, "--city", help="[default: sac.train_city]"),
          steps: int | None = typer.Option(None, "--steps", callback=at_least(1),
                                           help="[default: sac.total_steps]"),
          seed: list[int] = typer.Option([], "--seed", help="Train this seed (repeatable); "
                                         "default: every seed of sac.seeds."),
          params: Path | None = PARAMS_OPTION, profile: str | None = PROFILE_OPTION,
          set_: list[str] = SET_OPTION, jobs: int | None = JOBS_OPTION,
          ray: bool = RAY_OPTION, ray_address: str | None = RAY_ADDRESS_OPTION,
          threads: int = THREADS_OPTION, artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Train a SAC agent (SparsePilot, w/o UCB, or Raw SAC), one model per seed, into
    artifacts/models/<method>/seed-<seed>/; or, with --belief-config, a belief-value
    configuration's models."""
    def body() -> None:
        if belief_config is not None:
            _train_configuration()
        else:
            _train_method(method or "sparsepilot")

    def _train_configuration() -> None:
        from ..artifacts import ArtifactLayout
        from ..studies.belief_configs import check_configuration
        from ..studies.belief_training import train_configuration

        check_configuration(belief_config)
        given = [option for option, value in (("--method", method), ("--city", city),
                                              ("--steps", steps), ("--seed", seed)) if value]
        if given:
            raise ConfigError(f"--belief-config {belief_config} trains its own methods in "
                              f"sac.train_city for sac.total_steps: leave out "
                              f"{', '.join(given)} (or --set those parameters).")
        p = params_from_options(params, set_, profile)
        set_torch_threads(threads)
        result = train_configuration(p, ArtifactLayout(artifacts),
                                     executor_from_options(p, jobs, ray, ray_address),
                                     belief_config)
        for caption, frame in result.tables:
            console.print(f"{caption}:", soft_wrap=True)
            for row in frame.itertuples(index=False):
                console.print("  " + ", ".join(map(str, row)), soft_wrap=True)
        console.print(f"models: {result.directory}", soft_wrap=True)

    def _train_method(method: str) -> None:
        from ..agents.train import train_method, train_models
        from ..artifacts import MODEL_FILE, ArtifactLayout

        if method not in TRAINED:
            raise ConfigError(f"--method {method!r} is not one of {', '.join(TRAINED)}.")
        p = params_from_options(params, set_, profile)
        set_torch_threads(threads)
        seeds = seed or list(p.sac.seeds)
        bad = [s for s in seeds if s < 0]
        if bad:
            raise ConfigError(f"--seed {bad[0]} is invalid: seeds are integers >= 0.")
        executor = executor_from_options(p, jobs, ray, ray_address)
        where = city or p.sac.train_city
        columns = (TextColumn("[bold]{task.description}"), BarColumn(),
                   TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                   TimeRemainingColumn())
        if executor.kind == "serial" or (executor.kind == "processes" and len(seeds) == 1):
            # One training at a time, here: a bar of its steps.
            manifests = []
            for one in seeds:
                with Progress(*columns, console=console) as bar:
                    task = bar.add_task(f"training {method}, seed {one} (steps)",
                                        total=steps or p.sac.total_steps)
                    manifests.append(train_method(
                        method, where, p, artifacts, one, steps,
                        progress=lambda step, task=task: bar.update(task, completed=step)))
        else:
            with Progress(*columns, console=console) as bar:
                task = bar.add_task(f"training {method}, {len(seeds)} seeds on "
                                    f"{executor.kind} (seeds)", total=len(seeds))
                manifests = train_models(
                    method, where, p, artifacts, seeds, steps, executor,
                    progress=lambda done: bar.update(task, completed=done))
        for one, manifest in zip(seeds, manifests):
            s = manifest["summary"]
            console.print(f"trained {method}, seed {one}: {s['steps']} steps in "
                          f"{s['seconds']:.0f} s ({s['steps_per_second']:.0f} steps/s), "
                          f"{s['episodes']} episodes, mean return of the last 20: "
                          f"{s['final_mean_reward_last_20']}")
            console.print(f"model: {ArtifactLayout(artifacts).model(method, one) / MODEL_FILE}",
                          soft_wrap=True)
    guarded(body)
