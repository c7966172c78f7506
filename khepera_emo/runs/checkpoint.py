"""Checkpoints that hold only data: a live object's state as arrays and JSON, restored into a fresh one.

A checkpoint never names code to run. `save` walks an object's attributes (the package's classes, dataclasses,
lists, dicts) down to data — numpy arrays, torch tensors, numbers and strings, numpy generator states (JSON),
pandas tables (one array per column), and a MuJoCo batch's state rows (MuJoCo's `mj_getState` layout,
`mjSTATE_INTEGRATION`: what `mujoco.batch.Batch.state` holds) — and writes them into one `.npz` of plain
arrays plus a JSON tree, with a SHA-256 of the contents (an integrity check against damage and edits by hand, not
a signature: whoever can write the file can write a matching hash; nothing in it can make code run). `restore`
loads it with `allow_pickle=False`, checks the hash, and writes the state into an object the caller built afresh
from the run's own configs, so the code that runs is always the caller's: the file only says what the numbers are.

An object reached twice (a generator shared by the coordinator and the networks, the observation the world
also keeps) is saved once and restored as one object; arrays restore in place where the fresh object has a
writable array of the same shape and dtype, so views (MuJoCo bindings, network views) stay views.

Configurations are not state: the fresh object was built from the run's manifest, where a field or section that the
code gained after the run started reads as the value the run ran with (`overrides.ADDED_LATER`). So a checkpoint
made before the code gained a configuration field, or an attribute that holds a configuration, still restores: the
fresh object's value is kept. Every other difference of shape is refused.

Example:
    save(batch, path)
    fresh = TrialBatch(...same arguments...)
    restore(path, fresh)  # fresh now continues bit for bit where batch stopped
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import io
import json
import os
import pathlib
from typing import Any

import mujoco
import mujoco.batch
import numpy as np
import pandas as pd
import torch

from khepera_emo.runs.results import write_atomic

FORMAT = "khepera-emo-checkpoint/1"
_PHYSICS_SIGNATURE = int(mujoco.mjtState.mjSTATE_INTEGRATION)
_LEAVES = (type(None), bool, int, float, str)


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be restored: unreadable, tampered with, or not the shape of the object."""


def _is_package_object(value: Any) -> bool:
    return type(value).__module__.startswith("khepera_emo.") and hasattr(value, "__dict__")


class _Writer:
    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}
        self._seen: dict[int, str] = {}
        self._keep: list[Any] = []  # keeps walked objects alive, so that ids stay unique during the walk

    def node(self, value: Any, path: str) -> Any:
        if type(value) in _LEAVES:  # exact types: np.float64 or an IntEnum keeps its type as a 0-d array / error
            return value
        key = id(value)
        if key in self._seen:
            return {"kind": "same", "as": self._seen[key]}
        self._seen[key] = path
        self._keep.append(value)
        return self._new_node(value, path)

    def _array(self, value: np.ndarray, path: str) -> str:
        if value.dtype.hasobject:
            raise TypeError(f"{path}: an object array cannot be checkpointed (only numbers and strings)")
        name = f"a{len(self.arrays)}"
        self.arrays[name] = np.ascontiguousarray(value)
        return name

    def _new_node(self, value: Any, path: str) -> Any:
        if isinstance(value, np.ndarray):
            return {"kind": "array", "array": self._array(value, path)}
        if isinstance(value, np.generic):
            return {"kind": "scalar", "array": self._array(np.asarray(value), path)}
        if isinstance(value, torch.Tensor):
            return {"kind": "tensor", "array": self._array(value.detach().cpu().numpy(), path)}
        if isinstance(value, np.random.Generator):
            return {"kind": "generator", "state": value.bit_generator.state}
        if isinstance(value, mujoco.batch.Batch):
            return {"kind": "physics", "signature": _PHYSICS_SIGNATURE, "array": self._array(value.state, path)}
        if isinstance(value, mujoco.MjModel):
            return {"kind": "model"}  # compiled from the config by the fresh object
        if isinstance(value, pd.DataFrame):
            columns = {str(c): self._array(_column_array(value[c]), path) for c in value}
            return {"kind": "table", "columns": columns, "dtypes": {str(c): str(value[c].dtype) for c in value}}
        if _is_record(value):  # a kernel's record of a config's constants (world_step, triggering): derived
            return {"kind": "record", "type": type(value).__qualname__, "value": value._asdict()}
        if isinstance(value, (list, tuple)):
            items = [self.node(item, f"{path}[{k}]") for k, item in enumerate(value)]
            return {"kind": type(value).__name__, "items": items}
        if isinstance(value, dict):
            if not all(isinstance(k, str) for k in value):
                raise TypeError(f"{path}: only dicts with string keys can be checkpointed")
            return {"kind": "dict", "items": {k: self.node(v, f"{path}.{k}") for k, v in value.items()}}
        if dataclasses.is_dataclass(value) and type(value).__dataclass_params__.frozen:
            # Immutable: a configuration (rebuilt from the run's manifest, checked on restore) or a value derived
            # from one, such as the model's layout (rebuilt with it).
            return {"kind": "frozen", "type": type(value).__qualname__, "value": _json_or_none(value)}
        if dataclasses.is_dataclass(value) or _is_package_object(value):
            fields = vars(value)
            items = {k: self.node(v, f"{path}.{k}") for k, v in fields.items()}
            return {"kind": "object", "type": type(value).__qualname__, "items": items}
        raise TypeError(f"{path}: a {type(value).__name__} cannot be checkpointed")


