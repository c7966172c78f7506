"""The benchmarks build and step with today's code.

`make bench` is not part of `make test`, so a benchmark that calls a renamed parameter would break unseen until the
next bench run (bench_learners did, when the configs became one `Setup`). Each test builds one benchmark's setup at a
tiny size and steps it once: nothing is timed.
"""

from __future__ import annotations

import pathlib

import pytest

BENCHMARKS = pathlib.Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture(autouse=True)
def _benchmarks_importable(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))  # they import their `common` as a top-level module


def test_the_learners_benchmark_steps_each_learner():
    import bench_learners

    for learner in (bench_learners.DEFAULT_LEARNER, bench_learners.LITERAL_LEARNER):
        bench_learners._setup(learner, 2)()


def test_the_pipeline_and_world_benchmarks_step():
    import bench_pipeline
    import bench_world

    bench_pipeline._setup_pipeline(2)()
    bench_world._setup_world(2)()


def test_the_sweep_benchmark_builds_todays_sixteen_settings():
    import bench_sweep

    batches = bench_sweep._setting_batches(str(bench_sweep.REPO))
    # Packed as the sweep packs them: one batch per worker, 32 robots of 8 settings each.
    assert [len(batch.controllers) for batch in batches] == [32, 32]
    configs = [config for batch in batches for config in batch.world.core.configs.configs]
    assert len({config.c_motor for config in configs}) == bench_sweep.SETTINGS
    assert bench_sweep._todays_batches_label() == "2 packs of 32"
    batches[0].run(until=1)
