"""Smallest Python controller: plan once, print the path; with --timed, ask
for a smoothed, timed trajectory, sample it at 500 Hz as a controller would
and check it against the joint limits.

usage: python3 plan.py PREFIX START_CSV GOAL_CSV [--timed] [--box cx,cy,cz,hx,hy,hz]
       (pip install ./ipc/python first; e.g. plan.py sonnplan/ 0,0 0.5,0)

Velocity limits come from configs/ur3.urdf, acceleration limits from
configs/robot.toml [dynamics] max_acceleration (skipped with a message if absent).
Exit: 0 OK (and within limits), 1 refused or a limit exceeded.
"""

from __future__ import annotations

import argparse
import os
import sys
import tomllib
import xml.etree.ElementTree as ET

from sonnplan_ipc import FLAG_SMOOTH, FLAG_TIMED, Box, Client, Status
from sonnplan_ipc.__main__ import joint_list_args

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..")
RATE_HZ = 500.0


def velocity_limits(urdf: str) -> list[float]:
    """Joint velocity limits (rad/s) of the revolute joints, in URDF order."""
    joints = ET.parse(urdf).getroot().iter("joint")
    return [
        float(j.find("limit").get("velocity"))
        for j in joints
        if j.get("type") in ("revolute", "continuous") and j.find("limit") is not None
    ]


def acceleration_limits(robot_toml: str) -> list[float] | None:
    with open(robot_toml, "rb") as f:
        return tomllib.load(f).get("dynamics", {}).get("max_acceleration")


def check_trajectory(r, vmax: list[float], amax: list[float] | None) -> bool:
    """Samples r at RATE_HZ from 0 to its duration; True if within limits."""
    end = r.duration
    n = int(end * RATE_HZ) + 1
    worst_v = worst_a = 0.0
    for k in range(n + 1):
        _, qd, qdd = r.sample(min(k / RATE_HZ, end))
        worst_v = max(worst_v, max(abs(v) / vmax[j] for j, v in enumerate(qd)))
        if amax:
            worst_a = max(worst_a, max(abs(a) / amax[j] for j, a in enumerate(qdd)))
    print(f"trajectory: {end:.3f} s, {n + 1} samples at {RATE_HZ:.0f} Hz, "
          f"peak |qd|/limit {worst_v:.3f}" + (f", peak |qdd|/limit {worst_a:.3f}" if amax else ""))
    if not amax:
        print("configs/robot.toml has no [dynamics] max_acceleration: acceleration check skipped")
    tol = 1e-4
    return worst_v <= 1 + tol and worst_a <= 1 + tol


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("prefix")
    p.add_argument("start")
    p.add_argument("goal")
    p.add_argument("--timed", action="store_true", help="ask for FLAG_SMOOTH | FLAG_TIMED")
    p.add_argument("--box", action="append", default=[], help="cx,cy,cz,hx,hy,hz (m)")
    p.add_argument("--urdf", default=os.path.join(ROOT, "configs", "ur3.urdf"))
    p.add_argument("--robot", default=os.path.join(ROOT, "configs", "robot.toml"))
    a = p.parse_args(joint_list_args(sys.argv[1:]))

    boxes = []
    for b in a.box:
        v = [float(x) for x in b.split(",")]
        boxes.append(Box(center=v[:3], half_extents=v[3:6]))
    c = Client(prefix=a.prefix)
    r = c.plan(
        [float(x) for x in a.start.split(",")],
        [float(x) for x in a.goal.split(",")],
        timeout_s=5.0,
        flags=FLAG_SMOOTH | FLAG_TIMED if a.timed else 0,
        obstacles=boxes,
    )
    print(r.status.name, len(r.waypoints), f"{r.graph_version:#x}")
    for q in r.waypoints:
        print(" ".join(f"{x:.4f}" for x in q))
    if r.status != Status.OK:
        print(f"refused: {r.status.name}, detail {r.detail.name} (index {r.detail_index})")
        return 1
    if not a.timed:
        return 0
    if r.times is None:
        print("the service did not time the path (FLAG_TIMED not in done_flags)")
        return 1
    vmax = velocity_limits(a.urdf)[: r.dof]
    amax = acceleration_limits(a.robot)
    return 0 if check_trajectory(r, vmax, amax[: r.dof] if amax else None) else 1


if __name__ == "__main__":
    sys.exit(main())
