"""The simulated arena: true motion, collisions, and what the MR32 board would report.

The world keeps two poses on purpose: the *true* one, moved with the true
(randomly mis-sized) wheel geometry and per-step slip, and the board's
*odometry*, integrated every ``physics_ms`` from encoder tick deltas with the
nominal geometry, exactly as the real firmware does.  Their difference is
the odometry drift the behaviours must live with.  Every random effect comes
from one numpy ``Generator(PCG64(seed))`` stream, so a run is repeatable from its
seed.  A compiled wheel draws that stream with ``pathfinder.sim._normals``, a C
copy of numpy's PCG64 and ziggurat that gives the same numbers without importing
numpy (≈ 45 ms of a ``pathfinder run`` process); without it, numpy draws them.
"""

from __future__ import annotations

import math
from dataclasses import make_dataclass
from typing import Any, Protocol

from pathfinder.config import FULL_SPEED, SimConfig
from pathfinder.maze.model import Maze
from pathfinder.robots.mr32 import SENSOR_RECORD
from pathfinder.sim.raycast import WallGrid
from pathfinder.sim.sensors import GroundSensors, IRSensors
from pathfinder.sim.wanderer import Wanderer
from pathfinder.types import Cell, Pose, wrap_angle

try:  # built into a compiled wheel by hatch_build.py from _normals.c
    from pathfinder.sim._normals import PCG64Generator
except ImportError:  # not built here: numpy draws the same numbers (NumpySource)
    PCG64Generator = None

_BLOCK = 4096  # normals drawn per call; only speed depends on it
_PI = math.pi
_TAU = math.tau


# One cycle's raw sensor values, in the units and order of the link's SENSORS record
# (status and battery are the board's, not the world's, so the robot adds them).
SensorReadings = make_dataclass(
    "SensorReadings",
    [(name, int) for name in SENSOR_RECORD if name not in ("status", "battery_dv")],
    frozen=True,
    slots=True,
)


class RandomSource(Protocol):
    """The two draws the simulator makes from numpy's ``Generator(PCG64(seed))``."""

    def standard_normal_block(self, n: int) -> list[float]: ...

    def integers(self, low: int, high: int) -> int: ...


class NumpySource:
    """numpy's own generator: what every install without the C module draws from."""

    def __init__(self, seed: int) -> None:
        import numpy as np  # here, not at the top: a compiled run never needs it

        self._rng = np.random.Generator(np.random.PCG64(seed))

    def standard_normal_block(self, n: int) -> list[float]:
        return self._rng.standard_normal(n).tolist()

    def integers(self, low: int, high: int) -> int:
        return int(self._rng.integers(low, high))


# SeedSequence's and PCG64's constants (numpy/random/bit_generator.pyx, src/pcg64/pcg64.h).
_M32 = 0xFFFFFFFF
_M64 = 0xFFFFFFFFFFFFFFFF
_M128 = (1 << 128) - 1
_INIT_A, _MULT_A = 0x43B0D7E5, 0x931E8875
_INIT_B, _MULT_B = 0x8B51F9DD, 0x58F38DED
_MIX_MULT_L, _MIX_MULT_R = 0xCA01F9DD, 0x4973F715
_POOL_SIZE = 4
_PCG_MULTIPLIER = (2549297995355413924 << 64) + 4865540595714422341


def _hashmix(value: int, hash_const: int) -> tuple[int, int]:
    """SeedSequence's hashmix: the mixed word and the next hash constant."""
    value ^= hash_const
    hash_const = (hash_const * _MULT_A) & _M32
    value = (value * hash_const) & _M32
    return value ^ (value >> 16), hash_const


def _mix(x: int, y: int) -> int:
    result = (_MIX_MULT_L * x - _MIX_MULT_R * y) & _M32
    return result ^ (result >> 16)


