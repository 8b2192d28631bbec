"""The wall times of a `dvc repro` read from its timestamped logs
(``benchmarks/full_run_times.py``), across sittings cut short."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from full_run_times import _tasks, stage_seconds  # noqa: E402


def _log(*entries: tuple[str, str]) -> list[str]:
    return [f"2026-12-21T{clock}Z {text}" for clock, text in entries]


def test_a_stage_runs_from_its_start_to_its_lock_update():
    lines = _log(("10:00:00", "driver start"), ("10:00:05", "Running stage 'scene@a':"),
                 ("10:00:20", "Updating lock file 'dvc.lock'"),
                 ("10:00:21", "Stage 'scene@b' didn't change, skipping"),
                 ("10:00:22", "Updating lock file 'dvc.lock'"),
                 ("10:00:30", "Running stage 'train@x':"), ("10:10:30", "step 100"),
                 ("10:12:30", "Updating lock file 'dvc.lock'"))
    assert stage_seconds(lines) == {"scene@a": (15.0, 1), "train@x": (720.0, 1)}


def test_a_stage_cut_short_counts_every_sitting():
    first = _log(("10:00:00", "driver start"), ("10:00:00", "Running stage 'train@x':"),
                 ("10:40:00", "step 12000"))  # the sitting ends here
    second = _log(("12:00:00", "driver start"), ("12:00:10", "Running stage 'train@x':"),
                  ("12:20:10", "Updating lock file 'dvc.lock'"),
                  ("12:20:15", "Running stage 'eval@y':"))  # cut short, never finished
    assert stage_seconds(first + second) == {"train@x": (3600.0, 2)}


def test_a_belief_value_configuration_is_its_trainings_and_its_evaluation(tmp_path):
    import json

    results = tmp_path / "eval" / "belief-value" / "uniform"
    results.mkdir(parents=True)
    (results / "timing.json").write_text(json.dumps(
        {"eval_seconds": 12.0, "trainings": {"sparsepilot": [790.0, 796.0],
                                             "sparsepilot-noinfo": [728.0, 730.0]}}))
    models = tmp_path / "experiments" / "belief-value-uniform" / "models"
    assert sorted(_tasks("belief-value@uniform", [results, models], 1560.0, 2)) == [
        12.0, 728.0, 730.0, 790.0, 796.0]
    assert _tasks("belief-value@uniform", [models], 1560.0, 2) == [1560.0]


def test_a_belief_value_configurations_trainings_are_its_own_models(tmp_path):
    import json
    import os

    models = tmp_path / "experiments" / "belief-value-default" / "models"
    for method, seed, seconds in (("sparsepilot-noinfo", 0, 730.0),
                                  ("sparsepilot-noinfo", 1, 728.0)):
        folder = models / method / f"seed-{seed}"
        folder.mkdir(parents=True)
        (folder / "manifest.json").write_text(json.dumps(
            {"summary": {"seconds": seconds, "steps": 20000}}))
    main = tmp_path / "models" / "sparsepilot" / "seed-0"
    main.mkdir(parents=True)
    (main / "manifest.json").write_text(json.dumps({"summary": {"seconds": 3000.0,
                                                                "steps": 20000}}))
    (models / "sparsepilot").mkdir()
    os.symlink(main, models / "sparsepilot" / "seed-0")  # the main run's: not this stage's
    assert sorted(_tasks("belief-value-models@default", [models], 760.0, 2)) == [728.0, 730.0]
    results = tmp_path / "eval" / "belief-value" / "default"
    results.mkdir(parents=True)
    (results / "timing.json").write_text(json.dumps({"eval_seconds": 14.0}))
    assert _tasks("belief-value@default", [results], 20.0, 2) == [14.0]
