"""sonnplan wire contract, Python mirror of the `sonnplan-ipc` crate.

ctypes structures with the same layout and iceoryx2 type names as the Rust
types (ipc/src/lib.rs), the service names, the status codes, and a small
client on the official ``iceoryx2`` Python package 0.10::

    from sonnplan_ipc import Box, Client, Sphere, Status, FLAG_TIMED
    c = Client(prefix="sonnplan/")
    r = c.plan([0.0] * 6, [0.1] * 6, timeout_s=1.0,
               obstacles=[Box(center=(0.3, 0.0, 0.2), half_extents=(0.05, 0.05, 0.1))])
    if r.status == Status.OK:
        for q in r.waypoints: ...
        r.array            # numpy view (n_waypoints, dof) of the waypoints, no copy
        r.sample(0.5)      # (q, qd, qdd) at t = 0.5 s when FLAG_TIMED was done

Install: ``pip install ./ipc/python``; ``pip install './ipc/python[numpy]'``
for the array views (``array``, ``times_array``).
"""

from __future__ import annotations

import ctypes
import enum
import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Iterable, Optional, Sequence, Union

from .trajectory import duration as _duration
from .trajectory import sample as _sample

if TYPE_CHECKING:  # numpy is optional
    import numpy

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
DONE_BRIDGED_START = 1 << 16  # done_flags: the start was joined by a checked bridge
DONE_BRIDGED_GOAL = 1 << 17  # done_flags: the goal was joined by a checked bridge
DONE_BRIDGED_CUT = 1 << 18  # done_flags: obstacles cut the roadmap; a checked bridge joined its parts
KNOWN_FLAGS = FLAG_OBSTACLES | FLAG_SMOOTH | FLAG_TIMED | FLAG_LENGTH_METRIC
OBSTACLE_NONE = 0
OBSTACLE_BOX = 1  # center, half_extents, rotation (x, y, z, w)
OBSTACLE_SPHERE = 2  # center, radius in half_extents[0]
DEFAULT_PREFIX = "sonnplan/"
# The service's time budget per request when the caller gives none; the same
# in `sonnplan plan`, the Rust, C and Python clients. 100 ms leaves room for
# request obstacles, smoothing and timing on a loaded machine; a plan returns
# as soon as it is done, so a larger budget costs nothing when it is not used.
DEFAULT_DEADLINE_US = 100_000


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
    BRIDGE_EXHAUSTED = 21
    BRIDGE_DEADLINE = 22


class Obstacle(ctypes.Structure):
    """A request-time obstacle on the wire (base frame, metres); build it with
    Box(...) / Sphere(...). kind: OBSTACLE_BOX or OBSTACLE_SPHERE; _pad: 0;
    center; half_extents (sphere: radius in [0], rest 0); rotation: box
    quaternion x, y, z, w (all 0 = identity; sphere: 0)."""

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
    """A plan request (480 bytes); see build_request."""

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
    """A plan response (10312 bytes); rows from n_waypoints on are unspecified."""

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
        ("blends", ctypes.c_float * MAX_WAYPOINTS),
        ("edges_checked", ctypes.c_uint32),
        ("bridge_nodes", ctypes.c_uint32),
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
        ("bridged", ctypes.c_uint64),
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

    def __init__(self, prefix: str = DEFAULT_PREFIX) -> None:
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


Vec3 = Sequence[float]


@dataclass(frozen=True)
class Box:
    """A box obstacle: centre and half extents (m, robot base frame), optional
    orientation quaternion (x, y, z, w); None = no rotation."""

    center: Vec3
    half_extents: Vec3
    rotation: Optional[Sequence[float]] = None

    def to_wire(self) -> Obstacle:
        o = Obstacle()
        o.kind = OBSTACLE_BOX
        o.center[:] = _floats(self.center, 3, "center")
        o.half_extents[:] = _floats(self.half_extents, 3, "half_extents")
        if self.rotation is not None:
            o.rotation[:] = _floats(self.rotation, 4, "rotation")
        return o


