"""The timing model of a timed plan (FLAG_TIMED), from `times` alone.

Between waypoint i and i+1 the motion is the straight joint-space segment,
rest to rest, with the minimum-jerk (quintic) time scaling
s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = (t - times[i]) / (times[i+1] - times[i]),
q(t) = q_i + s(tau) (q_{i+1} - q_i). Peaks per joint: |qd| = 1.875 |dq| / T,
|qdd| = 5.7735 |dq| / T^2, jerk 60 |dq| / T^3. Mirrors sonnplan_ipc::trajectory (Rust).
"""

from __future__ import annotations

import bisect
from typing import Sequence


def scaling(tau: float) -> tuple[float, float, float]:
    """s, ds/dtau, d2s/dtau2 of the quintic rest-to-rest scaling at tau in [0, 1]."""
    t2 = tau * tau
    t3 = t2 * tau
    s = t3 * (10.0 - 15.0 * tau + 6.0 * t2)
    ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2)
    dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2)
    return s, ds, dds


def sample(
    waypoints: Sequence[Sequence[float]], times: Sequence[float], t: float
) -> tuple[list[float], list[float], list[float]]:
    """Position, velocity and acceleration at t (s from the start).

    Before the start: the start at rest; after the end: the goal at rest.
    """
    if len(waypoints) == 0 or len(times) != len(waypoints):
        raise ValueError(f"{len(waypoints)} waypoints but {len(times)} times")
    dof = len(waypoints[0])
    if t <= times[0] or len(waypoints) == 1:
        return list(waypoints[0]), [0.0] * dof, [0.0] * dof
    if t >= times[-1]:
        return list(waypoints[-1]), [0.0] * dof, [0.0] * dof
    i = bisect.bisect_right(times, t) - 1
    a, b = waypoints[i], waypoints[i + 1]
    T = times[i + 1] - times[i]
    if T <= 0.0:  # a zero-length step: already at b
        return list(b), [0.0] * dof, [0.0] * dof
    s, ds, dds = scaling((t - times[i]) / T)
    d = [b[j] - a[j] for j in range(dof)]
    return (
        [a[j] + s * d[j] for j in range(dof)],
        [ds / T * d[j] for j in range(dof)],
        [dds / (T * T) * d[j] for j in range(dof)],
    )
