"""sonnplan wire contract, Python mirror of the `sonnplan-ipc` crate.

ctypes structures with the same layout and iceoryx2 type names as the Rust
types (ipc/src/lib.rs), the service names, the status codes, and a small
client on the official ``iceoryx2`` Python package 0.10::

    from sonnplan_ipc import Client, Status
    c = Client(prefix="sonnplan/")
    r = c.plan([0.0] * 6, [0.1] * 6, timeout_s=1.0)
    if r.status == Status.OK:
        for q in r.waypoints: ...
"""

import ctypes
import enum
import os
import time

MAX_DOF = 8
MAX_WAYPOINTS = 256
MAX_OBSTACLES = 8
PATH_BYTES = 256
HIST_BUCKETS = 128
STATUS_SLOTS = 16
REASON_BYTES = 256
FLAG_OBSTACLES = 1 << 0  # honour the request's obstacles
FLAG_SMOOTH = 1 << 1  # shortcut the path (deadline-bounded)
FLAG_TIMED = 1 << 2  # a time per waypoint within velocity/acceleration limits
FLAG_LENGTH_METRIC = 1 << 3  # shortest joint-space length instead of fewest edges
KNOWN_FLAGS = FLAG_OBSTACLES | FLAG_SMOOTH | FLAG_TIMED | FLAG_LENGTH_METRIC
DEFAULT_PREFIX = "sonnplan/"


class Status(enum.IntEnum):
    """PlanResponse.status (see ipc/src/lib.rs for the meaning of each)."""

    OK = 0
    INVALID_REQUEST = 1
    OUT_OF_LIMITS = 2
    START_UNREACHABLE = 3
    GOAL_UNREACHABLE = 4
    NO_PATH = 5
    IN_COLLISION = 6
    DEADLINE_EXCEEDED = 7
    NOT_READY = 8
    PATH_TOO_LONG = 9
    INTERNAL = 10


class Detail(enum.IntEnum):
    """PlanResponse.detail: which check failed."""

    NONE = 0
    DOF_MISMATCH = 1
    UNKNOWN_FLAGS = 2
    ZERO_DEADLINE = 3
    NON_FINITE_START = 4
    NON_FINITE_GOAL = 5
    UNUSED_JOINTS_NOT_ZERO = 6
    OBSTACLES_UNSUPPORTED = 7
    OBSTACLES_NOT_ZERO = 8
    START_OUT_OF_LIMITS = 9
    GOAL_OUT_OF_LIMITS = 10
    START_IN_COLLISION = 11
    GOAL_IN_COLLISION = 12
    START_SEGMENT_COLLIDES = 13
    GOAL_SEGMENT_COLLIDES = 14
    OBSTACLE_NON_FINITE = 15
    OBSTACLE_BAD_SIZE = 16
    OBSTACLE_UNKNOWN_KIND = 17
    TOO_MANY_OBSTACLES = 18
    OBSTACLE_UNUSED_NOT_ZERO = 19
    FLAG_COMBINATION = 20


class Obstacle(ctypes.Structure):
    _fields_ = [
        ("kind", ctypes.c_uint32),
        ("_pad", ctypes.c_uint32),
        ("center", ctypes.c_float * 3),
        ("half_extents", ctypes.c_float * 3),
        ("rotation", ctypes.c_float * 4),
    ]

    @staticmethod
    def type_name() -> str:
        return "sonnplan::Obstacle"


