"""The wall times of a `dvc repro` read from its timestamped logs, across parts of the run
cut short (``benchmarks/full_run_times.py``, a script no stage runs: run as one)."""

import json
import subprocess
import sys
from pathlib import Path

import yaml

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "full_run_times.py"


def _log(*entries: tuple[str, str]) -> list[str]:
    return [f"2026-12-21T{clock}Z {text}" for clock, text in entries]


def _times(
    tmp_path: Path, *parts: list[str], outs: dict[str, list[str]] | None = None, workers: int = 2
) -> dict[str, tuple[float, int, list[float]]]:
    """Each stage's (seconds, parts, tasks) as the script reads ``parts`` (one log each)
    and a lock file beside ``tmp_path``'s outputs."""
    logs = []
    for i, lines in enumerate(parts):
        logs.append(tmp_path / f"{i}.log")
        logs[-1].write_text("\n".join(lines) + "\n")
    lock = tmp_path / "dvc.lock"
    lock.write_text(
        yaml.safe_dump(
            {
                "stages": {
                    stage: {"outs": [{"path": p} for p in paths]}
                    for stage, paths in (outs or {}).items()
                }
            }
        )
    )
    done = subprocess.run(
        [
            sys.executable,
            str(SCRIPT),
            *map(str, logs),
            "--lock",
            str(lock),
            "--workers",
            str(workers),
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    return {
        stage: (v["seconds"], v["parts"], v["tasks"])
        for stage, v in json.loads(done.stdout).items()
    }


def test_a_stage_runs_from_its_start_to_its_lock_update(tmp_path):
    lines = _log(
        ("10:00:00", "driver start"),
        ("10:00:05", "Running stage 'scene@a':"),
        ("10:00:20", "Updating lock file 'dvc.lock'"),
        ("10:00:21", "Stage 'scene@b' didn't change, skipping"),
        ("10:00:22", "Updating lock file 'dvc.lock'"),
        ("10:00:30", "Running stage 'train@x':"),
        ("10:10:30", "step 100"),
        ("10:12:30", "Updating lock file 'dvc.lock'"),
    )
    assert {s: t[:2] for s, t in _times(tmp_path, lines).items()} == {
        "scene@a": (15.0, 1),
        "train@x": (720.0, 1),
    }


def test_a_stage_cut_short_counts_every_part(tmp_path):
    first = _log(
        ("10:00:00", "driver start"),
        ("10:00:00", "Running stage 'train@x':"),
        ("10:40:00", "step 12000"),
    )  # this part of the run ends here
    second = _log(
        ("12:00:00", "driver start"),
        ("12:00:10", "Running stage 'train@x':"),
        ("12:20:10", "Updating lock file 'dvc.lock'"),
        ("12:20:15", "Running stage 'eval@y':"),
    )  # cut short, never finished
    assert {s: t[:2] for s, t in _times(tmp_path, first + second).items()} == {
        "train@x": (3600.0, 2)
    }


def test_a_stage_run_again_counts_its_last_run(tmp_path):
    first = _log(
        ("10:00:00", "driver start"),
        ("10:00:00", "Running stage 'theory':"),
        ("10:00:30", "Updating lock file 'dvc.lock'"),
    )
    second = _log(
        ("12:00:00", "driver start"),
        ("12:00:10", "Running stage 'theory':"),
        ("12:00:25", "Updating lock file 'dvc.lock'"),
    )
    assert {s: t[:2] for s, t in _times(tmp_path, first + second).items()} == {"theory": (15.0, 1)}


def test_a_part_killed_mid_stage_ends_where_ended_says(tmp_path):
    cut = tmp_path / "1.log"
    cut.write_text(
        "\n".join(_log(("10:00:00", "driver start"), ("10:00:00", "Running stage 'eval@y':")))
        + "\n"
    )
    rest = tmp_path / "2.log"
    rest.write_text(
        "\n".join(
            _log(
                ("12:00:00", "driver start"),
                ("12:00:00", "Running stage 'eval@y':"),
                ("12:10:00", "Updating lock file 'dvc.lock'"),
            )
        )
        + "\n"
    )
    lock = tmp_path / "dvc.lock"
    lock.write_text(yaml.safe_dump({"stages": {"eval@y": {"outs": []}}}))

    def wall(*extra: str) -> str:
        out = subprocess.run(
            [sys.executable, str(SCRIPT), str(cut), str(rest), "--lock", str(lock), *extra],
            capture_output=True,
            text=True,
            check=True,
        )
        return next(line for line in out.stdout.splitlines() if line.startswith("eval@y")).split()[
            3
        ]

    assert wall() == "10.0"  # the first part's end unknown: nothing counted for it
    assert wall("--ended", f"{cut}=2026-12-21T10:50:00Z") == "60.0"
    bad = subprocess.run(
        [sys.executable, str(SCRIPT), str(cut), "--lock", str(lock), "--ended", f"{cut}=yesterday"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode != 0 and "'yesterday' is not a UTC time" in bad.stderr


def test_a_belief_value_configurations_trainings_are_its_own_models(tmp_path):
    import os

    models = tmp_path / "experiments" / "belief-value-default" / "models"
    for method, seed, seconds in (
        ("sparsepilot-noinfo", 0, 730.0),
        ("sparsepilot-noinfo", 1, 728.0),
    ):
        folder = models / method / f"seed-{seed}"
        folder.mkdir(parents=True)
        (folder / "manifest.json").write_text(
            json.dumps({"summary": {"seconds": seconds, "steps": 20000}})
        )
    main = tmp_path / "models" / "sparsepilot" / "seed-0"
    main.mkdir(parents=True)
    (main / "manifest.json").write_text(
        json.dumps({"summary": {"seconds": 3000.0, "steps": 20000}})
    )
    (models / "sparsepilot").mkdir()
    os.symlink(main, models / "sparsepilot" / "seed-0")  # the main run's: not this stage's
    results = tmp_path / "eval" / "belief-value" / "default"
    results.mkdir(parents=True)
    log = _log(
        ("10:00:00", "driver start"),
        ("10:00:00", "Running stage 'belief-value-models@default':"),
        ("10:12:40", "Updating lock file 'dvc.lock'"),
        ("10:12:40", "Running stage 'belief-value@default':"),
        ("10:13:00", "Updating lock file 'dvc.lock'"),
    )
    times = _times(
        tmp_path,
        log,
        outs={
            "belief-value-models@default": ["experiments/belief-value-default/models"],
            "belief-value@default": ["eval/belief-value/default"],
        },
    )
    assert times["belief-value-models@default"][0] == 760.0
    assert sorted(times["belief-value-models@default"][2]) == [728.0, 730.0]
    assert times["belief-value@default"][2] == [20.0]  # one evaluation


def test_trainings_recorded_by_dvc_commit_are_timed_from_their_manifests(tmp_path):
    models = tmp_path / "artifacts" / "experiments" / "belief-value-uniform" / "models"
    for method, seed, seconds in (
        ("sparsepilot", 0, 800.0),
        ("sparsepilot", 1, 790.0),
        ("sparsepilot-noinfo", 0, 730.0),
        ("sparsepilot-noinfo", 1, 700.0),
    ):
        (models / method / f"seed-{seed}").mkdir(parents=True)
        (models / method / f"seed-{seed}" / "manifest.json").write_text(
            json.dumps({"summary": {"seconds": seconds, "steps": 20000}})
        )
    lock = tmp_path / "dvc.lock"
    lock.write_text(
        yaml.safe_dump(
            {
                "schema": "2.0",
                "stages": {
                    "belief-value-models@uniform": {
                        "outs": [{"path": "artifacts/experiments/belief-value-uniform/models"}]
                    },
                    "belief-value@uniform": {
                        "outs": [{"path": "artifacts/eval/belief-value/uniform"}]
                    },
                },
            }
        )
    )
    log = tmp_path / "run.log"
    log.write_text(
        "\n".join(
            _log(
                ("10:00:00", "driver start"),
                ("10:00:05", "Running stage 'belief-value@uniform':"),
                ("10:00:25", "Updating lock file 'dvc.lock'"),
            )
        )
        + "\n"
    )
    out = subprocess.run(
        [sys.executable, str(SCRIPT), str(log), "--lock", str(lock)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    row = next(line for line in out.splitlines() if line.startswith("belief-value-models@"))
    # Two workers: 800 + 700 and 790 + 730 s, the longer 1520 s = 25.3 min.
    assert "(manifests)" in row and row.split()[2] == "25.3", row
    assert "total (2 stages)" in out


def test_the_perfect_information_study_is_a_task_per_city(tmp_path):
    out = tmp_path / "eval" / "perfect-information"
    out.mkdir(parents=True)
    manifest = out / "manifest.json"

    def tasks(seconds: int) -> list[float]:
        log = _log(
            ("10:00:00", "driver start"),
            ("10:00:00", "Running stage 'perfect-information':"),
            (f"10:{seconds // 60:02d}:{seconds % 60:02d}", "Updating lock file 'dvc.lock'"),
        )
        return _times(tmp_path, log, outs={"perfect-information": ["eval/perfect-information"]})[
            "perfect-information"
        ][2]

    manifest.write_text(
        json.dumps(
            {"summary": {"seconds": 700.0, "city_seconds": {"raleigh": 400.0, "boston": 290.0}}}
        )
    )
    assert tasks(710) == [400.0, 290.0]
    # The logs timed an earlier run (in one process) than the one whose output is here.
    assert tasks(1416) == [1416.0]
    manifest.write_text(json.dumps({"summary": {"seconds": 1416.0}}))
    assert tasks(1416) == [1416.0]  # one process