def _json_or_none(value: Any) -> Any:
    try:
        return json.loads(json.dumps(dataclasses.asdict(value)))
    except TypeError:  # holds arrays: derived, not configured
        return None


def _is_record(value: Any) -> bool:
    """A NamedTuple of plain numbers: a kernel's record of a configuration's constants (`world_step.AdvanceParams`,
    `triggering.DetectorParams`), rebuilt from the configuration."""
    return (
        isinstance(value, tuple)
        and hasattr(value, "_fields")
        and all(isinstance(v, (bool, int, float, str)) for v in value)
    )


def _is_configuration(value: Any) -> bool:
    """A frozen dataclass of plain values, or a record of one (`_is_record`): a configuration, rebuilt from the run's
    manifest."""
    if _is_record(value):
        return True
    is_frozen = dataclasses.is_dataclass(value) and type(value).__dataclass_params__.frozen
    return is_frozen and not isinstance(value, type) and _json_or_none(value) is not None


def _same_configuration(saved: Any, fresh: Any) -> bool:
    """Whether a checkpoint's configuration is the run's: equal in every field it has (fields the code gained
    since hold what the manifest says the run ran with)."""
    if not isinstance(saved, dict) or not isinstance(fresh, dict):
        return saved == fresh
    return set(saved) <= set(fresh) and all(fresh[key] == value for key, value in saved.items())


def _column_array(column: pd.Series) -> np.ndarray:
    if column.dtype.kind in "biufc":
        return column.to_numpy()
    return np.array(column.tolist(), dtype=str)  # text: a fixed-width string array, never objects


def _digest(tree_json: bytes, arrays: dict[str, np.ndarray]) -> str:
    digest = hashlib.sha256(tree_json)
    for name in sorted(arrays):
        array = arrays[name]
        digest.update(f"{name}:{array.dtype.str}:{array.shape}".encode())
        digest.update(np.ascontiguousarray(array).tobytes())
    return digest.hexdigest()


def save(obj: Any, path: str | os.PathLike) -> None:
    """Writes `obj`'s state to `path` (an .npz of plain arrays, written atomically).

    Args:
        obj: the object to save (a `trial.TrialBatch`): its attributes, walked down to arrays, tensors, numpy
            generators' states and JSON values.
        path: the file to write.

    Raises:
        TypeError: part of the state is not data (names the attribute).
    """
    writer = _Writer()
    tree = writer.node(obj, "batch")
    # Key order is walk order: a "same" entry always follows the entry it refers to.
    tree_json = json.dumps({"format": FORMAT, "tree": tree}).encode()
    buffer = io.BytesIO()
    np.savez_compressed(
        buffer,
        **writer.arrays,
        _tree=np.frombuffer(tree_json, dtype=np.uint8),
        _sha256=np.array(_digest(tree_json, writer.arrays)),
    )
    write_atomic(pathlib.Path(path), buffer.getvalue())


