"""Dev script: smoothed path lengths of the service against OMPL's BIT* with a
long budget on the same pairs and the same scene (a near-optimal reference).

usage: PYTHONPATH=ipc/python target/py-venv-dev/bin/python tools/dev/ompl_reference.py \
           PREFIX DATA_CSV [PAIRS] [SECONDS] [CACHE_JSON]
The service must be running under PREFIX (`sonnplan serve --graph ... --prefix PREFIX`).
Pairs: the first PAIRS cross-barrier pairs of ur3_ref.pairs (first sample of
trajectory k -> last of k+1, tool on opposite sides of the barrier).
Per pair: the service's FLAG_SMOOTH|FLAG_TIMED path length (rad, joint-space
Euclidean, as `path_length`), BIT* for SECONDS (default 10) with the
path-length objective, then OMPL's simplifier; prints both and their ratio.

BIT* does not depend on the service: with CACHE_JSON its lengths are read
from that file where present (same pair, same budget) and written to it, so
the reference runs once (PREFIX `-` plans nothing and only fills the cache).

The reference's collision check is ur3_ref.Arm (it shares nothing with the
product's code) with the stored edges' 2 mm clearance. Motions are
checked at 0.005 rad joint-space steps (OMPL's discrete motion validator),
not with a bound: the reference may graze between states, which can only
make it shorter, i.e. the ratio reported is not flattered.
"""

import json
import math
import os
import sys

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

sys.path.insert(0, os.path.dirname(__file__))
from ur3_ref import Arm, pairs  # noqa: E402

from sonnplan_ipc import FLAG_SMOOTH, FLAG_TIMED, Client, Status  # noqa: E402

STEP_RAD = 0.005
LOW = [-2 * math.pi, -2 * math.pi, -math.pi, -2 * math.pi, -2 * math.pi, -2 * math.pi]


class Motions(ob.MotionValidator):
    """Straight motions checked at STEP_RAD joint-space steps, all states
    of a motion in one batch."""

    def __init__(self, si, arm):
        super().__init__(si)
        self.arm = arm

    def checkMotion(self, a, b, *rest):
        qa = np.array([a[j] for j in range(6)])
        qb = np.array([b[j] for j in range(6)])
        n = max(1, math.ceil(np.linalg.norm(qb - qa) / STEP_RAD))
        t = np.arange(1, n + 1)[:, None] / n
        q = qa + t * (qb - qa)
        return all(self.arm.free_many(q[i : i + 64]) for i in range(0, n, 64))


def reference(arm, s, g, seconds):
    space = ob.RealVectorStateSpace(6)
    b = ob.RealVectorBounds(6)
    for j in range(6):
        b.setLow(j, LOW[j])
        b.setHigh(j, -LOW[j])
    space.setBounds(b)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda st: arm.free([st[j] for j in range(6)]))
    si = ss.getSpaceInformation()
    mv = Motions(si, arm)
    si.setMotionValidator(mv)
    a, z = space.allocState(), space.allocState()
    for j in range(6):
        a[j], z[j] = s[j], g[j]
    ss.setStartAndGoalStates(a, z)
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    ss.setPlanner(og.BITstar(si))
    if not ss.solve(seconds) or not ss.haveExactSolutionPath():
        return None
    ss.simplifySolution()
    return ss.getSolutionPath().length()


def main():
    ou.setLogLevel(ou.LOG_WARN)
    prefix, data = sys.argv[1], sys.argv[2]
    count = int(sys.argv[3]) if len(sys.argv) > 3 else 20
    seconds = float(sys.argv[4]) if len(sys.argv) > 4 else 10.0
    cache_path = sys.argv[5] if len(sys.argv) > 5 else None
    cache = {}
    if cache_path and os.path.exists(cache_path):
        with open(cache_path) as f:
            cache = json.load(f)
    arm = Arm()
    c = None if prefix == "-" else Client(prefix=prefix)
    ratios, ours, theirs = [], [], []
    for k, (s, g) in enumerate(pairs(data, count, arm)):
        key = json.dumps([s, g, seconds])
        r = None
        if c is not None:
            r = c.plan(s, g, deadline_us=1_000_000, flags=FLAG_SMOOTH | FLAG_TIMED)
            if r.status != Status.OK:
                print(k, r.status.name)
                continue
        if not (arm.free(s) and arm.free(g)):
            print(k, "an end is not free by the reference's check")
            continue
        if key in cache:
            ref = cache[key]
        else:
            ref = reference(arm, s, g, seconds)
            if cache_path:
                cache[key] = ref
                with open(cache_path, "w") as f:
                    json.dump(cache, f)
        if ref is None:
            print(k, "BIT* found no path")
            continue
        if r is None:
            print(f"{k} BIT* {ref:.3f} rad", flush=True)
            continue
        ours.append(r.path_length)
        theirs.append(ref)
        ratios.append(r.path_length / ref)
        print(f"{k} rows {r.n_waypoints} ours {r.path_length:.3f} rad BIT* {ref:.3f} rad ratio {ratios[-1]:.3f}", flush=True)
    if not ratios:
        return
    med = lambda v: float(np.median(v))
    print(f"pairs {len(ratios)}: median ours {med(ours):.3f} rad, BIT* {med(theirs):.3f} rad, "
          f"ratio median {med(ratios):.3f} p90 {np.percentile(ratios, 90):.3f} max {max(ratios):.3f}")


if __name__ == "__main__":
    main()
