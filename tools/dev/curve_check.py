"""Dev script: the executed curves of served FLAG_SMOOTH|FLAG_TIMED answers,
sampled at 1 kHz through the Python client (`PlanResult.sample`), against
the limits and the scene, with this folder's own collision check.

usage: PYTHONPATH=ipc/python target/py-venv-dev/bin/python tools/dev/curve_check.py \
           PREFIX DATA_CSV [PAIRS]
The service must be running under PREFIX (`sonnplan serve --graph ... --prefix PREFIX`).
Pairs: the first PAIRS cross-barrier pairs of ur3_ref.pairs. Per answer:
every 1 ms sample's position against ur3_ref.Arm (DH kinematics, sphere-
covered capsules, the scene's boxes; shares nothing with the product) with
no clearance (a collision) and with 1 mm (what the blends' bound keeps), and
its velocity and acceleration against the URDF / robot.toml limits (the
same as topp_compare.py). Prints the counts.
"""

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import ur3_ref  # noqa: E402
from ur3_ref import Arm, pairs  # noqa: E402

from sonnplan_ipc import FLAG_SMOOTH, FLAG_TIMED, Client, Status  # noqa: E402

V = np.array([2.16, 2.16, 3.15, 3.2, 3.2, 3.2])
A = np.array([5.0] * 6)


def main():
    prefix, data = sys.argv[1], sys.argv[2]
    count = int(sys.argv[3]) if len(sys.argv) > 3 else 100
    arm = Arm()
    c = Client(prefix=prefix)
    answers = colliding = within_1mm = over_v = over_a = samples = not_timed = 0
    for s, g in pairs(data, count, arm):
        r = c.plan(s, g, deadline_us=1_000_000, flags=FLAG_SMOOTH | FLAG_TIMED)
        if r.status != Status.OK:
            continue
        if not r.timed:
            not_timed += 1
            continue
        answers += 1
        d = r.duration
        ts = np.append(np.arange(0.0, d, 1e-3), d)
        q, qd, qdd = (np.array(x) for x in zip(*(r.sample(t) for t in ts)))
        samples += len(ts)
        over_v += int((np.abs(qd) > V * (1 + 1e-6)).any(axis=1).sum())
        over_a += int((np.abs(qdd) > A * (1 + 1e-6)).any(axis=1).sum())
        ur3_ref.MARGIN = 0.0
        hit = not all(arm.free_many(q[i : i + 256]) for i in range(0, len(q), 256))
        ur3_ref.MARGIN = 0.001
        near = not all(arm.free_many(q[i : i + 256]) for i in range(0, len(q), 256))
        colliding += int(hit)
        within_1mm += int(near)
    print(f"answers {answers} (untimed {not_timed}), samples {samples}: colliding {colliding}, "
          f"within 1 mm {within_1mm}, samples over velocity {over_v}, over acceleration {over_a}")


if __name__ == "__main__":
    main()