def read(path: str | os.PathLike) -> tuple[dict, dict[str, np.ndarray]]:
    """The checkpoint's JSON tree and arrays, checked against its hash.

    Raises:
        CheckpointError: unreadable, holding objects (pickles), or a hash that does not match; names the file.
    """
    path = pathlib.Path(path)
    data = path.read_bytes()
    if not data.startswith(b"PK"):  # not an .npz (zip) archive: numpy would try to unpickle it
        raise CheckpointError(f"checkpoint {str(path)!r} is corrupt (not an .npz archive)")
    try:
        # From bytes in memory: numpy leaves a file open when a truncated archive fails to parse.
        with np.load(io.BytesIO(data), allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except ValueError as error:
        if "allow_pickle" in str(error):
            raise CheckpointError(
                f"checkpoint {str(path)!r} holds Python objects: refused (checkpoints hold only arrays and JSON)"
            ) from error
        raise CheckpointError(f"checkpoint {str(path)!r} is corrupt ({error})") from error
    except Exception as error:  # a truncated or foreign file: say which
        raise CheckpointError(f"checkpoint {str(path)!r} is corrupt ({error})") from error
    if "_tree" not in arrays or "_sha256" not in arrays:
        raise CheckpointError(f"checkpoint {str(path)!r} is corrupt (not a khepera-emo checkpoint)")
    if not all(isinstance(array, np.ndarray) for array in arrays.values()):
        raise CheckpointError(f"checkpoint {str(path)!r} is corrupt (an entry that is not an array)")
    tree_json = arrays.pop("_tree").tobytes()
    recorded = str(arrays.pop("_sha256"))
    if _digest(tree_json, arrays) != recorded:
        raise CheckpointError(
            f"checkpoint {str(path)!r} does not match its SHA-256: it was changed after it was written"
        )
    document = json.loads(tree_json)
    if document.get("format") != FORMAT:
        raise CheckpointError(f"checkpoint {str(path)!r} has format {document.get('format')!r}: expected {FORMAT}")
    return document["tree"], arrays


class _Reader:
    def __init__(self, path: pathlib.Path, arrays: dict[str, np.ndarray]):
        self.path, self.arrays = path, arrays
        self.restored: dict[str, Any] = {}  # path → the restored object, for "same" references
        self._used: set[int] = set()  # fresh objects already written into (not to be reused for another path)

    def fail(self, where: str, message: str) -> CheckpointError:
        return CheckpointError(f"checkpoint {str(self.path)!r} does not fit the run at {where}: {message}")

    def node(self, saved: Any, fresh: Any, path: str) -> Any:
        if not isinstance(saved, dict):
            return saved
        kind = saved["kind"]
        if kind == "same":
            return self.restored[saved["as"]]
        value = self._node(kind, saved, fresh, path)
        self.restored[path] = value
        return value

    def _fresh(self, fresh: Any) -> Any:
        # A fresh object written into once already (it was shared in the fresh tree but not in the saved one)
        # must not be written into again.
        if fresh is None or id(fresh) in self._used:
            return None
        self._used.add(id(fresh))
        return fresh

    def _node(self, kind: str, saved: dict, fresh: Any, path: str) -> Any:
        if kind in ("array", "scalar", "tensor", "physics"):
            array = self.arrays[saved["array"]]
            if kind == "scalar":
                return array[()]
            target = self._fresh(fresh)
            if kind == "physics":
                if not isinstance(target, mujoco.batch.Batch) or saved["signature"] != _PHYSICS_SIGNATURE:
                    raise self.fail(path, "expected a MuJoCo batch with the same state signature")
                if target.state.shape != array.shape:
                    raise self.fail(path, f"physics state {array.shape}, the run has {target.state.shape}")
                target.state[...] = array
                return target
            if kind == "tensor":
                tensor = torch.from_numpy(array.copy())
                if isinstance(target, torch.Tensor) and target.shape == tensor.shape and target.dtype == tensor.dtype:
                    with torch.no_grad():
                        target.copy_(tensor)
                    return target
                return tensor
            writable = isinstance(target, np.ndarray) and target.flags.writeable
            if writable and target.shape == array.shape and target.dtype == array.dtype:
                target[...] = array
                return target
            return array.copy()
        if kind == "generator":
            target = self._fresh(fresh)
            if not isinstance(target, np.random.Generator):
                name = saved["state"].get("bit_generator")
                kind_of = getattr(np.random, str(name), None)
                if not (isinstance(kind_of, type) and issubclass(kind_of, np.random.BitGenerator)):
                    raise self.fail(path, f"bit_generator={name!r}: expected one of numpy's bit generators")
                target = np.random.Generator(kind_of())
            try:
                target.bit_generator.state = saved["state"]
            except (ValueError, TypeError, KeyError) as error:
                raise self.fail(path, f"a generator state that does not fit ({error})") from error
            return target
        if kind == "model":
            if not isinstance(fresh, mujoco.MjModel):
                raise self.fail(path, "expected the run's compiled model")
            return fresh
        if kind == "table":
            columns = {name: self.arrays[key] for name, key in saved["columns"].items()}
            return pd.DataFrame(columns).astype(saved["dtypes"])
        if kind in ("list", "tuple"):
            olds = fresh if isinstance(fresh, (list, tuple)) else []
            items = [
                self.node(s, olds[k] if k < len(olds) else None, f"{path}[{k}]") for k, s in enumerate(saved["items"])
            ]
            if kind == "tuple":
                return tuple(items)
            if isinstance(fresh, list) and self._fresh(fresh) is not None:
                fresh[:] = items
                return fresh
            return items
        if kind == "dict":
            olds = fresh if isinstance(fresh, dict) else {}
            items = {k: self.node(s, olds.get(k), f"{path}.{k}") for k, s in saved["items"].items()}
            if isinstance(fresh, dict) and self._fresh(fresh) is not None:
                fresh.clear()
                fresh.update(items)
                return fresh
            return items
        if kind == "record":
            if type(fresh).__qualname__ != saved["type"]:
                raise self.fail(path, f"a {saved['type']} in the checkpoint, a {type(fresh).__qualname__} in the run")
            if not _same_configuration(saved["value"], fresh._asdict()):
                raise self.fail(path, f"the checkpoint's constants {saved['value']} differ from the run's")
            return fresh
        if kind == "frozen":
            if type(fresh).__qualname__ != saved["type"]:
                raise self.fail(path, f"a {saved['type']} in the checkpoint, a {type(fresh).__qualname__} in the run")
            if saved["value"] is not None and not _same_configuration(saved["value"], _json_or_none(fresh)):
                raise self.fail(path, f"the checkpoint's configuration {saved['value']} differs from the run's")
            return fresh
        if kind == "object":
            target = self._fresh(fresh)
            if target is None:
                if fresh is None:
                    raise self.fail(path, f"the run has nothing where the checkpoint has a {saved['type']}")
                target = copy.copy(fresh)
            if type(target).__qualname__ != saved["type"]:
                raise self.fail(path, f"a {saved['type']} in the checkpoint, a {type(target).__qualname__} in the run")
            self.restored[path] = target  # before its children, which may refer back to it
            fields = vars(target)
            # Attributes the code gained since the checkpoint: a configuration (rebuilt from the manifest), or
            # None (the state of a departure that is switched off, e.g. EventDetector's trend record).
            added = {
                name
                for name in set(fields) - set(saved["items"])
                if fields[name] is None or _is_configuration(fields[name])
            }
            if set(fields) - added != set(saved["items"]):
                missing = sorted((set(fields) - added) ^ set(saved["items"]))
                raise self.fail(path, f"attributes {missing} differ (was the checkpoint made by other code?)")
            for name, child in saved["items"].items():
                setattr(target, name, self.node(child, fields[name], f"{path}.{name}"))
            return target
        raise self.fail(path, f"unknown entry kind {kind!r}")


def restore(path: str | os.PathLike, fresh: Any) -> Any:
    """Writes the state saved in `path` into `fresh` (built afresh with the run's configs); returns it.

    Args:
        path: a file written by `save`.
        fresh: an object of the saved one's class, built with the same configuration.

    Raises:
        CheckpointError: the file is unreadable, holds objects, fails its hash, or does not fit `fresh`
            (another class, other attributes, another configuration); the message names the file.
    """
    path = pathlib.Path(path)
    tree, arrays = read(path)
    reader = _Reader(path, arrays)
    restored = reader.node(tree, fresh, "batch")
    if restored is not fresh:
        raise reader.fail("batch", "the checkpoint does not hold this kind of object")
    return fresh
