"""The timing model of a timed plan (FLAG_TIMED): linear segments with parabolic blends.

Waypoint i has a time t_i = times[i] and a blend duration b_i = blends[i].
Segment i moves at the constant velocity v_i = (q_{i+1} - q_i) / (t_{i+1} - t_i)
(0 when the times are equal); v_{-1} = v_{n-1} = 0 (at rest before and after).
For |t - t_i| <= b_i / 2 every joint changes from v_{i-1} to v_i at constant
acceleration (v_i - v_{i-1}) / b_i:

    q(t) = q_i + v_{i-1} (t - t_i) + 0.5 (v_i - v_{i-1}) / b_i (t - t_i + b_i/2)^2

and between blends q(t) = q_i + v_i (t - t_i). The motion starts at rest at
q_0 at t = 0 (= t_0 - b_0/2) and ends at rest at q_{n-1} at the duration
t_{n-1} + b_{n-1}/2. Mirrors sonnplan_ipc::trajectory (Rust), in the same
double-precision arithmetic.
"""

from __future__ import annotations

import bisect
from typing import Sequence


def duration(times: Sequence[float], blends: Sequence[float]) -> float:
    """End of the last blend (s)."""
    return times[-1] + blends[-1] / 2.0


def _velocity(
    waypoints: Sequence[Sequence[float]], times: Sequence[float], i: int, j: int
) -> float:
    if i < 0 or i + 1 >= len(waypoints):
        return 0.0
    dt = times[i + 1] - times[i]
    if dt <= 0.0:
        return 0.0
    return (waypoints[i + 1][j] - waypoints[i][j]) / dt


def sample(
    waypoints: Sequence[Sequence[float]],
    times: Sequence[float],
    blends: Sequence[float],
    t: float,
) -> tuple[list[float], list[float], list[float]]:
    """Position, velocity and acceleration at t (s from the start).

    Before the start: the start at rest; from the end on: the goal at rest.
    """
    n = len(waypoints)
    if n == 0 or len(times) != n or len(blends) != n:
        raise ValueError(f"{n} waypoints, {len(times)} times and {len(blends)} blends")
    dof = len(waypoints[0])
    zero = [0.0] * dof
    if t <= 0.0:
        return list(waypoints[0]), zero, list(zero)
    if t >= duration(times, blends):
        return list(waypoints[-1]), zero, list(zero)
    i = max(bisect.bisect_right(times, t), 1) - 1
    k = None
    if t <= times[i] + blends[i] / 2.0:
        k = i
    elif i + 1 < n and t >= times[i + 1] - blends[i + 1] / 2.0:
        k = i + 1
    if k is None:
        v = [_velocity(waypoints, times, i, j) for j in range(dof)]
        return [waypoints[i][j] + v[j] * (t - times[i]) for j in range(dof)], v, list(zero)
    tk, b = times[k], blends[k]
    s = t - tk + b / 2.0
    q, qd, qdd = [], [], []
    for j in range(dof):
        v0 = _velocity(waypoints, times, k - 1, j)
        v1 = _velocity(waypoints, times, k, j)
        a = (v1 - v0) / b if b > 0.0 else 0.0
        q.append(waypoints[k][j] + v0 * (t - tk) + 0.5 * a * s * s)
        qd.append(v0 + a * s)
        qdd.append(a)
    return q, qd, qdd
