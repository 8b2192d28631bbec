"""The executors: same results in task order, shared inputs, retries of dead workers,
one error naming a task that cannot finish."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from faults import KillOnce, kill_self
from required import skip_or_fail

from sparsepilot.errors import ConfigError, TaskFailedError
from sparsepilot.executor import (
    ProcessExecutor,
    RayExecutor,
    SerialExecutor,
    executor_from,
)


def square_plus(task: int, shared: dict) -> dict:
    """A pure task: its value from the task and the shared inputs only."""
    rng = np.random.default_rng(task)
    return {
        "task": task,
        "value": task * task + shared["offset"],
        "draw": float(rng.random()),
        "pid": os.getpid(),
    }


def slow_square(task: int, shared: dict) -> dict:
    time.sleep(0.5)
    return square_plus(task, shared)


def sleeps_after_writing_its_pid(task: str, shared: dict) -> None:
    Path(task).write_text(str(os.getpid()))
    time.sleep(120)


def fails_on_three(task: int, shared: dict) -> int:
    if task == 3:
        raise ConfigError("task 3 is a bad input")
    return task


SHARED = {"offset": 7, "big": np.arange(100_000)}
TASKS = list(range(6))
NAMES = [f"t{i}" for i in TASKS]


def _values(results):
    return [(r["task"], r["value"], r["draw"]) for r in results]


@pytest.fixture(scope="module")
def ray_cluster():
    try:
        import ray
    except ImportError:
        skip_or_fail("ray is not installed (pip install 'sparsepilot[ray]')")
    # The tasks are this module's functions: Ray's workers import it from here.
    here = os.path.dirname(__file__)
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        configure_logging=False,
        runtime_env={"env_vars": {"PYTHONPATH": here}},
    )
    yield ray
    ray.shutdown()


def _engines(ray_cluster=None):
    engines = [SerialExecutor(), ProcessExecutor(2)]
    if ray_cluster is not None:
        engines.append(RayExecutor())
    return engines


def test_every_engine_gives_the_serial_results_in_order(ray_cluster):
    serial = SerialExecutor().map(square_plus, TASKS, names=NAMES, shared=SHARED)
    assert [r["value"] for r in serial] == [t * t + 7 for t in TASKS]
    for engine in _engines(ray_cluster)[1:]:
        done: list[int] = []
        results = engine.map(square_plus, TASKS, names=NAMES, shared=SHARED, progress=done.append)
        assert _values(results) == _values(serial), engine.kind
        assert done == list(range(1, len(TASKS) + 1))


def test_process_workers_are_other_processes():
    results = ProcessExecutor(2).map(slow_square, TASKS, names=NAMES, shared=SHARED)
    pids = {r["pid"] for r in results}
    assert os.getpid() not in pids and len(pids) == 2


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state not in ("Z", "X")


def test_workers_end_when_their_driver_is_killed(tmp_path):
    """A driver killed outright leaves no worker computing for nobody."""
    if not Path("/proc").is_dir():
        skip_or_fail("this test reads process states from /proc")
    pid_file = tmp_path / "worker.pid"
    driver = subprocess.Popen(
        [
            sys.executable,
            "-c",
            (
                "import sys; sys.path.insert(0, sys.argv[1]);"
                "from sparsepilot.executor import ProcessExecutor;"
                "from test_executor import sleeps_after_writing_its_pid as task;"
                "ProcessExecutor(1).map(task, [sys.argv[2]], names=['sleeper'])"
            ),
            str(Path(__file__).parent),
            str(pid_file),
        ]
    )
    worker = None
    try:
        for _ in range(600):
            if pid_file.exists() and pid_file.read_text():
                worker = int(pid_file.read_text())
                break
            assert driver.poll() is None, "the driver ended before its task started"
            time.sleep(0.1)
        assert worker is not None, "the task never started"
        driver.kill()
        driver.wait()
        for _ in range(300):
            if not _running(worker):
                break
            time.sleep(0.1)
        assert not _running(worker), f"worker {worker} outlived its killed driver"
    finally:
        driver.kill()
        if worker is not None and _running(worker):
            os.kill(worker, signal.SIGKILL)


def test_a_killed_process_worker_is_retried_with_the_same_result(tmp_path):
    serial = SerialExecutor().map(slow_square, TASKS, names=NAMES, shared=SHARED)
    fault = KillOnce("t2", tmp_path / "killed", after_s=0.1)
    results = ProcessExecutor(2, fault=fault).map(slow_square, TASKS, names=NAMES, shared=SHARED)
    assert (tmp_path / "killed").exists()  # the worker did die once
    assert _values(results) == _values(serial)


def test_a_killed_ray_worker_is_retried_with_the_same_result(ray_cluster, tmp_path):
    serial = SerialExecutor().map(slow_square, TASKS, names=NAMES, shared=SHARED)
    fault = KillOnce("t4", tmp_path / "killed", after_s=0.1)
    results = RayExecutor(fault=fault).map(slow_square, TASKS, names=NAMES, shared=SHARED)
    assert (tmp_path / "killed").exists()
    assert _values(results) == _values(serial)


@pytest.mark.parametrize("engine", ["processes", "ray"])
def test_a_task_whose_retries_run_out_fails_naming_it(engine, request):
    if engine == "ray":
        request.getfixturevalue("ray_cluster")
        executor = RayExecutor(max_retries=1, fault=_AlwaysKill("t1"))
    else:
        executor = ProcessExecutor(2, max_retries=1, fault=_AlwaysKill("t1"))
    with pytest.raises(TaskFailedError, match=r"task 't1' failed: its .*died [23] times"):
        executor.map(square_plus, TASKS, names=NAMES, shared=SHARED)


class _AlwaysKill(KillOnce):
    """Every attempt of the task dies when it returns (retries cannot save it)."""

    def __init__(self, task: str) -> None:
        super().__init__(task, marker=None)  # type: ignore[arg-type]

    def arm(self, name):
        return kill_self if name == self.task else (lambda: None)


@pytest.mark.parametrize("engine", ["serial", "processes", "ray"])
def test_a_task_that_raises_fails_the_map_with_its_error(engine, request):
    if engine == "ray":
        request.getfixturevalue("ray_cluster")
    executor = {
        "serial": SerialExecutor,
        "processes": lambda: ProcessExecutor(2),
        "ray": RayExecutor,
    }[engine]()
    with pytest.raises(ConfigError, match="task 3 is a bad input"):
        executor.map(fails_on_three, TASKS, names=NAMES)


def test_names_must_be_one_per_task_and_unique():
    with pytest.raises(ValueError, match="unique name"):
        SerialExecutor().map(square_plus, [1, 2], names=["a", "a"], shared=SHARED)


def test_executor_from_names_and_bad_kinds():
    assert executor_from().describe() == {"kind": "serial", "workers": 1}
    assert executor_from("processes", jobs=3).describe() == {"kind": "processes", "workers": 3}
    with pytest.raises(ConfigError, match="'cluster' is not one of serial, processes, ray"):
        executor_from("cluster")
    with pytest.raises(ConfigError, match="--jobs 0 is invalid"):
        executor_from("processes", jobs=0)


# --- a stage on every engine ------------------------------------------------------------

STAGE_METHODS = ["static", "random", "greedy"]
TABLES = ("episodes.parquet", "summary.csv", "paired.csv")


def _study_run(root, small, executor, tmp_path, name):
    """The cross-city study on the town into a copy of the artifacts whose UAV-map memo
    starts empty; its tables' bytes and the memo's entries."""
    import shutil

    from sparsepilot.evaluation.stage import evaluate_study
    from sparsepilot.evaluation.studies import studies_from_params

    copy = tmp_path / name
    shutil.copytree(root / "scenes", copy / "scenes")
    shutil.copytree(root / "radiomaps", copy / "radiomaps")
    study = studies_from_params(small)["cross-city"]
    result = evaluate_study(
        study,
        small,
        copy,
        cities=["town"],
        methods=STAGE_METHODS,
        episodes=2,
        seed=70,
        executor=executor,
    )
    tables = {f: (result.directory / f).read_bytes() for f in TABLES}
    memo = copy / "uav-maps" / "town"
    # An entry: its data file's bytes and its record but the time it took to compute. A
    # worker killed mid-write leaves its hidden temporary file, which no reader opens.
    files = sorted(memo.iterdir())
    assert all(".tmp-" in p.name for p in files if p.name.startswith("."))
    entries = {
        p.name: (
            p.read_bytes()
            if p.suffix == ".bin"
            else {k: v for k, v in json.loads(p.read_text()).items() if k != "metadata"}
            | {
                "metadata": {
                    k: v for k, v in json.loads(p.read_text())["metadata"].items() if k != "seconds"
                }
            }
        )
        for p in files
        if not p.name.startswith(".")
    }
    manifest = json.loads((result.directory / "manifest.json").read_text())
    return tables, entries, manifest


def test_a_study_gives_identical_tables_and_cache_on_every_engine(
    town_artifacts, small, tmp_path, ray_cluster
):
    serial, memo, manifest = _study_run(town_artifacts, small, SerialExecutor(), tmp_path, "serial")
    assert manifest["summary"]["executor"] == {"kind": "serial", "workers": 1}
    assert memo  # the episodes did compute UAV maps
    for name, engine in (("processes", ProcessExecutor(2)), ("ray", RayExecutor())):
        tables, entries, manifest = _study_run(town_artifacts, small, engine, tmp_path, name)
        assert manifest["summary"]["executor"]["kind"] == name
        for f in TABLES:
            assert tables[f] == serial[f], (name, f)
        assert entries == memo, name


@pytest.mark.parametrize("engine", ["processes", "ray"])
def test_a_killed_shard_is_rerun_and_the_tables_are_unchanged(
    town_artifacts, small, tmp_path, engine, request
):
    serial, _, _ = _study_run(town_artifacts, small, SerialExecutor(), tmp_path, "serial")
    fault = KillOnce("cross-city town random default", tmp_path / "killed", after_s=0.5)
    if engine == "ray":
        request.getfixturevalue("ray_cluster")
        executor = RayExecutor(fault=fault)
    else:
        executor = ProcessExecutor(2, fault=fault)
    tables, _, _ = _study_run(town_artifacts, small, executor, tmp_path, engine)
    assert (tmp_path / "killed").exists()
    assert tables == serial


def test_a_stage_whose_retries_run_out_writes_nothing(town_artifacts, small, tmp_path):
    import shutil

    from sparsepilot.evaluation.stage import evaluate_study
    from sparsepilot.evaluation.studies import studies_from_params

    copy = tmp_path / "art"
    shutil.copytree(town_artifacts / "scenes", copy / "scenes")
    shutil.copytree(town_artifacts / "radiomaps", copy / "radiomaps")
    study = studies_from_params(small)["cross-city"]
    executor = ProcessExecutor(
        2, max_retries=1, fault=_AlwaysKill("cross-city town greedy default")
    )
    with pytest.raises(TaskFailedError, match="'cross-city town greedy default' failed"):
        evaluate_study(
            study,
            small,
            copy,
            cities=["town"],
            methods=STAGE_METHODS,
            episodes=2,
            seed=70,
            executor=executor,
        )
    assert not (copy / "eval").exists() and not (copy / "logs").exists()


# --- training on the executor -----------------------------------------------------------

TRAIN_STEPS = 200  # SB3 learns from step 101 (learning_starts = 100)


def _parameters(model_dir):
    from stable_baselines3 import SAC

    return SAC.load(model_dir / "model.zip", device="cpu").policy.state_dict()


def _trained(root, method, seed):
    from sparsepilot.artifacts import ArtifactLayout

    d = ArtifactLayout(root).model(method, seed)
    return _parameters(d), (d / "episodes.csv").read_bytes(), (d / "updates.csv").read_bytes()


def _same_training(a, b):
    import torch

    assert a[0].keys() == b[0].keys()
    assert all(torch.equal(a[0][k], b[0][k]) for k in a[0])
    assert a[1:] == b[1:]


@pytest.fixture(scope="module")
def tiny(small):
    return small.replace("sac", net_arch=(32, 32), batch_size=32, checkpoint_every=40)


def _train_copy(town_artifacts, tiny, tmp_path, name, executor, seeds=(0, 1)):
    import shutil

    from sparsepilot.agents.train import train_models

    copy = tmp_path / name
    shutil.copytree(town_artifacts / "scenes", copy / "scenes")
    shutil.copytree(town_artifacts / "radiomaps", copy / "radiomaps")
    if (town_artifacts / "uav-maps").exists():  # maps read, not computed: see train_sac
        shutil.copytree(town_artifacts / "uav-maps", copy / "uav-maps")
    train_models("sparsepilot", "town", tiny, copy, list(seeds), TRAIN_STEPS, executor)
    return copy


def test_trainings_on_processes_and_a_killed_one_resumed_match_serial(
    town_artifacts, tiny, tmp_path
):
    # Warm the shared UAV-map memo first, so that every run below reads the same maps.
    _train_copy(town_artifacts, tiny, tmp_path, "warm", SerialExecutor())
    import shutil

    shutil.copytree(tmp_path / "warm" / "uav-maps", town_artifacts / "uav-maps", dirs_exist_ok=True)
    serial = _train_copy(town_artifacts, tiny, tmp_path, "serial", SerialExecutor())
    pool = _train_copy(town_artifacts, tiny, tmp_path, "pool", ProcessExecutor(2))
    fault = KillOnce("train sparsepilot seed 1", tmp_path / "killed", after_s=2.0)
    killed = _train_copy(town_artifacts, tiny, tmp_path, "killed", ProcessExecutor(2, fault=fault))
    assert (tmp_path / "killed").exists()
    for seed in (0, 1):
        _same_training(_trained(pool, "sparsepilot", seed), _trained(serial, "sparsepilot", seed))
        _same_training(_trained(killed, "sparsepilot", seed), _trained(serial, "sparsepilot", seed))
    assert not (killed / "checkpoints" / "sparsepilot" / "seed-1").exists()  # superseded


def test_a_uav_lattice_gives_the_same_cache_on_every_engine(town, small, tmp_path, ray_cluster):
    from sparsepilot.propagation.lattice import build_uav_lattice, lattice_record

    coarse = small.replace(
        "radio", uav_lattice_xy_m=250.0, uav_lattice_z_m=60.0, samples_per_tx=5_000
    )
    caches = {}
    for engine in (SerialExecutor(), ProcessExecutor(2), RayExecutor()):
        cache = tmp_path / engine.kind
        seen: list[int] = []
        summary = build_uav_lattice(
            town.directory,
            cache,
            coarse.radio,
            (60.0, 120.0),
            "paper",
            executor=engine,
            points_per_task=7,
            progress=lambda done, total, seen=seen: seen.append(done),
        )
        assert summary["computed"] == summary["points"] and seen[-1] == summary["points"]
        caches[engine.kind] = {p.name: p.read_bytes() for p in sorted(cache.glob("*.bin"))}
    assert len(caches["serial"]) == summary["points"] > 7
    assert caches["processes"] == caches["serial"] == caches["ray"]
    again = build_uav_lattice(
        town.directory,
        tmp_path / "serial",
        coarse.radio,
        (60.0, 120.0),
        "paper",
        executor=SerialExecutor(),
    )
    assert again["computed"] == 0  # a rerun computes only what is missing
    record = lattice_record(tmp_path / "serial", "paper")
    assert json.loads(record.read_text())["points"] == summary["points"]
    assert record.read_bytes() == lattice_record(tmp_path / "ray", "paper").read_bytes()


def test_the_lattice_command_fills_the_memo_and_records_it(town_artifacts, tmp_path):
    """``radiomap lattice`` (the DVC stage ``uav-lattice``) computes the whole lattice into
    the UAV-map memo, leaves the BS maps alone and records the lattice; a rerun computes
    nothing and writes the same record."""
    import shutil

    from typer.testing import CliRunner

    from sparsepilot.cli import app

    root = tmp_path / "artifacts"
    shutil.copytree(town_artifacts / "scenes", root / "scenes")
    shutil.copytree(town_artifacts / "radiomaps", root / "radiomaps")
    bs_maps = {p: p.read_bytes() for p in (root / "radiomaps").rglob("*") if p.is_file()}
    argv = [
        "radiomap",
        "lattice",
        "--city",
        "town",
        "--set",
        "radio.uav_lattice_xy_m=250",
        "--set",
        "radio.uav_lattice_z_m=60",
        "--set",
        "radio.samples_per_tx=4000",
        "--artifacts",
        str(root),
    ]
    first = CliRunner().invoke(app, argv)
    assert first.exit_code == 0, first.output
    record = root / "uav-maps" / "town" / "lattice-paper.json"
    points = json.loads(record.read_text())["points"]
    assert len(list((root / "uav-maps" / "town").glob("*.bin"))) == points > 1
    written = record.read_bytes()
    again = CliRunner().invoke(app, argv)
    assert again.exit_code == 0 and record.read_bytes() == written
    assert {p: p.read_bytes() for p in (root / "radiomaps").rglob("*") if p.is_file()} == bs_maps
