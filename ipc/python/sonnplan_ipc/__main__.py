"""Quick checks from the shell:

    python -m sonnplan_ipc plan START_CSV GOAL_CSV [--prefix P] [--flags smooth,timed]
                                [--box cx,cy,cz,hx,hy,hz] [--sphere cx,cy,cz,r] [--json]
    python -m sonnplan_ipc bench [START_CSV GOAL_CSV] [--prefix P] [--requests N]

plan prints a labelled summary line (status, detail, waypoints, graph version,
flags done, path length) and a table of the waypoints with a header (q0.. in
rad, and t in s when timed); exit 0 if OK, 1 if refused, 2 if no service. bench sends N identical requests (default: zeros of the served dof)
and prints round-trip and server-compute percentiles (µs).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Optional, Sequence

from . import (
    FLAG_LENGTH_METRIC,
    FLAG_OBSTACLES,
    FLAG_SMOOTH,
    FLAG_TIMED,
    Box,
    DEFAULT_DEADLINE_US,
    Client,
    NoService,
    ObstacleLike,
    Sphere,
    Status,
    _enum,
)

FLAG_NAMES = {
    "obstacles": FLAG_OBSTACLES,
    "smooth": FLAG_SMOOTH,
    "timed": FLAG_TIMED,
    "length": FLAG_LENGTH_METRIC,
}


def _csv(s: str) -> list[float]:
    return [float(x) for x in s.split(",") if x.strip()]


def _flags(s: str) -> int:
    f = 0
    for part in s.split(","):
        part = part.strip().lower()
        if not part:
            continue
        if part in FLAG_NAMES:
            f |= FLAG_NAMES[part]
        else:
            try:
                f |= int(part, 0)
            except ValueError:
                raise argparse.ArgumentTypeError(
                    f"flag {part!r}: use {', '.join(FLAG_NAMES)} or a number"
                ) from None
    return f


def _obstacles(a: argparse.Namespace) -> list[ObstacleLike]:
    obs: list[ObstacleLike] = []
    for b in a.box or []:
        v = _csv(b)
        if len(v) not in (6, 10):
            raise SystemExit(f"--box {b}: give cx,cy,cz,hx,hy,hz[,qx,qy,qz,qw]")
        obs.append(Box(center=v[0:3], half_extents=v[3:6], rotation=v[6:10] or None))
    for s in a.sphere or []:
        v = _csv(s)
        if len(v) != 4:
            raise SystemExit(f"--sphere {s}: give cx,cy,cz,r")
        obs.append(Sphere(center=v[0:3], radius=v[3]))
    return obs


def _percentile(sorted_v: Sequence[float], q: float) -> float:
    return sorted_v[min(len(sorted_v) - 1, int(q * len(sorted_v)))]


def cmd_plan(a: argparse.Namespace) -> int:
    c = Client(prefix=a.prefix)
    r = c.plan(
        _csv(a.start),
        _csv(a.goal),
        timeout_s=a.timeout,
        deadline_us=a.deadline_us,
        flags=a.flags,
        obstacles=_obstacles(a),
    )
    status = getattr(r.status, "name", str(r.status))
    detail = getattr(r.detail, "name", str(r.detail))
    if a.json:
        print(
            json.dumps(
                {
                    "status": status,
                    "detail": detail,
                    "detail_index": r.detail_index,
                    "graph_version": r.graph_version,
                    "done_flags": r.done_flags,
                    "compute_ns": r.compute_ns,
                    "searches": r.searches,
                    "excluded_edges": r.excluded_edges,
                    "path_length": r.path_length,
                    "duration_s": r.duration_s,
                    "waypoints": r.waypoints,
                    "times": r.times,
                }
            )
        )
    elif r.status != Status.OK:
        print(f"status {status}  detail {detail} (index {r.detail_index})  graph version {r.graph_version}")
    else:
        done = ",".join(n for n, f in FLAG_NAMES.items() if r.done_flags & f) or "-"
        print(
            f"status {status}  detail {detail} (index {r.detail_index})  waypoints {r.n_waypoints}  "
            f"graph version {r.graph_version}  done {done}  length {r.path_length:.3f} rad"
            + (f"  duration {r.duration_s:.3f} s" if r.times is not None else "")
        )
        if r.n_waypoints:
            head = ([f"{'t (s)':>9}"] if r.times is not None else []) + [
                f"{f'q{j} (rad)':>9}" for j in range(r.dof)
            ]
            print(" ".join(head))
            for k, q in enumerate(r.waypoints):
                t = [f"{r.times[k]:9.4f}"] if r.times is not None else []
                print(" ".join(t + [f"{x:9.4f}" for x in q]))
    return 0 if r.status == Status.OK else 1


def cmd_bench(a: argparse.Namespace) -> int:
    c = Client(prefix=a.prefix)
    if a.start is None:
        dof = c.status(a.timeout).dof or 1
        start, goal = [0.0] * dof, [0.0] * dof
    else:
        start, goal = _csv(a.start), _csv(a.goal or a.start)
    rt: list[float] = []
    compute: list[float] = []
    statuses: dict[str, int] = {}
    for _ in range(a.requests):
        t0 = time.perf_counter()
        r = c.plan(start, goal, timeout_s=a.timeout, deadline_us=a.deadline_us, flags=a.flags)
        rt.append((time.perf_counter() - t0) * 1e6)
        compute.append(r.compute_ns / 1e3)
        name = getattr(_enum(Status, int(r.status)), "name", str(r.status))
        statuses[name] = statuses.get(name, 0) + 1
    rt.sort()
    compute.sort()

    def line(v: Sequence[float]) -> str:
        return "  ".join(f"{n} {_percentile(v, q):.1f}" for n, q in [("p50", 0.5), ("p90", 0.9), ("p99", 0.99)]) + f"  max {v[-1]:.1f} µs"

    print(f"{a.requests} requests; statuses: " + ", ".join(f"{k} {v}" for k, v in statuses.items()))
    print("round trip:     " + line(rt))
    print("server compute: " + line(compute))
    return 0


def joint_list_args(argv: Sequence[str]) -> list[str]:
    """argv with joint lists such as "-0.5,1" marked as values, not options:
    a leading space keeps argparse from reading them as one (float() ignores it)."""
    return [" " + x if len(x) > 1 and x[0] == "-" and (x[1].isdigit() or x[1] == ".") else x for x in argv]


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m sonnplan_ipc", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    for name in ("plan", "bench"):
        s = sub.add_parser(name)
        s.add_argument("start", nargs=None if name == "plan" else "?", help="start joints, comma separated (rad)")
        s.add_argument("goal", nargs=None if name == "plan" else "?", help="goal joints, comma separated (rad)")
        s.add_argument("--prefix", default="sonnplan/", help="service-name prefix")
        s.add_argument("--flags", type=_flags, default=0, help="smooth,timed,length,obstacles or a number")
        s.add_argument(
            "--deadline-us", type=int, default=DEFAULT_DEADLINE_US, help="the service's time budget (µs)"
        )
        s.add_argument("--timeout", type=float, default=2.0, help="seconds to wait for an answer")
    sub.choices["plan"].add_argument("--box", action="append", help="cx,cy,cz,hx,hy,hz[,qx,qy,qz,qw] (m)")
    sub.choices["plan"].add_argument("--sphere", action="append", help="cx,cy,cz,r (m)")
    sub.choices["plan"].add_argument("--json", action="store_true", help="one JSON object")
    sub.choices["bench"].add_argument("--requests", type=int, default=1000)
    args = joint_list_args(sys.argv[1:] if argv is None else argv)
    a = p.parse_args(args)
    try:
        return cmd_plan(a) if a.cmd == "plan" else cmd_bench(a)
    except NoService as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
