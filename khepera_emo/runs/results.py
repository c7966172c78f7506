"""Run directories: written in a staging directory, then published atomically (nothing half-written)."""

from __future__ import annotations

import hashlib
import io
import json
import os
import pathlib
import platform
import shutil
import subprocess
import tempfile
import time
from importlib import metadata

import numpy as np

from khepera_emo.arena import paths as arena_paths

PACKAGES = ("khepera-emo", "mujoco", "dm_control", "numpy", "torch", "pandas")


def staging_dir(out: str | os.PathLike) -> pathlib.Path:
    """A fresh temporary directory beside `out` (same file system, so the final rename is atomic).

    Raises:
        OSError: the parent of `out` cannot be created or written.
    """
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    return pathlib.Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))


def publish(staging: pathlib.Path, out: str | os.PathLike) -> None:
    """Replaces `out` with the staging directory in one rename (an old `out` is removed first)."""
    out = pathlib.Path(out)
    if out.exists():
        shutil.rmtree(out)
    os.replace(staging, out)


def fresh_out(out: pathlib.Path, force: bool, resumable: bool = True) -> None:
    """Makes `out` an empty directory for a new run: an existing, non-empty one is replaced only with `force`.

    Args:
        out: the directory.
        force: replace what is there.
        resumable: the command has a --resume (the message names it), or not (`khepera-emo inspect`).

    Raises:
        FileExistsError: `out` holds something and `force` is False (the message names --force, and --resume).
    """
    if out.exists() and any(out.iterdir()):
        if not force:
            instead = "use --resume to continue it or --force" if resumable else "use --force"
            raise FileExistsError(f"--out {str(out)!r} exists: {instead} to replace it")
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)


