"""Random streams (SPEC §2): every robot's streams are spawned from one `SeedSequence(seed)`, by robot and stream.

Robot r's stream s is `SeedSequence(seed, spawn_key=(r, s))`: it depends only on (seed, robot, stream), never on
which robots share a batch, a worker or a backend. The world draws from stream `WORLD_STREAM` (start poses,
sensor and motor noise), the agent from `AGENT_STREAM` (initial weights, then Boltzmann draws). This module is
the ground floor: it imports nothing of the package, and the world, the controller and the Q-networks use it.
"""

from __future__ import annotations

import ctypes
from collections.abc import Iterable

import numba
import numpy as np

WORLD_STREAM = 0
AGENT_STREAM = 1


def robot_seed_sequence(seed: int | None, robot: int, stream: int) -> np.random.SeedSequence:
    """The seed of one random stream of one robot.

    Args:
        seed: the experiment's seed; None draws fresh entropy.
        robot: the robot's global index (robot 0 is `make_env(seed=seed)`).
        stream: `WORLD_STREAM` or `AGENT_STREAM`.

    Raises:
        ValueError: a seed that is not a non-negative integer or None.
    """
    if seed is not None and (not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0):
        raise ValueError(f"seed={seed!r}: expected a non-negative integer or None")
    return np.random.SeedSequence(seed, spawn_key=(int(robot), int(stream)))


def _generators(seed: int | None, robots: Iterable[int], stream: int) -> list[np.random.Generator]:
    return [np.random.Generator(np.random.PCG64(robot_seed_sequence(seed, r, stream))) for r in robots]


def world_generators(seed: int | None, robots: Iterable[int]) -> list[np.random.Generator]:
    """One world generator per robot (start poses, sensor and motor noise)."""
    return _generators(seed, robots, WORLD_STREAM)


def agent_generators(seed: int | None, robots: Iterable[int]) -> list[np.random.Generator]:
    """One agent generator per robot (initial weights, then Boltzmann draws)."""
    return _generators(seed, robots, AGENT_STREAM)


# Drawing every robot's noise of a step with one Generator.random call per robot costs more than the draws: a compiled
# loop calls PCG64's own C function for the next double on each robot's state instead (numpy's documented ctypes
# interface to its bit generators), the very function Generator.random calls, so the values and the generators'
# states afterwards are the same, bit for bit (tests/test_seeding.py). The function comes in as an argument, not as a
# global of the kernel, so that the kernel can be cached (a global function's address would be baked into it).
_NEXT_DOUBLE = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.c_void_p)(
    ctypes.cast(np.random.PCG64(0).ctypes.next_double, ctypes.c_void_p).value
)


@numba.njit(cache=True, nogil=True)
def _fill_uniform(next_double, states, rows, out):  # pragma: no cover - compiled
    for k in range(rows.shape[0]):
        for j in range(out.shape[1]):
            out[rows[k], j] = next_double(states[k])


def fill_uniform(generators: list[np.random.Generator], rows: np.ndarray, out: np.ndarray) -> None:
    """Fills row r of `out` with generator r's next U(0, 1) draws, for each r in `rows`: what
    ``generators[r].random(out=out[r])`` does, in one compiled loop where every listed generator is a PCG64.

    Args:
        generators: one generator per row of `out` (alive for the call: the loop reads their states in place).
        rows: the rows to fill (indices into `generators` and `out`).
        out: (N, k) float64, C-contiguous; the listed rows are overwritten.
    """
    bits = [generators[r].bit_generator for r in rows]
    if not all(type(b) is np.random.PCG64 for b in bits):  # another bit generator: its own calls
        for r in rows:
            generators[r].random(out=out[r])
        return
    states = np.fromiter((b.ctypes.state_address for b in bits), np.uint64, len(bits))
    _fill_uniform(_NEXT_DOUBLE, states, np.asarray(rows, dtype=np.intp), out)
