"""Pioneer 3-AT kinematics as a differential drive (READING.md).

One implementation, compiled twice: ``differential_drive`` is plain Python (the
oracles call it) and ``differential_drive_jit`` is the same source compiled by
Numba for the engine, so the physics is never written twice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba

from roadevo._jit import SERIAL


@dataclass(frozen=True)
class RobotParams:
    """Fixed settings of the simulated robot."""

    max_wheel_speed_mm_s: float = 300.0
    """S_max of the paper: |wheel speed| limit, mm/s."""
    track_m: float = 0.40
    """Effective distance between left and right wheels (Pioneer 3-AT wheel centres ±0.197 m)."""
    step_s: float = 0.2
    """Simulated time per control step (= the CTRNN's ΔT)."""
    body_radius_m: float = 0.30
    """Radius of the disc the robot is drawn as (pictures only)."""


def differential_drive(x, y, heading, s_left_mm_s, s_right_mm_s, track_m, step_s):
    """Pose after ``step_s`` seconds at constant wheel speeds: the exact arc of a unicycle with
    v = (S_l + S_r) / 2 and ω = (S_r − S_l) / track."""
    v = 0.0005 * (s_left_mm_s + s_right_mm_s)  # mm/s -> m/s, halved
    omega = 0.001 * (s_right_mm_s - s_left_mm_s) / track_m
    turn = omega * step_s
    if abs(turn) < 1e-9:
        # straight-line limit of the arc, with the half-turn correction keeping it second-order exact
        mid = heading + 0.5 * turn
        return x + v * step_s * math.cos(mid), y + v * step_s * math.sin(mid), heading + turn
    r = v / omega
    return (
        x + r * (math.sin(heading + turn) - math.sin(heading)),
        y - r * (math.cos(heading + turn) - math.cos(heading)),
        heading + turn,
    )


differential_drive_jit = numba.njit(inline="always", **SERIAL)(differential_drive)
