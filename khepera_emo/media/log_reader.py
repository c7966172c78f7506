"""Reading khepera-emo's MCAP logs back: a run as numpy arrays or a DataFrame; a truncated log gives its complete
steps with a warning.
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
import pathlib
import warnings
from typing import Any

import numpy as np
import pandas as pd
from mcap.records import Channel, Footer, Message, Metadata
from mcap.stream_reader import StreamReader

from khepera_emo import behaviours
from khepera_emo.config import DOMINANT_NAMES, EMOTION_NAMES, FEELING_NAMES
from khepera_emo.media.log_schemas import METADATA_NAME, STATISTICS_NAME, STEP_TOPICS, TOPICS
from khepera_emo.media.scene import dominant_name


class RecordingError(ValueError):
    """A file that cannot be read as a khepera-emo recording; the message names the file."""


class TruncatedRecordingWarning(UserWarning):
    """A recording ends before its footer (its writer stopped mid-run); only its complete messages are read."""


# ----------------------------------------------------------------------------------------------------------
# Reading.


@dataclasses.dataclass
class Recording:
    """A recorded run as arrays, one row per recorded step (leading axis T).

    Attributes:
        path: the file it was read from.
        metadata: the "khepera-emo" metadata: settings, configs (dicts), versions, git_commit, machine.
        complete: the file was finished (False: truncated; only its complete messages were read).
        step: (T,) step numbers (1-based); time = step × control_dt.
        time: (T,) simulated time, s.
        xy: (T, 2) m; heading: (T,) rad; collision: (T,) bool.
        sensations, feelings, hormones: (T, 8) in FEELING_NAMES order.
        intensities: (T, 4) in EMOTION_NAMES order; dominant: (T,) index, −1 for none.
        emotion_reward: (T,) R_e; reward: (T,) the controller's reinforcement.
        behaviour: (T,) index into BEHAVIOURS; triggered: (T,) bool.
        energy, gained: (T,); dead: (T,) bool.
        wheels: (T, 2) normalised commands; motor_usage: (T,).
        lamp_lit, window_open, bumped: (T, n_lamps) bool.
        triggers: one row per trigger: step, time, cause, cause_name, behaviour, behaviour_name.
        statistics: the period statistics, None in a truncated file.
    """

    path: pathlib.Path
    metadata: dict[str, Any]
    complete: bool
    step: np.ndarray
    time: np.ndarray
    xy: np.ndarray
    heading: np.ndarray
    collision: np.ndarray
    sensations: np.ndarray
    feelings: np.ndarray
    hormones: np.ndarray
    intensities: np.ndarray
    dominant: np.ndarray
    emotion_reward: np.ndarray
    reward: np.ndarray
    behaviour: np.ndarray
    triggered: np.ndarray
    energy: np.ndarray
    gained: np.ndarray
    dead: np.ndarray
    wheels: np.ndarray
    motor_usage: np.ndarray
    lamp_lit: np.ndarray
    window_open: np.ndarray
    bumped: np.ndarray
    triggers: pd.DataFrame
    statistics: pd.DataFrame | None

    def __len__(self) -> int:
        return len(self.step)

    def frame(self) -> pd.DataFrame:
        """One row per step, indexed by step: every array as named columns (dominant and behaviour by name)."""
        columns: dict[str, Any] = {"time": self.time, "x": self.xy[:, 0], "y": self.xy[:, 1], "heading": self.heading}
        columns["collision"] = self.collision
        for prefix, values, names in (
            ("sensation", self.sensations, FEELING_NAMES),
            ("feeling", self.feelings, FEELING_NAMES),
            ("hormone", self.hormones, FEELING_NAMES),
            ("emotion", self.intensities, EMOTION_NAMES),
        ):
            for i, name in enumerate(names):
                columns[f"{prefix}_{name}"] = values[:, i]
        columns["dominant"] = pd.Categorical([dominant_name(int(d)) for d in self.dominant], categories=DOMINANT_NAMES)
        columns["emotion_reward"], columns["reward"] = self.emotion_reward, self.reward
        columns["behaviour"] = pd.Categorical(
            [behaviours.BEHAVIOURS[int(b)] for b in self.behaviour], categories=behaviours.BEHAVIOURS
        )
        columns["triggered"] = self.triggered
        columns["energy"], columns["gained"], columns["dead"] = self.energy, self.gained, self.dead
        columns["wheel_left"], columns["wheel_right"] = self.wheels[:, 0], self.wheels[:, 1]
        columns["motor_usage"] = self.motor_usage
        for name in ("lamp_lit", "window_open", "bumped"):
            values = getattr(self, name)
            for lamp in range(values.shape[1]):
                columns[f"{name}_{lamp}"] = values[:, lamp]
        return pd.DataFrame(columns, index=pd.Index(self.step, name="step"))


_MCAP_MAGIC = b"\x89MCAP0\r\n"


def _scan(path: pathlib.Path) -> tuple[dict[int, Any], dict[str, dict[str, str]], list[Any], bool]:
    """Channels, metadata and messages of an MCAP file, read in order, and whether it was complete.

    A file that stops early (no footer) or whose tail is damaged yields what precedes the damage: a chunk is
    only used whole, so every message returned is complete.
    """
    data = path.read_bytes()
    if not data.startswith(_MCAP_MAGIC):
        raise RecordingError(f"{str(path)!r} is not an MCAP file: it does not start with the MCAP magic bytes")
    channels: dict[int, Any] = {}
    metadata: dict[str, dict[str, str]] = {}
    messages: list[Any] = []
    complete = False
    reader = StreamReader(io.BytesIO(data), validate_crcs=True, record_size_limit=len(data))
    try:
        for record in reader.records:
            if isinstance(record, Message):
                messages.append(record)
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Metadata):
                metadata[record.name] = record.metadata
            elif isinstance(record, Footer):
                complete = True
    except Exception:  # a damaged tail raises struct, zstd, CRC or MCAP errors alike: each ends the good part
        complete = False
    return channels, metadata, messages, complete


def read_recording(path: str | os.PathLike) -> Recording:
    """Reads a recording written by `record`.

    Args:
        path: the .mcap file.

    Returns:
        The run; a truncated file gives the steps whose every per-step message is complete.

    Raises:
        FileNotFoundError: the file does not exist.
        RecordingError: not an MCAP file, not a khepera-emo recording, or no complete step in it.

    Warns:
        TruncatedRecordingWarning: the file ends before its footer (the writer stopped mid-run).
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"recording {str(path)!r} does not exist")
    channels, metadata, messages, complete = _scan(path)
    if not complete and metadata:
        warnings.warn(
            f"recording {str(path)!r} is truncated (its writer stopped mid-run): reading its complete steps only",
            TruncatedRecordingWarning,
            stacklevel=2,
        )
    if METADATA_NAME not in metadata:
        if complete:
            raise RecordingError(
                f"{str(path)!r} is an MCAP file but not a khepera-emo recording (no {METADATA_NAME!r})"
            )
        raise RecordingError(f"recording {str(path)!r} is truncated before its first complete step")
    info = {key: json.loads(value) for key, value in metadata[METADATA_NAME].items()}
    by_topic: dict[str, list[dict[str, Any]]] = {topic: [] for topic in TOPICS}
    for message in messages:
        channel = channels.get(message.channel_id)
        if channel is not None and channel.topic in by_topic:
            by_topic[channel.topic].append(json.loads(message.data))
    n = min(len(by_topic[topic]) for topic in ("/tf", *STEP_TOPICS))
    if n == 0:
        raise RecordingError(f"recording {str(path)!r} holds no complete step")
    dt = float(info["settings"]["control_dt"])
    return _assemble(path, info, complete, {t: by_topic[t][:n] for t in by_topic}, n, dt, metadata)


