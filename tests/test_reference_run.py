"""Today's code reproduces a committed run made before the refactor of issue 12 (tests/data/README.md)."""

from __future__ import annotations

import dataclasses
import json
import pathlib

import numpy as np
import pytest

from khepera_emo.config import PRESETS, config_from_manifest
from khepera_emo.experiment import run_experiment

REFERENCE = pathlib.Path(__file__).parent / "data" / "smoke-run"


def test_reference_is_the_smoke_preset():
    manifest = json.loads((REFERENCE / "manifest.json").read_text())
    recorded = config_from_manifest(manifest)
    assert recorded.controllers == PRESETS["smoke"].controllers
    assert (recorded.trials, recorded.steps, recorded.period) == (2, 6_000, 100)


@pytest.mark.slow
def test_smoke_run_recomputes_byte_for_byte(tmp_path):
    manifest = json.loads((REFERENCE / "manifest.json").read_text())
    config = config_from_manifest(manifest)
    run = run_experiment(dataclasses.replace(config, workers=2), tmp_path / "smoke")
    assert (run / "periods.csv").read_bytes() == (REFERENCE / "periods.csv").read_bytes()
    old, new = _networks(REFERENCE), _networks(run)  # rows follow the batches, which follow the worker count
    assert old.keys() == new.keys()
    for trial, (hidden, output) in old.items():
        np.testing.assert_array_equal(new[trial][0], hidden, err_msg=str(trial))
        np.testing.assert_array_equal(new[trial][1], output, err_msg=str(trial))


def _networks(run: pathlib.Path) -> dict[tuple[str, int], tuple[np.ndarray, np.ndarray]]:
    with np.load(run / "networks.npz", allow_pickle=False) as networks:
        keys = zip(networks["controller"].tolist(), networks["trial"].tolist(), strict=True)
        return {key: (networks["hidden"][k], networks["output"][k]) for k, key in enumerate(keys)}
