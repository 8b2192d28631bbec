"""``sparsepilot eval --study NAME`` for the registry's studies and ``sparsepilot train
--belief-config``: the choices come from the registry, a bad configuration is one line
and writes nothing, a study's tables are printed."""

from __future__ import annotations

import numpy as np
import pandas as pd
from typer.testing import CliRunner

from sparsepilot.cli import app
from sparsepilot.studies.belief_configs import configurations
from sparsepilot.studies.registry import STUDIES

runner = CliRunner()
ENV = {"COLUMNS": "400", "NO_COLOR": "1"}


def _run(*args: str):
    return runner.invoke(app, list(args), env=ENV)


def test_the_help_lists_every_study_of_the_registry():
    result = _run("eval", "--help")
    assert result.exit_code == 0
    assert all(name in " ".join(result.output.split()) for name in STUDIES)


def test_a_bad_belief_configuration_is_one_line_and_writes_nothing(tmp_path):
    for command in (("eval", "--study", "belief-value"), ("train",)):
        result = _run(*command, "--belief-config", "nosuch", "--artifacts", str(tmp_path))
        assert result.exit_code == 1, result.output
        [line] = [line for line in result.stderr.splitlines() if line.strip()]
        assert line.startswith("error: no belief-value configuration is named 'nosuch'")
        assert ", ".join(configurations()) in line
        assert not any(tmp_path.iterdir())


def _belief_value_episodes(root) -> None:
    """A belief-value evaluation of the default configuration: 2 seeds x 4 episodes."""
    rng = np.random.default_rng(3)
    rows = [
        {
            "city": "town",
            "method": method,
            "train_seed": seed,
            "seed": 1000 + e,
            "coverage": float(rng.uniform(20, 80)),
        }
        for method in ("static", "sparsepilot-blind", "sparsepilot-noinfo", "sparsepilot")
        for seed in ((-1,) if method == "static" else (0, 1))
        for e in range(4)
    ]
    source = root / "eval" / "belief-value" / "default"
    source.mkdir(parents=True)
    pd.DataFrame(rows).to_parquet(source / "episodes.parquet")


def test_the_belief_value_summary_is_printed_and_written(tmp_path):
    _belief_value_episodes(tmp_path)
    result = _run("eval", "--study", "belief-value-summary", "--artifacts", str(tmp_path))
    assert result.exit_code == 0, result.output
    assert "value of the belief (SparsePilot - trained without reports)" in result.stdout
    assert "2 x 4" in result.stdout
    summary = tmp_path / "eval" / "belief-value-summary"
    assert {p.name for p in summary.iterdir()} == {
        "values.csv",
        "coverage.csv",
        "table.md",
        "manifest.json",
    }


def test_a_table_piped_is_printed_whole(tmp_path):
    """Output that is no terminal (CliRunner's, a pipe's) is not cut to 80 columns: every
    cell is printed in full, and the progress shows no count before it knows the total."""
    _belief_value_episodes(tmp_path)
    result = runner.invoke(
        app,
        ["eval", "--study", "belief-value-summary", "--artifacts", str(tmp_path)],
        env={"NO_COLOR": "1", "COLUMNS": None},
    )
    assert result.exit_code == 0, result.output
    rows = [
        line
        for line in result.stdout.splitlines()
        if "value of the belief (SparsePilot - trained without reports)" in line
    ]
    assert len(rows) == 1, result.stdout  # one line, not wrapped or cut
    assert "within noise" in rows[0] and len(rows[0]) > 80
    assert "…" not in result.stdout
    assert "None" not in result.stdout
