"""Dev script: durations of served FLAG_SMOOTH|FLAG_TIMED trajectories against
TOPP-RA (the `toppra` package) on the same waypoints and limits.

usage: PYTHONPATH=ipc/python target/py-venv-dev/bin/python tools/dev/topp_compare.py \
           PREFIX DATA_CSV [PAIRS]
The service must be running under PREFIX (`sonnplan serve --graph ... --prefix PREFIX`).
Pairs: the first PAIRS cross-barrier pairs of ur3_ref.pairs (first sample of
trajectory k -> last of k+1, as `sonnplan bench --data`, tool on opposite
sides of the barrier). TOPP-RA runs along a cubic spline through the served
waypoints (chord-length knots, zero end velocities) with the URDF velocity
limits and the robot.toml accelerations, without stopping at waypoints.
Prints per-pair rows and the medians, and the service's compute p50/p99.
"""

import os
import sys

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

from sonnplan_ipc import FLAG_SMOOTH, FLAG_TIMED, Client, Status

sys.path.insert(0, os.path.dirname(__file__))
from ur3_ref import Arm, pairs  # noqa: E402

V = np.array([2.16, 2.16, 3.15, 3.2, 3.2, 3.2])
A = np.array([5.0] * 6)


def topp(way):
    way = np.array(way, dtype=float)
    # Drop repeated rows (stops): a spline needs distinct knots.
    keep = [0] + [i for i in range(1, len(way)) if np.linalg.norm(way[i] - way[i - 1]) > 1e-9]
    way = way[keep]
    if len(way) == 2:
        way = np.array([way[0], 0.5 * (way[0] + way[1]), way[1]])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(way, axis=0), axis=1))])
    s /= s[-1]
    path = ta.SplineInterpolator(s, way, bc_type="clamped")
    pc_v = constraint.JointVelocityConstraint(V)
    pc_a = constraint.JointAccelerationConstraint(A)
    inst = algo.TOPPRA([pc_v, pc_a], path, parametrizer="ParametrizeConstAccel", gridpoints=np.linspace(0, 1, 1001))
    jnt = inst.compute_trajectory(0, 0)
    return None if jnt is None else jnt.duration


def main():
    prefix, data = sys.argv[1], sys.argv[2]
    count = int(sys.argv[3]) if len(sys.argv) > 3 else 20
    c = Client(prefix=prefix)
    ratios, ours, theirs, lengths, compute = [], [], [], [], []
    for k, (s, g) in enumerate(pairs(data, count, Arm())):
        r = c.plan(s, g, deadline_us=1_000_000, flags=FLAG_SMOOTH | FLAG_TIMED)
        if r.status != Status.OK or not r.timed:
            print(k, r.status.name)
            continue
        d = r.duration
        t = topp(r.waypoints)
        compute.append(r.compute_ns / 1e3)
        lengths.append(r.path_length)
        if t is None:
            print(k, "toppra failed")
            continue
        ours.append(d)
        theirs.append(t)
        ratios.append(d / t)
        print(f"{k} rows {r.n_waypoints} length {r.path_length:.3f} ours {d:.3f} s toppra {t:.3f} s ratio {d / t:.3f}")
    med = lambda v: float(np.median(v))
    print(f"pairs {len(ratios)}: median ours {med(ours):.3f} s, toppra {med(theirs):.3f} s, "
          f"ratio median {med(ratios):.3f} max {max(ratios):.3f}; median length {med(lengths):.3f} rad")
    print(f"compute p50 {np.percentile(compute, 50):.0f} us p99 {np.percentile(compute, 99):.0f} us")


if __name__ == "__main__":
    main()
