"""The perfect-information study's city task (``benchmarks/perfect_information.py``): the
same tables whether a city runs in the driver or in a worker process."""

import argparse
import sys
from pathlib import Path

import pandas as pd

from sparsepilot.executor import ProcessExecutor, SerialExecutor

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from perfect_information import DEPLOYMENTS, run_city  # noqa: E402


def test_a_city_is_a_task_with_the_same_result_on_every_executor(town_artifacts, small):
    args = argparse.Namespace(artifacts=str(town_artifacts), episodes=2, train_episodes=3,
                              train_seed=5000, lattice_xy=250.0, lattice_z=40.0,
                              fidelity="paper", profile=None, exact=False, time_limit=1.0)
    shared = (args, small)
    [here] = SerialExecutor().map(run_city, ["town"], names=["town"], shared=shared)
    [there] = ProcessExecutor(1).map(run_city, ["town"], names=["town"], shared=shared)
    pd.testing.assert_frame_equal(here.episodes, there.episodes)
    pd.testing.assert_frame_equal(here.placements, there.placements)
    assert list(here.episodes.columns) == ["city", "seed", *DEPLOYMENTS]
    assert here.episodes["seed"].tolist() == [small.eval.seed, small.eval.seed + 1]
    # A UAV can only add coverage to what the BSs give.
    for deployment in ("static", "fixed", "fixed_flown", "oracle", "oracle_reach"):
        assert (here.episodes[deployment] >= here.episodes["bs"]).all(), deployment
    assert "town: fidelity paper" in here.table and here.seconds > 0
