"""Dev helpers shared by tools/dev scripts: the pairs `sonnplan bench --data`
sends, and a UR3 collision check of this folder's own (for references that
must not share the product's code).

The check: forward kinematics from the UR3's DH table (UR3.md), the capsules
of configs/robot.toml placed in the DH frames as src/scene/independent.rs
does, each capsule covered by spheres spaced <= 1 cm along its axis (radius
sqrt(r^2 + (s/2)^2), so the spheres hold the capsule), against the boxes of
configs/scene.toml (its exemptions honoured) with a clearance of MARGIN.
"""

import csv
import math
import os
import tomllib

import numpy as np

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
DH = [
    (0.1519, 0.0, math.pi / 2),
    (0.0, -0.24365, 0.0),
    (0.0, -0.21325, 0.0),
    (0.11235, 0.0, math.pi / 2),
    (0.08535, 0.0, -math.pi / 2),
    (0.0819, 0.0, 0.0),
]
MARGIN = 0.002
SPACING = 0.01


def link_in_dh(link, p):
    """The DH frame a URDF link moves with and p in it (src/scene/independent.rs)."""
    x, y, z = p
    a2, a3 = 0.24365, 0.21325
    shoulder, elbow, wrist1, wrist2, flange = 0.1198, 0.0925, 0.08505, 0.08535, 0.0819
    return {
        "base_link": (0, [-x, -y, z]),
        "shoulder_link": (1, [-x, z, y]),
        "upper_arm_link": (2, [a2 - z, -x, shoulder + y]),
        "forearm_link": (3, [a3 - z, -x, shoulder - elbow + y]),
        "wrist_1_link": (4, [x, y - wrist1, z]),
        "wrist_2_link": (5, [x, wrist2 - z, y]),
        "wrist_3_link": (6, [x, -z, y - flange]),
        "tool0": (6, [x, y, z]),
    }[link]


class Arm:
    """Sphere cover of the capsules, in DH frames, and the scene's boxes."""

    def __init__(self):
        with open(os.path.join(ROOT, "configs", "robot.toml"), "rb") as f:
            robot = tomllib.load(f)
        with open(os.path.join(ROOT, "configs", "scene.toml"), "rb") as f:
            scene = tomllib.load(f)
        caps = robot["capsule"] + [robot["tool"]]
        frames, pts, radii, table_exempt = [], [], [], []
        for c in caps:
            fa, a = link_in_dh(c["link"], c["a"])
            _, b = link_in_dh(c["link"], c["b"])
            a, b = np.array(a), np.array(b)
            n = max(1, math.ceil(np.linalg.norm(b - a) / SPACING))
            s = np.linalg.norm(b - a) / n
            for k in range(n + 1):
                frames.append(fa)
                pts.append(a + (b - a) * k / n)
                radii.append(math.sqrt(c["radius"] ** 2 + (s / 2) ** 2))
                table_exempt.append(c["link"] == "base_link")
        self.frames = np.array(frames)
        self.pts = np.array(pts)
        self.radii = np.array(radii)
        # Points sorted by frame: one contiguous range per DH frame.
        order = np.argsort(self.frames, kind="stable")
        self.frames, self.pts = self.frames[order], self.pts[order]
        self.radii, table_exempt = self.radii[order], list(np.array(table_exempt)[order])
        self.groups = [(int(np.searchsorted(self.frames, i)), int(np.searchsorted(self.frames, i, "right"))) for i in range(7)]
        exempt = {(e["link"], e["obstacle"]) for e in scene.get("exempt", [])}
        assert exempt <= {("base_link", "table")}, exempt
        self.boxes = []
        for o in scene["obstacle"]:
            keep = ~np.array(table_exempt) if ("base_link", o["name"]) in exempt else None
            self.boxes.append((np.array(o["center"]), np.array(o["half_extents"]), keep))

    def tool(self, q):
        """The flange (tool0 origin) in the world frame."""
        return self.frames_many([q])[0, 6, :3, 3]

    def frames_many(self, q):
        """DH frames 0..=6 of every row of q (N, 6): (N, 7, 4, 4)."""
        q = np.asarray(q, dtype=float)
        n = len(q)
        out = np.zeros((n, 7, 4, 4))
        f = np.tile(np.diag([-1.0, -1.0, 1.0, 1.0]), (n, 1, 1))
        out[:, 0] = f
        for i, (d, a, al) in enumerate(DH):
            ct, st = np.cos(q[:, i]), np.sin(q[:, i])
            ca, sa = math.cos(al), math.sin(al)
            t = np.zeros((n, 4, 4))
            t[:, 0, 0], t[:, 0, 1], t[:, 0, 2], t[:, 0, 3] = ct, -st * ca, st * sa, a * ct
            t[:, 1, 0], t[:, 1, 1], t[:, 1, 2], t[:, 1, 3] = st, ct * ca, -ct * sa, a * st
            t[:, 2, 1], t[:, 2, 2], t[:, 2, 3] = sa, ca, d
            t[:, 3, 3] = 1.0
            f = f @ t
            out[:, i + 1] = f
        return out

    def free_many(self, q):
        """Whether every row of q (N, 6) is free."""
        f = self.frames_many(q)
        p = np.empty((len(f), len(self.pts), 3))
        for i, (lo, hi) in enumerate(self.groups):
            if hi > lo:
                r, t = f[:, i, :3, :3], f[:, i, None, :3, 3]
                p[:, lo:hi] = self.pts[lo:hi] @ r.transpose(0, 2, 1) + t
        for c, h, keep in self.boxes:
            d = np.sqrt((np.maximum(np.abs(p - c) - h, 0.0) ** 2).sum(axis=2)) - self.radii
            if keep is not None:
                d = d[:, keep]
            if d.min() < MARGIN:
                return False
        return True

    def free(self, q):
        return self.free_many([q])


def pairs(path, count, arm=None):
    """First sample of trajectory k -> last sample of trajectory k+1 (as
    `sonnplan bench --data`); with `arm`, only pairs whose tool is on
    opposite sides of the barrier (y = 0) at start and goal."""
    traj = {}
    with open(path) as f:
        r = csv.reader(f)
        next(r)
        for row in r:
            traj.setdefault(int(row[0]), []).append([float(x) for x in row[2:]])
    keys = sorted(traj)
    out = []
    for a, b in zip(keys, keys[1:]):
        s, g = traj[a][0], traj[b][-1]
        if arm is not None and arm.tool(s)[1] * arm.tool(g)[1] >= 0:
            continue
        out.append((s, g))
        if len(out) == count:
            break
    return out
