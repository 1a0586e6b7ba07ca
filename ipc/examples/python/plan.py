"""Smallest Python controller: plan once, print the path.

usage: python3 plan.py PREFIX START_CSV GOAL_CSV   (e.g. sonnplan/ 0,0 0.5,0)
"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "python"))

from sonnplan_ipc import Client, Status  # noqa: E402

prefix, start, goal = sys.argv[1], sys.argv[2], sys.argv[3]
c = Client(prefix=prefix)
r = c.plan([float(x) for x in start.split(",")], [float(x) for x in goal.split(",")], timeout_s=5.0)
print(r.status.name, len(r.waypoints), f"{r.graph_version:#x}")
for q in r.waypoints:
    print(" ".join(f"{x:.4f}" for x in q))
sys.exit(0 if r.status == Status.OK else 1)
