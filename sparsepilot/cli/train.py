"""``sparsepilot train``: SAC for a method in a city, with a progress bar."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from ..agents.sac import METHODS
from ..errors import ConfigError
from .common import (
    ARTIFACTS_OPTION,
    PARAMS_OPTION,
    PROFILE_OPTION,
    SET_OPTION,
    THREADS_OPTION,
    console,
    guarded,
    params_from_options,
    set_torch_threads,
)


def train(method: str = typer.Option("sparsepilot", "--method",
                                     help=f"One of {', '.join(METHODS)}."),
          city: str | None = typer.Option(None, "--city", help="[default: sac.train_city]"),
          steps: int | None = typer.Option(None, "--steps", help="[default: sac.total_steps]"),
          seed: int | None = typer.Option(None, "--seed", help="[default: sac.seed]"),
          params: Path | None = PARAMS_OPTION, profile: str | None = PROFILE_OPTION,
          set_: list[str] = SET_OPTION,
          threads: int = THREADS_OPTION, artifacts: Path = ARTIFACTS_OPTION) -> None:
    """Train a SAC agent (SparsePilot, w/o UCB, or Raw SAC) into artifacts/models/<method>/."""
    def body() -> None:
        from ..agents.train import train_method

        if method not in METHODS:
            raise ConfigError(f"--method {method!r} is not one of {', '.join(METHODS)}.")
        p = params_from_options(params, set_, profile)
        set_torch_threads(threads)
        total = steps or p.sac.total_steps
        with Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                      TextColumn("{task.completed}/{task.total} steps"), TimeElapsedColumn(),
                      TimeRemainingColumn(), console=console) as progress:
            task = progress.add_task(f"training {method}", total=total)
            manifest = train_method(method, city or p.sac.train_city, p, artifacts, steps,
                                    seed, progress=lambda step: progress.update(
                                        task, completed=step))
        s = manifest["summary"]
        console.print(f"trained {method}: {s['steps']} steps in {s['seconds']:.0f} s "
                      f"({s['steps_per_second']:.0f} steps/s), {s['episodes']} episodes, "
                      f"mean return of the last 20: {s['final_mean_reward_last_20']}")
        console.print(f"model: {artifacts / 'models' / method / 'model.zip'}", soft_wrap=True)
    guarded(body)