class PlanRequest(ctypes.Structure):
    _fields_ = [
        ("id", ctypes.c_uint64),
        ("reply_token", ctypes.c_uint64),
        ("dof", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("deadline_us", ctypes.c_uint32),
        ("n_obstacles", ctypes.c_uint32),
        ("start", ctypes.c_float * MAX_DOF),
        ("goal", ctypes.c_float * MAX_DOF),
        ("obstacles", Obstacle * MAX_OBSTACLES),
    ]

    @staticmethod
    def type_name() -> str:
        return "sonnplan::PlanRequest"


class PlanResponse(ctypes.Structure):
    _fields_ = [
        ("id", ctypes.c_uint64),
        ("graph_version", ctypes.c_uint64),
        ("status", ctypes.c_uint32),
        ("dof", ctypes.c_uint32),
        ("n_waypoints", ctypes.c_uint32),
        ("compute_ns", ctypes.c_uint32),
        ("detail", ctypes.c_uint32),
        ("detail_index", ctypes.c_uint32),
        ("searches", ctypes.c_uint32),
        ("excluded_edges", ctypes.c_uint32),
        ("done_flags", ctypes.c_uint32),
        ("raw_waypoints", ctypes.c_uint32),
        ("path_length", ctypes.c_float),
        ("duration_s", ctypes.c_float),
        ("waypoints", (ctypes.c_float * MAX_DOF) * MAX_WAYPOINTS),
        ("times", ctypes.c_float * MAX_WAYPOINTS),
    ]

    @staticmethod
    def type_name() -> str:
        return "sonnplan::PlanResponse"


class StatusRequest(ctypes.Structure):
    _fields_ = [("reserved", ctypes.c_uint64)]

    @staticmethod
    def type_name() -> str:
        return "sonnplan::StatusRequest"


class RefusalCode(enum.IntEnum):
    """SwapState.refusal_code: why the service refused a graph notice."""

    NONE = 0
    INVALID = 1
    DOF_MISMATCH = 2
    ROBOT_MISMATCH = 3
    NOT_NEWER = 4
    NOTICE_MISMATCH = 5
    BAD_PATH = 6
    UNSERVABLE = 7


class SwapState(ctypes.Structure):
    """Hot-swap state (in StatusResponse.swap; also published on <prefix>status)."""

    _fields_ = [
        ("active_version", ctypes.c_uint64),
        ("active_checksum", ctypes.c_uint64),
        ("swaps", ctypes.c_uint64),
        ("refusals", ctypes.c_uint64),
        ("last_swap_pause_ns", ctypes.c_uint64),
        ("max_swap_pause_ns", ctypes.c_uint64),
        ("last_publish_to_active_ns", ctypes.c_uint64),
        ("last_refusal_version", ctypes.c_uint64),
        ("notices", ctypes.c_uint64),
        ("loading_version", ctypes.c_uint64),
        ("refusal_code", ctypes.c_uint32),
        ("reason_len", ctypes.c_uint32),
        ("active_path_len", ctypes.c_uint32),
        ("_pad", ctypes.c_uint32),
        ("active_path", ctypes.c_uint8 * PATH_BYTES),
        ("reason", ctypes.c_uint8 * REASON_BYTES),
    ]

    @staticmethod
    def type_name() -> str:
        return "sonnplan::SwapState"

    def reason_str(self) -> str:
        return bytes(self.reason[: min(self.reason_len, REASON_BYTES)]).decode("utf-8", "replace")

    def active_path_str(self) -> str:
        n = min(self.active_path_len, PATH_BYTES)
        return bytes(self.active_path[:n]).decode("utf-8", "replace")


class StatusResponse(ctypes.Structure):
    _fields_ = [
        ("pid", ctypes.c_uint32),
        ("wait_mode", ctypes.c_uint32),
        ("uptime_ms", ctypes.c_uint64),
        ("graph_version", ctypes.c_uint64),
        ("ready", ctypes.c_uint32),
        ("dof", ctypes.c_uint32),
        ("n_neurons", ctypes.c_uint32),
        ("n_edges", ctypes.c_uint32),
        ("requests", ctypes.c_uint64),
        ("statuses", ctypes.c_uint64 * STATUS_SLOTS),
        ("compute_hist", ctypes.c_uint64 * HIST_BUCKETS),
        ("graph_path_len", ctypes.c_uint32),
        ("_pad", ctypes.c_uint32),
        ("graph_path", ctypes.c_uint8 * PATH_BYTES),
        ("swap", SwapState),
    ]

    @staticmethod
    def type_name() -> str:
        return "sonnplan::StatusResponse"


class GraphNotice(ctypes.Structure):
    _fields_ = [
        ("version", ctypes.c_uint64),
        ("size", ctypes.c_uint64),
        ("checksum", ctypes.c_uint64),
        ("path_len", ctypes.c_uint32),
        ("dof", ctypes.c_uint32),
        ("published_unix_ns", ctypes.c_uint64),
        ("publisher_pid", ctypes.c_uint32),
        ("_pad", ctypes.c_uint32),
        ("path", ctypes.c_uint8 * PATH_BYTES),
    ]

    @staticmethod
    def type_name() -> str:
        return "sonnplan::GraphNotice"


class ServiceNames:
    """Service names under one prefix (a missing trailing '/' is added)."""

    def __init__(self, prefix: str = DEFAULT_PREFIX):
        self.prefix = prefix if prefix.endswith("/") else prefix + "/"

    def plan(self) -> str:
        return self.prefix + "plan"

    def request_event(self) -> str:
        return self.prefix + "plan/req"

    def response_event(self, token: int) -> str:
        return f"{self.prefix}plan/resp/{token:016x}"

    def status(self) -> str:
        return self.prefix + "status"

    def graph(self) -> str:
        return self.prefix + "graph"


class PlanResult:
    """A plan's result, copied out of shared memory."""

    def __init__(self, status, waypoints, graph_version, compute_ns, detail):
        self.status = status
        self.waypoints = waypoints
        self.graph_version = graph_version
        self.compute_ns = compute_ns
        self.detail = detail

    def __repr__(self):
        return (
            f"PlanResult(status={self.status.name}, waypoints={len(self.waypoints)}, "
            f"graph_version={self.graph_version:#x}, compute_ns={self.compute_ns})"
        )


class Timeout(Exception):
    """No response within the timeout (server busy, dead or restarting)."""


class Client:
    """A connection to the planning service.

    prefix: service-name prefix; iceoryx2_config: config file path, None =
    iceoryx2's built-in defaults (never ./config/iceoryx2.toml by accident).
    The client polls its pending response and notifies the request event, so
    it works with every server wait mode.
    """

    def __init__(self, prefix: str = DEFAULT_PREFIX, iceoryx2_config: str = None):
        import iceoryx2 as iox2

        self._iox2 = iox2
        if iceoryx2_config:
            cfg = iox2.config.from_file(iox2.FilePath.new(iceoryx2_config))
        else:
            cfg = iox2.config.default()
        self.names = ServiceNames(prefix)
        self._node = iox2.NodeBuilder.new().config(cfg).create(iox2.ServiceType.Ipc)
        svc = (
            self._node.service_builder(iox2.ServiceName.new(self.names.plan()))
            .request_response(PlanRequest, PlanResponse)
            .open()
        )
        self._client = svc.client_builder().create()
        ev = (
            self._node.service_builder(iox2.ServiceName.new(self.names.request_event()))
            .event()
            .open()
        )
        self._notifier = ev.notifier_builder().create()
        self._svc = svc
        self._ev = ev
        self._next_id = (os.getpid() << 32) + 1

    def plan(self, start, goal, timeout_s: float = 1.0, deadline_us: int = 10_000, flags: int = 0):
        """Plans start -> goal (lists of joint angles, rad); returns a PlanResult.

        Raises Timeout if no response arrives within timeout_s.
        """
        if len(start) != len(goal) or not 0 < len(start) <= MAX_DOF:
            raise ValueError(
                f"start has {len(start)} joints, goal {len(goal)}; both must be equal and 1..{MAX_DOF}"
            )
        req = PlanRequest()
        req.id = self._next_id
        self._next_id += 1
        req.dof = len(start)
        req.flags = flags
        req.deadline_us = deadline_us
        for j, (s, g) in enumerate(zip(start, goal)):
            req.start[j] = s
            req.goal[j] = g
        pending = self._client.loan_uninit().write_payload(req).send()
        self._notifier.notify()
        t_end = time.monotonic() + timeout_s
        while True:
            resp = pending.receive()
            if resp is not None:
                r = resp.payload().contents
                if r.id == req.id:
                    dof = r.dof
                    wps = [list(r.waypoints[i][:dof]) for i in range(r.n_waypoints)]
                    out = PlanResult(
                        Status(r.status), wps, r.graph_version, r.compute_ns, Detail(r.detail)
                    )
                    resp.delete()
                    return out
                resp.delete()
            if time.monotonic() > t_end:
                raise Timeout(f"no response within {timeout_s} s")
            time.sleep(20e-6)
