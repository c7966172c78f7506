"""Checkpoints hold data only: a batch restored from one continues bit for bit; objects and tampering are refused."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from khepera_emo.run_setup import Setup
from khepera_emo.runs import checkpoint
from khepera_emo.runs.trial import TrialBatch

BATCH = dict(controllers=["emotional", "random", "nonemotional"], steps=1200, period=100, seed=3)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A batch stopped at step 500 and its checkpoint."""
    batch = TrialBatch(**BATCH)
    batch.run(until=500)
    path = tmp_path_factory.mktemp("checkpoints") / "000.npz"
    checkpoint.save(batch, path)
    return batch, path


def test_a_restored_batch_continues_bit_for_bit(saved):
    batch, path = saved
    restored = checkpoint.restore(path, TrialBatch(**BATCH))
    assert restored.step == 500
    # The default learner's replay memories are part of the state, restored to the last bit.
    memory, kept = restored.coordinator.networks.replay, batch.coordinator.networks.replay
    assert kept is not None and kept.count.max() > 0
    for name in ("states", "rewards", "count"):
        np.testing.assert_array_equal(getattr(memory, name), getattr(kept, name), err_msg=name)
    restored.run()
    whole = TrialBatch(**BATCH)
    whole.run()
    assert restored.result().periods.to_csv() == whole.result().periods.to_csv()
    for key, value in whole.result().weights.items():
        np.testing.assert_array_equal(restored.result().weights[key], value)


def test_the_file_holds_plain_arrays_only(saved):
    _, path = saved
    with np.load(path, allow_pickle=False) as archive:
        assert all(not archive[name].dtype.hasobject for name in archive.files)


def _rewrite(path, out, change):
    with np.load(path, allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files}
    change(arrays)
    np.savez(out, **arrays)


def test_an_object_array_is_refused_naming_the_file(saved, tmp_path):
    _, path = saved
    bad = tmp_path / "objects.npz"
    _rewrite(path, bad, lambda arrays: arrays.update(a0=np.array([{"code": "os.system"}], dtype=object)))
    with pytest.raises(checkpoint.CheckpointError, match=r"objects\.npz' holds Python objects: refused"):
        checkpoint.restore(bad, TrialBatch(**BATCH))


def test_a_tampered_checkpoint_is_refused_naming_the_file(saved, tmp_path):
    _, path = saved
    bad = tmp_path / "tampered.npz"

    def change(arrays):
        name = next(n for n in arrays if not n.startswith("_") and arrays[n].dtype.kind == "f" and arrays[n].size)
        arrays[name] = arrays[name] + 1.0

    _rewrite(path, bad, change)
    with pytest.raises(checkpoint.CheckpointError, match=r"tampered\.npz' does not match its SHA-256"):
        checkpoint.restore(bad, TrialBatch(**BATCH))


def test_a_truncated_checkpoint_is_named(saved, tmp_path):
    _, path = saved
    bad = tmp_path / "truncated.npz"
    bad.write_bytes(path.read_bytes()[:1000])
    with pytest.raises(checkpoint.CheckpointError, match=r"truncated\.npz' is corrupt"):
        checkpoint.restore(bad, TrialBatch(**BATCH))


def test_a_checkpoint_of_another_batch_does_not_fit(saved):
    _, path = saved
    other = TrialBatch(**{**BATCH, "controllers": ["emotional", "random"]})
    with pytest.raises(checkpoint.CheckpointError, match="does not fit the run"):
        checkpoint.restore(path, other)


def test_a_checkpoint_of_other_configs_does_not_fit(saved):
    from khepera_emo.config import WorldConfig

    _, path = saved
    other = TrialBatch(**BATCH, setup=Setup(world=WorldConfig(c_idle=3e-4)))
    with pytest.raises(checkpoint.CheckpointError, match="configuration .* differs from the run's"):
        checkpoint.restore(path, other)


def test_state_that_is_not_data_is_refused_when_saving(tmp_path):
    class Holder:
        pass

    holder = TrialBatch(**BATCH)
    holder.hook = Holder()
    with pytest.raises(TypeError, match=r"batch\.hook: a Holder cannot be checkpointed"):
        checkpoint.save(holder, tmp_path / "x.npz")
    holder.hook = np.array([object()])
    with pytest.raises(TypeError, match=r"batch\.hook: an object array cannot be checkpointed"):
        checkpoint.save(holder, tmp_path / "x.npz")


def test_tables_keep_their_dtypes(tmp_path):
    batch = TrialBatch(**{**BATCH, "steps": 200})
    batch.run()
    checkpoint.save(batch, tmp_path / "t.npz")
    restored = checkpoint.restore(tmp_path / "t.npz", TrialBatch(**{**BATCH, "steps": 200}))
    pd.testing.assert_frame_equal(restored.result().periods, batch.result().periods)