@dataclass(frozen=True)
class Sphere:
    """A sphere obstacle: centre (m, robot base frame) and radius (m)."""

    center: Vec3
    radius: float

    def to_wire(self) -> Obstacle:
        o = Obstacle()
        o.kind = OBSTACLE_SPHERE
        o.center[:] = _floats(self.center, 3, "center")
        o.half_extents[0] = float(self.radius)
        return o


ObstacleLike = Union[Box, Sphere, Obstacle]


def _floats(v: Sequence[float], n: int, what: str) -> list[float]:
    if len(v) != n:
        raise ValueError(f"{what} has {len(v)} values; give {n}")
    return [float(x) for x in v]


def build_request(
    id: int,
    start: Sequence[float],
    goal: Sequence[float],
    deadline_us: int = DEFAULT_DEADLINE_US,
    flags: int = 0,
    obstacles: Iterable[ObstacleLike] = (),
    reply_token: int = 0,
) -> PlanRequest:
    """The PlanRequest for start -> goal (rad); obstacles add FLAG_OBSTACLES.

    Raises ValueError for a joint-count mismatch or more than MAX_OBSTACLES obstacles.
    """
    if len(start) != len(goal) or not 0 < len(start) <= MAX_DOF:
        raise ValueError(
            f"start has {len(start)} joints, goal {len(goal)}; both must be equal and 1..{MAX_DOF}"
        )
    obs = [o if isinstance(o, Obstacle) else o.to_wire() for o in obstacles]
    if len(obs) > MAX_OBSTACLES:
        raise ValueError(f"{len(obs)} obstacles; a request carries at most {MAX_OBSTACLES}")
    req = PlanRequest()
    req.id = id
    req.reply_token = reply_token
    req.dof = len(start)
    req.flags = flags | (FLAG_OBSTACLES if obs else 0)
    req.deadline_us = deadline_us
    req.n_obstacles = len(obs)
    req.start[: len(start)] = [float(x) for x in start]
    req.goal[: len(goal)] = [float(x) for x in goal]
    for k, o in enumerate(obs):
        req.obstacles[k] = o
    return req


def _numpy() -> Any:
    try:
        import numpy
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "the array views need numpy: pip install 'sonnplan-ipc[numpy]' (or numpy)"
        ) from e
    return numpy


class PlanResult:
    """A plan's result: one copy of the response out of shared memory.

    waypoints: list of rows (dof joints each, rad); array: the same as a numpy
    (n_waypoints, dof) view of the copied response (no further copy); times and
    blends: each waypoint's blend centre and blend duration (s) when FLAG_TIMED
    was done, else None; duration_s: when the motion ends; sample(t): the
    trajectory at time t (see sonnplan_ipc.trajectory).
    """

    def __init__(self, response: PlanResponse) -> None:
        self.response = response
        r = response
        self.id: int = r.id
        self.status: Status = _enum(Status, r.status)
        self.detail: Detail = _enum(Detail, r.detail)
        self.detail_index: int = r.detail_index
        self.graph_version: int = r.graph_version
        self.compute_ns: int = r.compute_ns
        self.dof: int = min(r.dof, MAX_DOF)
        self.n_waypoints: int = min(r.n_waypoints, MAX_WAYPOINTS)
        self.searches: int = r.searches
        self.excluded_edges: int = r.excluded_edges
        self.edges_checked: int = r.edges_checked
        self.bridge_nodes: int = r.bridge_nodes
        self.done_flags: int = r.done_flags
        self.raw_waypoints: int = r.raw_waypoints
        self.path_length: float = r.path_length
        self.duration_s: float = r.duration_s
        self._waypoints: Optional[list[list[float]]] = None

    @property
    def timed(self) -> bool:
        """FLAG_TIMED was carried out: times and sample() are available."""
        return bool(self.done_flags & FLAG_TIMED) and self.n_waypoints > 0

    @property
    def waypoints(self) -> list[list[float]]:
        if self._waypoints is None:
            w, d = self.response.waypoints, self.dof
            self._waypoints = [list(w[i][:d]) for i in range(self.n_waypoints)]
        return self._waypoints

    @property
    def times(self) -> Optional[list[float]]:
        return list(self.response.times[: self.n_waypoints]) if self.timed else None

    @property
    def blends(self) -> Optional[list[float]]:
        return list(self.response.blends[: self.n_waypoints]) if self.timed else None

    @property
    def duration(self) -> Optional[float]:
        """When the motion ends (s), in double precision from times and blends."""
        t, b = self.times, self.blends
        return None if t is None or b is None else _duration(t, b)

    @property
    def array(self) -> "numpy.ndarray":
        """(n_waypoints, dof) float32 numpy view of the waypoints (needs numpy)."""
        np = _numpy()
        return np.ctypeslib.as_array(self.response.waypoints)[: self.n_waypoints, : self.dof]

    @property
    def times_array(self) -> Optional["numpy.ndarray"]:
        """(n_waypoints,) float32 numpy view of times (None unless timed)."""
        if not self.timed:
            return None
        return _numpy().ctypeslib.as_array(self.response.times)[: self.n_waypoints]

    def sample(self, t: float) -> tuple[list[float], list[float], list[float]]:
        """Position, velocity, acceleration at t s (linear segments with
        parabolic blends, see sonnplan_ipc.trajectory). Needs a timed result."""
        times, blends = self.times, self.blends
        if times is None or blends is None:
            raise ValueError("not a timed result: ask with flags=FLAG_TIMED and check done_flags")
        return _sample(self.waypoints, times, blends, t)

    def __repr__(self) -> str:
        return (
            f"PlanResult(status={self.status.name}, detail={self.detail.name}, "
            f"waypoints={self.n_waypoints}, graph_version={self.graph_version:#x}, "
            f"compute_ns={self.compute_ns}, done_flags={self.done_flags:#x})"
        )