def pcg64_state(seed: int) -> tuple[int, int]:
    """The 128-bit LCG state and increment that numpy's ``PCG64(seed)`` starts from.

    numpy turns an int seed into state through ``SeedSequence(seed)``: the seed's
    32-bit words (lowest first) hashed into a 4-word pool, ``generate_state(4,
    np.uint64)`` drawn from the pool, and PCG64's set-seed on the first two words
    as the state and the last two as the stream.  This is that, step for step
    (numpy/random/bit_generator.pyx and src/pcg64/pcg64.c, BSD-3); it equals
    ``PCG64(seed).state["state"]``'s ``state`` and ``inc``.
    """
    if seed < 0:
        raise ValueError(f"seed must be a non-negative integer, not {seed}")
    entropy = [0] if seed == 0 else []
    while seed:
        entropy.append(seed & _M32)
        seed >>= 32
    pool = [0] * _POOL_SIZE
    hash_const = _INIT_A
    for i in range(_POOL_SIZE):
        pool[i], hash_const = _hashmix(entropy[i] if i < len(entropy) else 0, hash_const)
    for i_src in range(_POOL_SIZE):
        for i_dst in range(_POOL_SIZE):
            if i_src != i_dst:
                mixed, hash_const = _hashmix(pool[i_src], hash_const)
                pool[i_dst] = _mix(pool[i_dst], mixed)
    for i_src in range(_POOL_SIZE, len(entropy)):
        for i_dst in range(_POOL_SIZE):
            mixed, hash_const = _hashmix(entropy[i_src], hash_const)
            pool[i_dst] = _mix(pool[i_dst], mixed)
    words: list[int] = []
    hash_const = _INIT_B
    for i in range(2 * 4):  # generate_state(4, uint64): 8 words, paired little-endian
        value = pool[i % _POOL_SIZE] ^ hash_const
        hash_const = (hash_const * _MULT_B) & _M32
        value = (value * hash_const) & _M32
        words.append(value ^ (value >> 16))
    seed_words = [words[2 * k] | (words[2 * k + 1] << 32) for k in range(4)]
    initstate = (seed_words[0] << 64) | seed_words[1]
    inc = (((seed_words[2] << 64) | seed_words[3]) << 1 | 1) & _M128
    # srandom: one LCG step from state 0 (which leaves ``inc``), add the seed, one more step
    state = ((inc + initstate) * _PCG_MULTIPLIER + inc) & _M128
    return state, inc


def random_source(seed: int) -> RandomSource:
    """numpy's ``Generator(PCG64(seed))``: the C copy where it was built, else numpy."""
    if PCG64Generator is None:
        return NumpySource(seed)
    state, inc = pcg64_state(seed)
    return PCG64Generator(state >> 64, state & _M64, inc >> 64, inc & _M64)


class NormalStream:
    """Standard normals from one seeded generator, fetched a block at a time."""

    def __init__(self, source: RandomSource) -> None:
        self.source = source
        self._buf: list[float] = []
        self._i = 0

    def take(self, n: int) -> list[float]:
        if self._i + n > len(self._buf):
            self._buf = self._buf[self._i :] + self.source.standard_normal_block(_BLOCK)
            self._i = 0
        i = self._i
        self._i = i + n
        return self._buf[i : i + n]