def write_atomic(path: pathlib.Path, data: bytes) -> None:
    """Writes a file so that a reader, or a crash, sees the old contents or the new, never a part."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


PACKAGE_DIR = pathlib.Path(__file__).resolve().parents[1]  # khepera_emo/ (this file is khepera_emo/runs/results.py)
MODELS_DIR = arena_paths.MODELS_DIR  # models/ beside the package (a clone) or inside it (a wheel): the arena decides


def code_hash() -> str:
    """SHA-256 of the code and models a run executes: every Python file of the package (its subpackages too) and
    models/*.xml, by path and bytes.

    A run records it in its manifest; resuming compares it with the code as it is now. A content hash, not the
    git commit: committing a run in progress moves the commit without changing what runs.
    """
    digest = hashlib.sha256()
    # Named as in a clone ("khepera_emo/arena/model.py", "models/arena.xml") wherever the models lie, so that a wheel
    # and a clone of the same code hash the same.
    files = [(str(path.relative_to(PACKAGE_DIR.parent)), path) for path in sorted(PACKAGE_DIR.rglob("*.py"))]
    files += [(f"models/{path.name}", path) for path in sorted(MODELS_DIR.glob("*.xml"))]
    for name, path in files:
        digest.update(name.encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def resume_manifest(run: pathlib.Path, force: bool, kind: str | None = None) -> dict:
    """The manifest of the run to resume in `run`.

    Args:
        run: the run directory.
        force: resume a finished run too.
        kind: the manifest's "kind" the caller needs (e.g. "baseline"), or None for an experiment's.

    Raises:
        FileNotFoundError: no manifest there.
        ValueError: a manifest that is not valid JSON, or of another kind (a baseline's, a trial directory's).
        FileExistsError: the run is finished and `force` is not given.
    """
    what = f"{kind} run" if kind else "run"
    path = run / "manifest.json"
    if not path.exists():
        raise FileNotFoundError(f"--resume {str(run)!r}: no {what} there (no manifest.json)")
    try:
        manifest = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"--resume {str(run)!r}: {str(path)!r} is not valid JSON ({error})") from error
    found = manifest.get("kind") or ("run" if {"config", "state"} <= set(manifest) else "trial")
    if found != (kind or "run"):
        raise ValueError(f"--resume {str(run)!r}: expected a {what}, found a {found} directory")
    if manifest["state"] == "finished" and not force:
        raise FileExistsError(f"the {what} in {str(run)!r} is finished; use --force to run it again")
    return manifest


def code_difference(manifest: dict) -> str | None:
    """How the code differs from the code a run or sweep started with (its manifest's "code_hash"), or None."""
    recorded, current = manifest.get("code_hash"), code_hash()
    if recorded == current:
        return None
    return f"code hash of khepera_emo/ and models/: run {recorded or 'not recorded'}, now {current}"


def check_resumable(run: os.PathLike | str, manifest: dict, resolved_now: dict, allow_changes: bool) -> list[str]:
    """What differs between a run's manifest and what would run now; raises unless changes are allowed.

    Args:
        run: the run directory (for the message).
        manifest: its manifest, with "code_hash" and "resolved" (the configs it started with).
        resolved_now: the configs the same settings resolve to with today's code (same layout as "resolved").
        allow_changes: go on anyway (the caller then keeps the manifest's configs).

    Returns:
        One line per difference (empty when none); when there are any (allowed), they are also appended to the
        manifest's "resumed_with_changes" and the manifest is rewritten. A resume on another kind of processor than
        the run last ran on (`cpu`) is no difference of code, but the run's bits then depend on both machines: it is
        appended to "resumed_on_other_cpu" ({"at", "cpu"}; a run started before manifests recorded `cpu` gets one
        at its first resume).

    Raises:
        RuntimeError: a difference, and changes not allowed; the message names each and the flag.
    """
    changed = code_difference(manifest)
    differences = [changed] if changed else []
    then = manifest.get("resolved", {})
    for section in sorted(set(then) | set(resolved_now)):
        old, new = then.get(section, {}), resolved_now.get(section, {})
        for field in sorted(set(old) | set(new)):
            a, b = old.get(field, "<absent>"), new.get(field, "<absent>")
            if json.dumps(a, default=str) != json.dumps(b, default=str):
                differences.append(f"{section}.{field}: run {a!r}, now {b!r}")
    if differences and not allow_changes:
        listed = "\n  ".join(differences)
        raise RuntimeError(
            f"the run in {str(run)!r} was started with other code or configs than would run now:\n  {listed}\n"
            "resume with --allow-code-change to go on (the batches keep the run's recorded configs)"
        )
    at = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    if differences:  # allowed: the manifest keeps a record of what changed
        manifest.setdefault("resumed_with_changes", []).append({"at": at, "differences": differences})
    processor, last = cpu(), (manifest.get("resumed_on_other_cpu") or [manifest])[-1].get("cpu")
    if processor != last:
        manifest.setdefault("resumed_on_other_cpu", []).append({"at": at, "cpu": processor})
    if differences or processor != last:
        write_atomic(pathlib.Path(run) / "manifest.json", json.dumps(manifest, indent=2).encode())
    return differences


def cpu() -> dict[str, str | None]:
    """The processor, as far as a run's floating-point results depend on it.

    The same code and seeds give the same bits only on the same kind of processor (tests/data/README.md): the
    libraries pick kernels by what the processor offers (torch's vectorised kernels, MKL's paths, numpy's SIMD
    loops), and a difference in the last bit grows into another trajectory within a few thousand steps.

    Returns:
        vendor: /proc/cpuinfo's `vendor_id` ("GenuineIntel", "AuthenticAMD"); model: its `model name`; isa: the
        instruction set torch dispatches to ("AVX2", "AVX512", ...). None where a value cannot be read.
    """
    import torch  # lazily: results is imported by tools that never run a network

    fields: dict[str, str] = {}
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if not line.strip():
                    break  # the first processor's block is enough
                key, _, value = line.partition(":")
                fields[key.strip()] = value.strip()
    except OSError:
        pass
    return {
        "vendor": fields.get("vendor_id"),
        "model": fields.get("model name") or platform.processor() or None,
        "isa": torch.backends.cpu.get_cpu_capability(),
    }


def provenance() -> dict:
    """Package versions, git commit and machine (with its processor, `cpu`), for a manifest."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            cwd=pathlib.Path(__file__).parent,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = None
    return {
        "versions": versions,
        "git_commit": commit,
        "code_hash": code_hash(),
        "machine": platform.platform(),
        "cpu": cpu(),
        "cpus": os.cpu_count(),
    }


def write_networks(path: pathlib.Path, weights: dict[str, np.ndarray], controllers, trials) -> None:
    """Writes networks.npz, the one layout of trained networks: one row per robot, each naming its trial.

    Args:
        path: the file.
        weights: {"hidden": (N, 3, 10, 9), "output": (N, 3, 10)} (`QNetworks.get_weights`).
        controllers: (N,) each row's controller name.
        trials: (N,) each row's trial number within its controller.
    """
    controllers, trials = np.asarray(controllers, dtype=str), np.asarray(trials, dtype=int)
    if not len(controllers) == len(trials) == len(weights["hidden"]) == len(weights["output"]):
        raise ValueError(
            f"networks: {len(weights['hidden'])} rows of weights for {len(controllers)} controllers and "
            f"{len(trials)} trials: expected one of each per robot"
        )
    buffer = io.BytesIO()
    np.savez_compressed(
        buffer, hidden=weights["hidden"], output=weights["output"], controller=controllers, trial=trials
    )
    write_atomic(path, buffer.getvalue())


def write_trial(directory: pathlib.Path, result, settings: dict, controllers, trials) -> None:
    """Writes periods.csv, networks.npz and manifest.json of a batch of trials (a `khepera-emo trial` directory).

    Args:
        directory: where to write (a staging directory, published whole by `publish`).
        result: the batch's `trial.BatchResult` (periods and final weights).
        settings: the command's settings, recorded in the manifest.
        controllers: each robot's controller name.
        trials: each robot's trial number.
    """
    result.periods.to_csv(directory / "periods.csv", index=False)
    write_networks(directory / "networks.npz", result.weights, controllers, trials)
    manifest = {"kind": "trial", "state": "finished", "settings": settings, **provenance()}  # written whole, at once
    (directory / "manifest.json").write_text(json.dumps(manifest, indent=2, default=str))


def trained_weights(directory: str | os.PathLike, controller: str, trial: int) -> dict[str, np.ndarray]:
    """The final networks of one trial of a run, as `initial_weights` for one robot.

    Args:
        directory: a run directory: an experiment's (`experiment.run_experiment`) or a trial command's
            (`khepera-emo trial --out DIR`); both write `results.write_networks`' layout, each row naming its
            controller and trial.
        controller: the trial's controller.
        trial: K, the trial number within its controller (0-based).

    Returns:
        {"hidden": (1, 3, 10, 9), "output": (1, 3, 10)}.

    Raises:
        FileNotFoundError: the directory does not exist.
        ValueError: not a run directory, or it has no such controller or trial.
    """
    directory = pathlib.Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"run directory {str(directory)!r} does not exist")
    path = directory / "networks.npz"
    if not path.is_file() or not (directory / "manifest.json").is_file():
        raise ValueError(
            f"{str(directory)!r} is not a run directory: expected networks.npz and manifest.json "
            "(an experiment or trial)"
        )
    with np.load(path, allow_pickle=False) as networks:
        if not {"controller", "trial"} <= set(networks.files):
            raise ValueError(
                f"{str(path)!r} does not name each row's controller and trial: expected a run of today's code"
            )
        controllers, trials = networks["controller"].astype(str), networks["trial"].astype(int)
        names = list(dict.fromkeys(controllers.tolist()))
        if controller not in names:
            raise ValueError(f"run {str(directory)!r} has no controller {controller!r}: it holds {', '.join(names)}")
        rows = np.flatnonzero((controllers == controller) & (trials == trial))
        if len(rows) != 1:
            held = sorted(trials[controllers == controller].tolist())
            raise ValueError(f"--trial={trial}: run {str(directory)!r} holds trials {held} of {controller!r}")
        row = int(rows[0])
        return {key: np.asarray(networks[key][row : row + 1], dtype=float) for key in ("hidden", "output")}