def _enum(e: Any, v: int) -> Any:
    try:
        return e(v)
    except ValueError:  # a value a newer service sends: keep the number
        return v


class Timeout(Exception):
    """No response within the timeout (server busy, dead or restarting)."""


class NoService(Exception):
    """No planning service answered on the prefix within the connect timeout
    (none started, another prefix, or another user's runtime directory)."""


def runtime_dir() -> str:
    """Where the service's iceoryx2 root lives, resolved as the Rust
    ``sonnplan_ipc::runtime::runtime_dir``: ``$SONNPLAN_RUNTIME_DIR``, else
    ``$XDG_RUNTIME_DIR/sonnplan``, else ``/run/sonnplan`` for root, else
    ``<tmp>/sonnplan-<uid>``."""
    d = os.environ.get("SONNPLAN_RUNTIME_DIR")
    if d:
        return d
    d = os.environ.get("XDG_RUNTIME_DIR")
    if d:
        return os.path.join(d, "sonnplan")
    uid = os.geteuid()
    if uid == 0:
        return "/run/sonnplan"
    import tempfile

    return os.path.join(tempfile.gettempdir(), f"sonnplan-{uid}")


class Client:
    """A connection to the planning service.

    prefix: service-name prefix; iceoryx2_config: config file path, None =
    iceoryx2's built-in defaults (never ./config/iceoryx2.toml by accident).
    connect_timeout_s: how long to wait for the service before raising
    NoService. The client polls its pending response and notifies the
    request event, so it works with every server wait mode. Like the iceoryx2 ports under it,
    use a Client from one thread.
    """

    def __init__(
        self,
        prefix: str = DEFAULT_PREFIX,
        iceoryx2_config: Optional[str] = None,
        connect_timeout_s: float = 2.0,
    ) -> None:
        import iceoryx2 as iox2

        # iceoryx2 warns on stderr that it found no config file, which is how
        # this client means it (IOX2_LOG_LEVEL overrides).
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self._iox2 = iox2
        if iceoryx2_config:
            cfg = iox2.config.from_file(iox2.FilePath.new(iceoryx2_config))
        else:
            # The service's root and prefix (sonnplan_ipc::runtime in Rust).
            cfg = iox2.config.default()
            cfg.global_cfg.root_path = iox2.Path.new(os.path.join(runtime_dir(), "iceoryx2") + "/")
            cfg.global_cfg.prefix = iox2.FileName.new(f"sonnplan{os.geteuid()}_")
        self.names = ServiceNames(prefix)
        # Wait for the service as the Rust and C clients do: a controller
        # started just before the service still connects.
        t_end = time.monotonic() + connect_timeout_s

        def no_service(why: str) -> NoService:
            return NoService(
                f"no planning service on prefix {self.names.prefix!r} within "
                f"{connect_timeout_s} s ({why}); start one with "
                f"`sonnplan serve --graph FILE.sonn --prefix {self.names.prefix}` "
                f"(runtime directory {runtime_dir()})"
            )

        # The service creates its runtime directory (mode 0700); iceoryx2
        # would create a looser one that the service then refuses.
        if not iceoryx2_config:
            while not os.path.isdir(runtime_dir()):
                if time.monotonic() >= t_end:
                    raise no_service("no runtime directory") from None
                time.sleep(0.05)
        self._node = iox2.NodeBuilder.new().config(cfg).create(iox2.ServiceType.Ipc)
        open_errors = tuple(
            getattr(iox2, n) for n in ("RequestResponseOpenError", "EventOpenError") if hasattr(iox2, n)
        )
        while True:
            try:
                svc = (
                    self._node.service_builder(iox2.ServiceName.new(self.names.plan()))
                    .request_response(PlanRequest, PlanResponse)
                    .open()
                )
                ev = (
                    self._node.service_builder(iox2.ServiceName.new(self.names.request_event()))
                    .event()
                    .open()
                )
                break
            except open_errors as e:
                if time.monotonic() >= t_end:
                    raise no_service(f"{type(e).__name__}: {e}") from None
                time.sleep(0.05)
        self._client = svc.client_builder().create()
        self._notifier = ev.notifier_builder().create()
        self._svc = svc
        self._ev = ev
        self._status_client: Any = None
        self._next_id = (os.getpid() << 32) + 1

    def plan(
        self,
        start: Sequence[float],
        goal: Sequence[float],
        timeout_s: float = 1.0,
        deadline_us: int = DEFAULT_DEADLINE_US,
        flags: int = 0,
        *,
        obstacles: Iterable[ObstacleLike] = (),
    ) -> PlanResult:
        """Plans start -> goal (joint angles, rad) around obstacles (Box,
        Sphere; FLAG_OBSTACLES is added) with FLAG_* flags; returns a PlanResult.

        Raises ValueError for bad arguments, Timeout if no response arrives within timeout_s.
        """
        req = build_request(self._next_id, start, goal, deadline_us, flags, obstacles)
        self._next_id += 1
        pending = self._client.loan_uninit().write_payload(req).send()
        self._notifier.notify()
        t_end = time.monotonic() + timeout_s
        while True:
            resp = pending.receive()
            if resp is not None:
                out = None
                if resp.payload().contents.id == req.id:
                    buf = PlanResponse()
                    ctypes.memmove(ctypes.addressof(buf), resp.payload_ptr, ctypes.sizeof(buf))
                    out = PlanResult(buf)
                resp.delete()
                if out is not None:
                    return out
            if time.monotonic() > t_end:
                raise Timeout(f"no response within {timeout_s} s")
            time.sleep(20e-6)

    def status(self, timeout_s: float = 1.0) -> StatusResponse:
        """The service's state and counters (a copy)."""
        iox2 = self._iox2
        if self._status_client is None:
            svc = (
                self._node.service_builder(iox2.ServiceName.new(self.names.status()))
                .request_response(StatusRequest, StatusResponse)
                .open()
            )
            self._status_client = (svc, svc.client_builder().create())
        pending = self._status_client[1].loan_uninit().write_payload(StatusRequest()).send()
        self._notifier.notify()
        t_end = time.monotonic() + timeout_s
        while True:
            resp = pending.receive()
            if resp is not None:
                out = StatusResponse()
                ctypes.memmove(ctypes.addressof(out), resp.payload_ptr, ctypes.sizeof(out))
                resp.delete()
                return out
            if time.monotonic() > t_end:
                raise Timeout(f"no status within {timeout_s} s")
            time.sleep(200e-6)
