"""The belief-value study across its configurations: every evaluated configuration's
contrasts (:mod:`.belief_contrasts`) in one table, ``eval/belief-value-summary/``
(``values.csv``, ``coverage.csv``, ``table.md`` and a manifest)."""

from __future__ import annotations

import pandas as pd

from ..artifacts import (
    EPISODES_FILE,
    ArtifactLayout,
    atomic_directory,
    eval_command,
    run_first,
    sha256_file,
    write_manifest,
)
from ..config import Params
from ..evaluation.tables import markdown
from ..executor import Executor
from .belief_configs import DEFAULT, configurations
from .belief_contrasts import METHODS, contrasts
from .result import StudyRequest, StudyResult

__all__ = ["run"]

_CAPTION = (
    "The value of the belief per configuration: SparsePilot's coverage minus each "
    "no-information twin's, paired by training seed and episode"
)


def run(
    params: Params, layout: ArtifactLayout, executor: Executor, request: StudyRequest
) -> StudyResult:
    """Summarise every configuration evaluated (``eval/belief-value/<config>/``); it
    reads no parameter and runs no task.

    Raises
    ------
    ArtifactError
        If no configuration has been evaluated (naming the command that evaluates one).
    """
    rows, coverage, inputs = [], [], {}
    for config in configurations():
        source = layout.eval("belief-value") / config / EPISODES_FILE
        if not source.is_file():
            continue
        frame = pd.read_parquet(source)
        means = frame.groupby("method")["coverage"].mean()
        coverage.append({"config": config, **{m: means.get(m) for m in METHODS}})
        found = contrasts(frame)
        rows += [{"config": config, **c.row(), "text": str(c.interval)} for c in found]
        inputs[config] = sha256_file(source)
    if not rows:
        raise run_first(
            f"no belief-value configuration is evaluated in {layout.eval('belief-value')}",
            eval_command("belief-value", belief_config=DEFAULT),
        )
    values = pd.DataFrame(rows)
    table = pd.DataFrame(
        {
            "configuration": values["config"],
            "contrast": values["contrast"],
            "mean [95 % CI], pp": values["text"],
            "seeds x episodes": [f"{r.seeds} x {r.episodes}" for r in values.itertuples()],
            "verdict": values["verdict"],
        }
    )
    out = layout.eval("belief-value-summary")
    with atomic_directory(out) as tmp:
        values.drop(columns="text").to_csv(tmp / "values.csv", index=False)
        pd.DataFrame(coverage).to_csv(tmp / "coverage.csv", index=False)
        (tmp / "table.md").write_text(markdown(table, _CAPTION), encoding="utf-8")
        write_manifest(
            tmp,
            stage="belief-value-summary",
            inputs={"episodes": inputs},
            params={},
            summary={"configurations": list(inputs)},
        )
    return StudyResult("belief-value-summary", out, ((_CAPTION, table),))