def _column(messages: list[dict[str, Any]], names: tuple[str, ...], dtype=float) -> np.ndarray:
    return np.array([[m[name] for name in names] for m in messages], dtype=dtype).reshape(len(messages), len(names))


def _assemble(path, info, complete, topics, n, dt, metadata) -> Recording:
    state = topics["/robot/state"]
    step = np.array([m["step"] for m in state], dtype=int)
    for topic in STEP_TOPICS:
        if [m["step"] for m in topics[topic]] != step.tolist():
            raise RecordingError(f"recording {str(path)!r}: topic {topic} is out of step with /robot/state")
    lamps = topics["/lamps"]
    triggers = [m for m in topics["/trigger"] if m["step"] <= step[-1]]
    trigger_table = pd.DataFrame(
        {
            "step": np.array([m["step"] for m in triggers], dtype=int),
            "time": np.array([m["step"] * dt for m in triggers], dtype=float),
            "cause": np.array([m["cause"] for m in triggers], dtype=int),
            "cause_name": [m["cause_name"] for m in triggers],
            "behaviour": np.array([m["behaviour"] for m in triggers], dtype=int),
            "behaviour_name": [m["behaviour_name"] for m in triggers],
        }
    )
    statistics = None
    if STATISTICS_NAME in metadata:
        statistics = pd.read_csv(io.StringIO(metadata[STATISTICS_NAME]["periods_csv"]))
    energy = topics["/energy"]
    wheels = topics["/wheels"]
    return Recording(
        path=path,
        metadata=info,
        complete=complete,
        step=step,
        time=step * dt,
        xy=_column(state, ("x", "y")),
        heading=_column(state, ("heading",))[:, 0],
        collision=_column(state, ("collision",), bool)[:, 0],
        sensations=_column(topics["/sensations"], FEELING_NAMES),
        feelings=_column(topics["/feelings"], FEELING_NAMES),
        hormones=_column(topics["/hormones"], FEELING_NAMES),
        intensities=_column(topics["/emotion/intensities"], EMOTION_NAMES),
        dominant=_column(topics["/emotion/dominant"], ("index",), int)[:, 0],
        emotion_reward=_column(topics["/reinforcement"], ("emotion_reward",))[:, 0],
        reward=_column(topics["/reinforcement"], ("reward",))[:, 0],
        behaviour=_column(topics["/behaviour"], ("index",), int)[:, 0],
        triggered=_column(topics["/behaviour"], ("triggered",), bool)[:, 0],
        energy=_column(energy, ("energy",))[:, 0],
        gained=_column(energy, ("gained",))[:, 0],
        dead=_column(energy, ("dead",), bool)[:, 0],
        wheels=_column(wheels, ("left", "right")),
        motor_usage=_column(wheels, ("motor_usage",))[:, 0],
        lamp_lit=np.array([m["lit"] for m in lamps], dtype=bool),
        window_open=np.array([m["window_open"] for m in lamps], dtype=bool),
        bumped=np.array([m["bumped"] for m in lamps], dtype=bool),
        triggers=trigger_table,
        statistics=statistics,
    )
