"""Today's code reproduces committed runs made before the refactor of issue 12 (tests/data/README.md).

The same code and seeds give the same bits only on the same kind of processor (`results.cpu`), so each reference
records the processor it was made on, and the byte-for-byte test compares against the one made on this kind.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib

import numpy as np
import pandas as pd
import pytest

from khepera_emo.config import LITERAL_LEARNER
from khepera_emo.runs import results
from khepera_emo.runs.experiment import run_experiment
from khepera_emo.runs.experiment_config import PRESETS, config_from_manifest

REFERENCES = sorted((pathlib.Path(__file__).parent / "data").glob("smoke-run*"))


def _manifest(reference: pathlib.Path) -> dict:
    return json.loads((reference / "manifest.json").read_text())


def _made_on(reference: pathlib.Path, cpu: dict) -> bool:
    """Whether `reference` was made on a processor like `cpu`: the same vendor, and the same model and instruction
    set wherever the reference records them (the first reference predates `results.cpu` and records its vendor)."""
    recorded = _manifest(reference)["cpu"]
    return recorded["vendor"] == cpu["vendor"] and all(recorded[k] in (None, cpu[k]) for k in ("model", "isa"))


@pytest.mark.parametrize("reference", REFERENCES, ids=lambda path: path.name)
def test_each_reference_is_the_smoke_preset_and_names_its_processor(reference):
    manifest = _manifest(reference)
    recorded = config_from_manifest(manifest)
    assert recorded.controllers == PRESETS["smoke"].controllers
    assert (recorded.trials, recorded.steps, recorded.period) == (2, 6_000, 100)
    assert manifest["cpu"]["vendor"], "a reference records the processor it was made on"


def test_a_reference_matches_only_its_kind_of_processor():
    amd = {"vendor": "AuthenticAMD", "model": "AMD EPYC", "isa": "AVX2"}
    intel = {"vendor": "GenuineIntel", "model": "Intel Xeon", "isa": "AVX512"}
    assert [r.name for r in REFERENCES if _made_on(r, amd)] == ["smoke-run-amd"]
    assert [r.name for r in REFERENCES if _made_on(r, intel)] == ["smoke-run"]
    assert [r.name for r in REFERENCES if _made_on(r, {**amd, "isa": "AVX512"})] == ["smoke-run-amd-avx512"]


@pytest.mark.slow
def test_smoke_run_recomputes_byte_for_byte(tmp_path):
    cpu = results.cpu()
    matching = [reference for reference in REFERENCES if _made_on(reference, cpu)]
    if not matching:
        pytest.skip(f"no reference run was made on this kind of processor ({cpu}); tests/data/README.md says how")
    reference = matching[0]
    # `--preset smoke --learner paper-literal`: the references predate named learners and ran the paper's.
    config = dataclasses.replace(PRESETS["smoke"], learner=LITERAL_LEARNER, workers=2)
    assert config == dataclasses.replace(config_from_manifest(_manifest(reference)), workers=2)
    run = run_experiment(config, tmp_path / "smoke")
    # Every column the reference has, as the same text: periods.csv has gained columns since (the triggers by the
    # dominant emotion at them and their cause, issue 37), which the reference cannot hold.
    old_periods = pd.read_csv(reference / "periods.csv", dtype=str, keep_default_na=False)
    new_periods = pd.read_csv(run / "periods.csv", dtype=str, keep_default_na=False)
    assert set(old_periods.columns) <= set(new_periods.columns)
    pd.testing.assert_frame_equal(new_periods[list(old_periods.columns)], old_periods)
    old, new = _networks(reference), _networks(run)  # rows follow the batches, which follow the worker count
    assert old.keys() == new.keys()
    for trial, (hidden, output) in old.items():
        np.testing.assert_array_equal(new[trial][0], hidden, err_msg=str(trial))
        np.testing.assert_array_equal(new[trial][1], output, err_msg=str(trial))


def _networks(run: pathlib.Path) -> dict[tuple[str, int], tuple[np.ndarray, np.ndarray]]:
    with np.load(run / "networks.npz", allow_pickle=False) as networks:
        keys = zip(networks["controller"].tolist(), networks["trial"].tolist(), strict=True)
        return {key: (networks["hidden"][k], networks["output"][k]) for k, key in enumerate(keys)}