class World:
    """One maze, one robot, one seed; ``step`` moves it one application cycle."""

    def __init__(self, maze: Maze, config: SimConfig, seed: int) -> None:
        self.maze = maze
        self.config = config
        self.seed = seed
        self.rng = random_source(seed)
        self.normals = NormalStream(self.rng)
        self.grid = WallGrid(maze, config.arena)
        rc, nz = config.robot, config.noise
        self._substeps = rc.cycle_ms // rc.physics_ms
        self._dt = rc.physics_ms / 1000.0
        # Same time constant as CiberRato's lag over motor_model_ms, at our sub-step.
        ratio = rc.physics_ms / rc.motor_model_ms
        self._lag = rc.motor_lag**ratio
        # Noise scaled so the travelled distance diffuses as fast as under the
        # per-motor_model_ms rule (a noise kick persists 1/(1-lag) steps).
        self._motor_sigma = nz.motor_sigma * (1 - self._lag) / (1 - rc.motor_lag) / math.sqrt(ratio)
        self._slip = nz.slip_sigma
        d_left, d_right, base = self.normals.take(3)
        self.true_wheel_diameters = (
            rc.wheel_diameter_m * (1 + nz.wheel_diameter_sigma * d_left),
            rc.wheel_diameter_m * (1 + nz.wheel_diameter_sigma * d_right),
        )
        self.true_wheel_base_m = rc.wheel_base_m * (1 + nz.wheel_base_sigma * base)
        # Wheel turn per step for a surface speed, in encoder ticks and true metres.
        self._ticks_per_m = rc.ticks_per_rev / (math.pi * rc.wheel_diameter_m)
        self._true_per_nominal = (
            self.true_wheel_diameters[0] / rc.wheel_diameter_m,
            self.true_wheel_diameters[1] / rc.wheel_diameter_m,
        )
        self._m_per_tick = 1.0 / self._ticks_per_m
        self._vmax = rc.max_speed_mps / FULL_SPEED
        self._radius = rc.body_radius_m
        self.ir = IRSensors(config, self.grid, self.normals)
        self.wanderers = _wanderers(maze, config, seed)
        self.ground = GroundSensors(maze, config, self.normals)

        cell = config.arena.cell_m
        self._x, self._y = config.arena.centre(maze.start)
        self._theta = maze.heading.angle
        if self.grid.overlaps_circle(self._x, self._y, self._radius):
            raise ValueError(
                f"{maze.name}: a robot of radius {self._radius} m does not fit in start cell "
                f"{maze.start} with cell_m {cell} and "
                f"wall_thickness_m {config.arena.wall_thickness_m}"
            )
        self._out_l = self._out_r = 0.0  # motor outputs, as nominal surface speed m/s
        self._wheel_l = self._wheel_r = 0.0  # wheel angle in ticks (float)
        self._ticks_l = self._ticks_r = 0
        self._ox = self._oy = self._oth = 0.0  # the board's odometry
        self._blocked = False
        self.collisions = 0
        self.t_ms = 0
        self.distance_travelled_m = 0.0
        grid = self.grid
        # What ``advance`` reads every cycle and never changes, in one tuple: one unpacking
        # instead of a score of attribute look-ups per cycle.  ``wall_t`` is for
        # overlaps_circle's fast path, inlined there: the body inside one cell's interior.
        self._constants = (
            self._lag,
            1.0 - self._lag,
            self._motor_sigma,
            self._slip,
            self._dt,
            self._vmax,
            self._ticks_per_m,
            self._m_per_tick,
            *self._true_per_nominal,
            self.true_wheel_base_m,
            self._radius,
            grid.overlaps_circle,
            grid.cell_m,
            grid.half,
            2 * grid.half,
            rc.wheel_base_m,
            rc.physics_ms,
        )

    # -- state ---------------------------------------------------------------

    @property
    def true_pose(self) -> Pose:
        return Pose(self._x, self._y, wrap_angle(self._theta))

    @property
    def true_cell(self) -> Cell:
        cx, cy = self.config.arena.cell_of(self._x, self._y)
        return (min(max(cx, 0), self.maze.width - 1), min(max(cy, 0), self.maze.height - 1))

    @property
    def odometry_pose(self) -> Pose:
        """The board's odometry in its boot frame, before integer rounding."""
        return Pose(self._ox, self._oy, self._oth)

    @property
    def blocked(self) -> bool:
        """True when the last physics step was stopped by a wall."""
        return self._blocked

    def reset_odometry(self) -> None:
        self._ox = self._oy = self._oth = 0.0

    def teleport(self, pose: Pose) -> None:
        """Put the robot somewhere else (test set-ups, dashboard); odometry is not told."""
        if self.grid.overlaps_circle(pose.x, pose.y, self._radius):
            raise ValueError(f"pose {pose} puts the robot body inside a wall")
        self._x, self._y, self._theta = pose.x, pose.y, pose.theta

    # -- motion --------------------------------------------------------------

    def step(self, left_cmd: float, right_cmd: float) -> None:
        """Advance one application cycle (``cycle_ms``) with these wheel speed targets."""
        self.advance(left_cmd, right_cmd, self._substeps)

    def advance(self, left_cmd: float, right_cmd: float, substeps: int) -> None:
        """Advance ``substeps`` physics steps of ``physics_ms`` each."""
        if self.wanderers:
            self._walk(substeps)
        (
            lag, keep, sig, slip, dt, vmax, tpm, mpt, kl, kr,
            base, radius, overlaps, cell_m, half, wall_t, nominal_base, physics_ms,
        ) = self._constants  # fmt: skip
        # max(-full, min(full, cmd)) spelt as comparisons (the same result, NaN included)
        full = FULL_SPEED
        left = left_cmd if left_cmd < full else full
        right = right_cmd if right_cmd < full else full
        in_l = (left if left > -full else -full) * vmax * keep
        in_r = (right if right > -full else -full) * vmax * keep
        blocked, collisions, travelled = self._blocked, self.collisions, self.distance_travelled_m
        out_l, out_r = self._out_l, self._out_r
        x, y, th = self._x, self._y, self._theta
        ox, oy, oth = self._ox, self._oy, self._oth
        wl, wr, tl, tr = self._wheel_l, self._wheel_r, self._ticks_l, self._ticks_r
        cos, sin, floor = math.cos, math.sin, math.floor
        wanderers = self.wanderers
        noise = iter(self.normals.take(4 * substeps))
        for n1, n2, n3, n4 in zip(noise, noise, noise, noise, strict=True):
            out_l = (in_l + lag * out_l) * (1.0 + sig * n1)
            out_r = (in_r + lag * out_r) * (1.0 + sig * n2)
            # Encoders: the wheels turn whatever the body does.
            sl = out_l * dt
            sr = out_r * dt
            wl += sl * tpm
            wr += sr * tpm
            nl, nr = floor(wl), floor(wr)
            # The board's odometry, from tick deltas and nominal geometry.
            el, er = (nl - tl) * mpt, (nr - tr) * mpt
            tl, tr = nl, nr
            if el or er:
                dth = (er - el) / nominal_base
                lin = (el + er) * 0.5
                mid = oth + dth * 0.5
                ox += lin * cos(mid)
                oy += lin * sin(mid)
                oth += dth
                if oth > _PI:
                    oth -= _TAU
                elif oth < -_PI:
                    oth += _TAU
            # True motion: true wheel sizes, slip, and walls.
            gl = sl * kl * (1.0 + slip * n3)
            gr = sr * kr * (1.0 + slip * n4)
            dth = (gr - gl) / base
            lin = (gl + gr) * 0.5
            mid = th + dth * 0.5
            nx = x + lin * cos(mid)
            ny = y + lin * sin(mid)
            th += dth
            if th > _PI:
                th -= _TAU
            elif th < -_PI:
                th += _TAU
            u = nx + half
            lu = u - floor(u / cell_m) * cell_m
            if lu - radius >= wall_t and lu + radius <= cell_m:
                v = ny + half
                lv = v - floor(v / cell_m) * cell_m
                free = (lv - radius >= wall_t and lv + radius <= cell_m) or not overlaps(
                    nx, ny, radius
                )
            else:
                free = not overlaps(nx, ny, radius)
            if free and wanderers:
                free = not any(w.overlaps(nx, ny, radius) for w in wanderers)
            if free:
                x, y = nx, ny
                travelled += abs(lin)
                blocked = False
            elif not blocked:
                collisions += 1
                blocked = True
        self._blocked, self.collisions, self.distance_travelled_m = blocked, collisions, travelled
        self._out_l, self._out_r = out_l, out_r
        self._x, self._y, self._theta = x, y, th
        self._ox, self._oy, self._oth = ox, oy, oth
        self._wheel_l, self._wheel_r, self._ticks_l, self._ticks_r = wl, wr, tl, tr
        self.t_ms += substeps * physics_ms

    def _walk(self, substeps: int) -> None:
        dt = substeps * self._dt
        for w in self.wanderers:
            w.advance(dt, self._x, self._y, self._radius)

    # -- sensors -------------------------------------------------------------

    def read_sensors(self) -> Any:  # a SensorReadings (made at run time: no static type)
        return SensorReadings(*self.sensor_values())

    def sensor_values(self) -> tuple[int, ...]:
        """``read_sensors`` as a plain tuple in the record's order (no object per cycle)."""
        x, y, th = self._x, self._y, self._theta
        c, s = math.cos(th), math.sin(th)
        left, front, right = self.ir.read(x, y, c, s, self.wanderers)
        return (
            self.t_ms,
            left,
            front,
            right,
            self.ground.read(x, y, c, s),
            round(self._ox * 1000.0),
            round(self._oy * 1000.0),
            round(self._oth * 1000.0),
            self._ticks_l,
            self._ticks_r,
        )


def _wanderers(maze: Maze, config: SimConfig, seed: int) -> list[Wanderer]:
    """``config.wanderers`` obstacles, set off from the cells farthest from the start.

    Each has its own generator (seeded from the world's seed), so the world's
    noise stream is the same with wanderers as without.
    """
    if not config.wanderers:
        return []
    far = sorted(maze.distances_from([maze.start]).items(), key=lambda kv: (-kv[1], kv[0]))
    cells = [c for c, _d in far if c != maze.start and c not in maze.targets] or [maze.start]
    return [
        Wanderer(
            maze,
            config.arena,
            cells[i % len(cells)],
            radius_m=config.wanderer_radius_m,
            speed_mps=config.wanderer_speed_mps,
            seed=seed * 1000 + i,
        )
        for i in range(config.wanderers)
    ]
