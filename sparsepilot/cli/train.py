"""``sparsepilot train``: SAC for a method in a city, with a progress bar; or a
belief-value configuration's models."""

from __future__ import annotations

from enum import StrEnum
from typing import TYPE_CHECKING, Annotated

import typer
from rich.progress import TaskID

from ..errors import ConfigError
from ..methods import TRAINED
from .common import (
    ARTIFACTS,
    ArtifactsOption,
    Context,
    JobsOption,
    ParamsOption,
    ProfileOption,
    RayAddressOption,
    RayOption,
    SetOption,
    ThreadsOption,
    at_least,
    choice_option,
    console,
    guarded,
    make_context,
    progress_bar,
)

if TYPE_CHECKING:
    from ..agents.train import TrainingProgress

# The methods that train a model of their own (members known at run time only, hence
# mypy's ignore).
TrainedMethod = StrEnum("TrainedMethod", [(n, n) for n in TRAINED])  # type: ignore[misc]


def train(
    method: Annotated[
        TrainedMethod | None,
        choice_option(
            "--method", enum=TrainedMethod, help="The method to train.", show_default="sparsepilot"
        ),
    ] = None,
    belief_config: Annotated[
        str | None,
        typer.Option(
            "--belief-config",
            help="Train a belief-value configuration's SparsePilot and "
            "its twin trained without reports (default, or <name> of "
            "pipeline/profiles/belief-value-<name>.yaml), the first "
            "belief_value.train_seeds of sac.seeds, into "
            "artifacts/experiments/belief-value-<name>/models/.",
        ),
    ] = None,
    experiment: Annotated[
        str | None,
        typer.Option(
            "--experiment",
            help="Train an experiment's methods (experiment.trained, for "
            "each seed of experiment.seeds) of "
            "pipeline/profiles/experiment-<name>.yaml (or default), into "
            "artifacts/experiments/experiment-<name>/models/.",
        ),
    ] = None,
    city: Annotated[
        str | None, typer.Option("--city", help="The training city.", show_default="sac.train_city")
    ] = None,
    steps: Annotated[
        int | None,
        typer.Option(
            "--steps",
            callback=at_least(1),
            help="Environment steps per training seed.",
            show_default="sac.total_steps",
        ),
    ] = None,
    train_seed: Annotated[
        list[int] | None,
        typer.Option(
            "--train-seed",
            help="A training seed, SAC's and its environment's (repeatable).",
            show_default="every seed of sac.seeds",
        ),
    ] = None,
    params: ParamsOption = None,
    profile: ProfileOption = None,
    set_: SetOption = None,
    jobs: JobsOption = None,
    ray: RayOption = False,
    ray_address: RayAddressOption = None,
    threads: ThreadsOption = 1,
    artifacts: ArtifactsOption = ARTIFACTS,
) -> None:
    """Train a SAC agent (SparsePilot, w/o UCB, or Raw SAC), one model per training seed,
    into artifacts/models/<method>/seed-<seed>/; or, with --belief-config, a belief-value
    configuration's models; or, with --experiment, an experiment's."""

    def body() -> None:
        if belief_config is not None and experiment is not None:
            raise ConfigError("give either --belief-config or --experiment, not both.")
        if belief_config is not None:
            _train_configuration(belief_config, "--belief-config")
        elif experiment is not None:
            _train_configuration(experiment, "--experiment")
        else:
            _train_method(method.value if method is not None else "sparsepilot")

    def context() -> Context:
        return make_context(
            params,
            profile,
            set_,
            artifacts,
            jobs=jobs,
            ray=ray,
            ray_address=ray_address,
            threads=threads,
        )

    def _train_configuration(config: str, option: str) -> None:
        from ..studies.belief_configs import check_configuration
        from ..studies.belief_training import train_configuration
        from ..studies.experiment_configs import EXPERIMENTS
        from ..studies.experiment_training import train_experiment

        if option == "--experiment":
            EXPERIMENTS.check(config)
        else:
            check_configuration(config)
        given = [
            option
            for option, value in (
                ("--method", method),
                ("--city", city),
                ("--steps", steps),
                ("--train-seed", train_seed),
            )
            if value
        ]
        if given:
            raise ConfigError(
                f"{option} {config} trains its own methods in "
                f"sac.train_city for sac.total_steps: leave out "
                f"{', '.join(given)} (or --set those parameters)."
            )
        ctx = context()
        train = train_experiment if option == "--experiment" else train_configuration
        result = train(ctx.params, ctx.layout, ctx.executor, config)
        for caption, frame in result.tables:
            console.print(f"{caption}:", soft_wrap=True)
            for row in frame.itertuples(index=False):
                console.print("  " + ", ".join(map(str, row)), soft_wrap=True)
        console.print(f"models: {result.directory}", soft_wrap=True)

    def _train_method(name: str) -> None:
        from ..agents.train import train_seeds

        bad = [s for s in train_seed or () if s < 0]
        if bad:
            raise ConfigError(f"--train-seed {bad[0]} is invalid: seeds are integers >= 0.")
        ctx = context()
        seeds = list(train_seed or ctx.params.sac.seeds)
        with progress_bar() as bar:
            tasks: dict[str, TaskID] = {}

            def show(at: TrainingProgress) -> None:
                if at.label not in tasks:
                    tasks[at.label] = bar.add_task(at.label, total=at.total, unit=at.unit)
                bar.update(tasks[at.label], completed=at.done)

            trained = train_seeds(
                name,
                city or ctx.params.sac.train_city,
                ctx.params,
                ctx.artifacts,
                seeds,
                steps,
                ctx.executor,
                progress=show,
            )
        for model in trained:
            rate = (
                f"{model.steps_per_second:.0f} steps/s"
                if model.steps_per_second
                else "resumed with nothing left to train"
            )
            mean = (
                f"{model.mean_return_last_20:.3f}"
                if model.mean_return_last_20 is not None
                else "no episode"
            )
            console.print(
                f"trained {model.method}, seed {model.seed}: {model.steps} steps in "
                f"{model.seconds:.0f} s ({rate}), {model.episodes} episodes, mean "
                f"return of the last 20: {mean}",
                soft_wrap=True,
            )
            console.print(f"model: {model.model}", soft_wrap=True)

    guarded(body)
