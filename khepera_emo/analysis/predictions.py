"""The best fits' predictions (issue 36): Table 4 in each of a fit's best worlds, on robots the fit never ran.

`fit.predictions_sweep_text` writes the sweep (the paper's five controllers in each best fit's world and in the fit's
base alone, today's world); this module reads it back as Table 4 each way (`worlds_compared.compare`, the emotional
row the fitted one) and asks whether fits that score alike on the fitted row predict alike on the four others.
"""

from __future__ import annotations

import pathlib
from collections.abc import Sequence

import numpy as np
import pandas as pd

from khepera_emo.analysis.report import closed_by_all, table4
from khepera_emo.analysis.worlds_compared import compare, markdown
from khepera_emo.runs.periods import LABELS


def sweep_tables(directory: str | pathlib.Path) -> tuple[list[pd.DataFrame], list[str]]:
    """Each started setting's Table 4 (`report.table4`, over the periods all its trials have closed) and name."""
    from khepera_emo.runs import sweep as sweep_lib
    from khepera_emo.runs.experiment import load_periods

    directory = pathlib.Path(directory)
    sweep, manifest = sweep_lib.read_sweep_dir(directory)
    tables, labels = [], []
    for setting, entry in zip(sweep.settings, manifest["settings"], strict=True):
        run = directory / entry["dir"]
        try:
            periods = load_periods(run)
        except FileNotFoundError:
            continue  # not started
        tables.append(table4(closed_by_all(run, periods)[0]))
        labels.append(setting.name)
    return tables, labels


def prediction_spread(comparison: pd.DataFrame, labels: Sequence[str]) -> pd.DataFrame:
    """Per held-out cell, how far the runs `labels` predict apart: the range of their errors, in the paper's scales
    (its CIs), beside the cell."""
    held = comparison[comparison.held_out]
    errors = held[[f"{label}:error" for label in labels]].to_numpy(dtype=float)
    return held[["controller", "statistic"]].assign(spread=errors.max(axis=1) - errors.min(axis=1))


def chosen_fit(comparison: pd.DataFrame, fits: Sequence[str]) -> tuple[str, float]:
    """The fit the full run should test: the one whose fitted rows, measured again, lie nearest the paper's (the
    RMS of their errors over the paper's scales), and that RMS. The held-out rows play no part."""
    fitted = comparison[~comparison.held_out]
    rms = {label: float(np.sqrt(np.nanmean(fitted[f"{label}:error"].to_numpy(dtype=float) ** 2))) for label in fits}
    chosen = min(rms, key=rms.get)
    return chosen, rms[chosen]


def write_predictions(fit_dir: str | pathlib.Path) -> str:
    """Writes predictions.md and predictions.csv into a fit's directory from the sweep of its best fits' predictions
    (`fit.predictions_sweep_text`, run in `fit.PREDICTIONS_DIR`); returns the Markdown.

    Table 4 each way: the paper's, each best fit's world and the fit's base alone (today's world, the sweep's
    baseline), every cell with its error over the paper's CI; the emotional row is the fitted one. Then: do the fits
    agree on what they predict (the spread of their errors over the held-out cells)?

    Raises:
        FileNotFoundError: the predictions have not run (no sweep there).
        ValueError: no setting has started.
    """
    from khepera_emo.runs.fit import PREDICTIONS_DIR, PREDICTIONS_FILE

    fit_dir = pathlib.Path(fit_dir)
    directory = fit_dir / PREDICTIONS_DIR
    if not (directory / "sweep.json").is_file():
        raise FileNotFoundError(
            f"{str(directory)!r}: no predictions there: "
            f"khepera-emo sweep {fit_dir / PREDICTIONS_FILE} --out {directory}"
        )
    tables, labels = sweep_tables(directory)
    if not tables:
        raise ValueError(f"{str(directory)!r}: no setting of the predictions has started")
    labels = ["today's world" if label == "baseline" else label for label in labels]
    comparison = compare(tables, labels, fitted=("emotional",))
    comparison.to_csv(fit_dir / "predictions.csv", index=False)
    fits = [label for label in labels if label != "today's world"]
    lines = [
        f"# The best fits' predictions: Table 4 in {len(fits)} fitted world(s) and today's, "
        "on robots the fit never ran",
        "",
        markdown(comparison, labels),
    ]
    if len(fits) > 1:
        spread = prediction_spread(comparison, fits)
        widest = spread.sort_values("spread").iloc[-1]
        lines += [
            "",
            f"Do the fits agree on what they predict? Over the {len(spread)} held-out cells, their errors lie within "
            f"{spread.spread.median():.1f} of the paper's CIs of each other (median; the widest, "
            f"{widest.controller}'s {LABELS[widest.statistic]}, {widest.spread:.1f}).",
        ]
    if fits:
        chosen, rms = chosen_fit(comparison, fits)
        lines += [
            "",
            f"The fit for the full run: {chosen}, whose emotional row on these new robots lies nearest the paper's "
            f"({rms:.1f} of its CIs, RMS). Only the fitted row chooses; the held-out rows stay held out.",
        ]
    text = "\n".join(lines)
    (fit_dir / "predictions.md").write_text(text + "\n")
    return text
