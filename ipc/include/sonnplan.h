/* sonnplan wire contract, C mirror of the `sonnplan-ipc` crate (ipc/src/lib.rs).
 *
 * Layouts must match the Rust types byte for byte: ipc/tests/layout.rs
 * compiles a program against this header and compares every sizeof/offsetof.
 * iceoryx2 matches types across languages by type name + size + alignment;
 * the names are the SONNPLAN_TYPE_NAME_* strings below.
 *
 * Services (prefix default "sonnplan/"):
 *   <prefix>plan              request-response SonnplanPlanRequest -> SonnplanPlanResponse
 *   <prefix>plan/req          event: notify after sending (wakes an event-driven server)
 *   <prefix>plan/resp/<token> event per client, 16 lower-case hex digits of reply_token
 *   <prefix>status            request-response SonnplanStatusRequest -> SonnplanStatusResponse
 *   <prefix>graph             publish-subscribe SonnplanGraphNotice, history 1 (hot swap),
 *                             plus an event service of the same name notified after each notice
 *   <prefix>status            publish-subscribe SonnplanSwapState, history 1 (hot-swap state;
 *                             iceoryx2 keys services by name and pattern, so it coexists with
 *                             the request-response status service)
 */
#ifndef SONNPLAN_H
#define SONNPLAN_H

#include <stdint.h>

#define SONNPLAN_MAX_DOF 8
#define SONNPLAN_MAX_WAYPOINTS 256
#define SONNPLAN_MAX_OBSTACLES 8
#define SONNPLAN_PATH_BYTES 256
#define SONNPLAN_HIST_BUCKETS 128
#define SONNPLAN_STATUS_SLOTS 16

#define SONNPLAN_FLAG_OBSTACLES (1u << 0)     /* honour obstacles[..n_obstacles] */
#define SONNPLAN_FLAG_SMOOTH (1u << 1)        /* shortcut the path (deadline-bounded) */
#define SONNPLAN_FLAG_TIMED (1u << 2)         /* fill times[] within velocity/acceleration limits */
#define SONNPLAN_FLAG_LENGTH_METRIC (1u << 3) /* shortest joint-space length, not fewest edges */
/* The time budget (µs) to pass as deadline_us when you have no other: the same
 * default as `sonnplan plan` and the Rust and Python clients. */
#define SONNPLAN_DEFAULT_DEADLINE_US 100000u

/* PlanResponse.done_flags report bits (not request flags) */
#define SONNPLAN_DONE_BRIDGED_START (1u << 16) /* start joined to the roadmap by a checked bridge */
#define SONNPLAN_DONE_BRIDGED_GOAL (1u << 17)  /* goal joined to the roadmap by a checked bridge */
#define SONNPLAN_DONE_BRIDGED_CUT (1u << 18)   /* obstacles cut the roadmap; a checked bridge joined its parts */
#define SONNPLAN_KNOWN_FLAGS \
    (SONNPLAN_FLAG_OBSTACLES | SONNPLAN_FLAG_SMOOTH | SONNPLAN_FLAG_TIMED | SONNPLAN_FLAG_LENGTH_METRIC)

#define SONNPLAN_OBSTACLE_NONE 0u
#define SONNPLAN_OBSTACLE_BOX 1u
#define SONNPLAN_OBSTACLE_SPHERE 2u

#define SONNPLAN_WAIT_BUSY 0u
#define SONNPLAN_WAIT_EVENT 1u
#define SONNPLAN_WAIT_SPIN_THEN_BLOCK 2u

#define SONNPLAN_TYPE_NAME_OBSTACLE "sonnplan::Obstacle"
#define SONNPLAN_TYPE_NAME_PLAN_REQUEST "sonnplan::PlanRequest"
#define SONNPLAN_TYPE_NAME_PLAN_RESPONSE "sonnplan::PlanResponse"
#define SONNPLAN_TYPE_NAME_STATUS_REQUEST "sonnplan::StatusRequest"
#define SONNPLAN_TYPE_NAME_STATUS_RESPONSE "sonnplan::StatusResponse"
#define SONNPLAN_TYPE_NAME_GRAPH_NOTICE "sonnplan::GraphNotice"
#define SONNPLAN_TYPE_NAME_SWAP_STATE "sonnplan::SwapState"
#define SONNPLAN_REASON_BYTES 256

/* SwapState.refusal_code */
typedef enum SonnplanRefusalCode {
    SONNPLAN_REFUSAL_NONE = 0,
    SONNPLAN_REFUSAL_INVALID = 1,
    SONNPLAN_REFUSAL_DOF_MISMATCH = 2,
    SONNPLAN_REFUSAL_ROBOT_MISMATCH = 3,
    SONNPLAN_REFUSAL_NOT_NEWER = 4,
    SONNPLAN_REFUSAL_NOTICE_MISMATCH = 5,
    SONNPLAN_REFUSAL_BAD_PATH = 6,
    SONNPLAN_REFUSAL_UNSERVABLE = 7
} SonnplanRefusalCode;

/* PlanResponse.status */
typedef enum SonnplanStatus {
    SONNPLAN_OK = 0,                /* collision-checked path: start, neurons, goal */
    SONNPLAN_INVALID_REQUEST = 1,   /* NaN/inf, dof, flags, deadline 0, non-zero padding; see detail */
    SONNPLAN_OUT_OF_LIMITS = 2,     /* a joint outside its limits; detail_index = joint */
    SONNPLAN_START_UNREACHABLE = 3, /* start farther than the snap distance from every neuron */
    SONNPLAN_GOAL_UNREACHABLE = 4,  /* goal farther than the snap distance from every neuron */
    SONNPLAN_NO_PATH = 5,           /* start and goal neurons not connected */
    SONNPLAN_IN_COLLISION = 6,      /* no collision-free path found */
    SONNPLAN_DEADLINE_EXCEEDED = 7, /* deadline passed before a free path was found */
    SONNPLAN_NOT_READY = 8,         /* no graph loaded */
    SONNPLAN_PATH_TOO_LONG = 9,     /* more than SONNPLAN_MAX_WAYPOINTS rows needed */
    SONNPLAN_INTERNAL = 10          /* service bug; it keeps serving */
} SonnplanStatus;

/* PlanResponse.detail */
typedef enum SonnplanDetail {
    SONNPLAN_DETAIL_NONE = 0,
    SONNPLAN_DETAIL_DOF_MISMATCH = 1,
    SONNPLAN_DETAIL_UNKNOWN_FLAGS = 2,
    SONNPLAN_DETAIL_ZERO_DEADLINE = 3,
    SONNPLAN_DETAIL_NON_FINITE_START = 4,
    SONNPLAN_DETAIL_NON_FINITE_GOAL = 5,
    SONNPLAN_DETAIL_UNUSED_JOINTS_NOT_ZERO = 6,
    SONNPLAN_DETAIL_OBSTACLES_UNSUPPORTED = 7,    /* obstacles sent, but the service checks no robot model */
    SONNPLAN_DETAIL_OBSTACLES_NOT_ZERO = 8,       /* obstacle fields set without SONNPLAN_FLAG_OBSTACLES */
    SONNPLAN_DETAIL_START_OUT_OF_LIMITS = 9,
    SONNPLAN_DETAIL_GOAL_OUT_OF_LIMITS = 10,
    SONNPLAN_DETAIL_START_IN_COLLISION = 11,      /* detail_index 0 = static scene, k+1 = obstacle k */
    SONNPLAN_DETAIL_GOAL_IN_COLLISION = 12,       /* as above */
    SONNPLAN_DETAIL_START_SEGMENT_COLLIDES = 13,  /* no free straight segment start -> a near neuron */
    SONNPLAN_DETAIL_GOAL_SEGMENT_COLLIDES = 14,   /* no free straight segment near neuron -> goal */
    SONNPLAN_DETAIL_OBSTACLE_NON_FINITE = 15,     /* detail_index = obstacle */
    SONNPLAN_DETAIL_OBSTACLE_BAD_SIZE = 16,       /* detail_index = obstacle */
    SONNPLAN_DETAIL_OBSTACLE_UNKNOWN_KIND = 17,   /* detail_index = obstacle */
    SONNPLAN_DETAIL_TOO_MANY_OBSTACLES = 18,      /* n_obstacles > SONNPLAN_MAX_OBSTACLES */
    SONNPLAN_DETAIL_OBSTACLE_UNUSED_NOT_ZERO = 19,/* detail_index = obstacle */
    SONNPLAN_DETAIL_FLAG_COMBINATION = 20,        /* flags that cannot go together */
    SONNPLAN_DETAIL_BRIDGE_EXHAUSTED = 21,        /* *_UNREACHABLE: bridge spent its node budget */
    SONNPLAN_DETAIL_BRIDGE_DEADLINE = 22          /* *_UNREACHABLE: deadline passed while bridging */
} SonnplanDetail;

/* Request-time obstacle, robot base frame, metres. Unused fields of a kind and
 * unused slots must be zero. */
typedef struct SonnplanObstacle {
    uint32_t kind;           /* SONNPLAN_OBSTACLE_BOX or SONNPLAN_OBSTACLE_SPHERE */
    uint32_t _pad;           /* 0 */
    float center[3];         /* centre (m) */
    float half_extents[3];   /* box half extents (m) > 0; sphere: radius in [0], rest 0 */
    float rotation[4];       /* box orientation quaternion x, y, z, w; all 0 = identity; sphere: 0 */
} SonnplanObstacle;

typedef struct SonnplanPlanRequest {
    uint64_t id;
    uint64_t reply_token;
    uint32_t dof;
    uint32_t flags;
    uint32_t deadline_us;
    uint32_t n_obstacles;    /* obstacles[0..n_obstacles] used (<= SONNPLAN_MAX_OBSTACLES); needs SONNPLAN_FLAG_OBSTACLES */
    float start[SONNPLAN_MAX_DOF];
    float goal[SONNPLAN_MAX_DOF];
    SonnplanObstacle obstacles[SONNPLAN_MAX_OBSTACLES]; /* the whole arm (every link capsule and the
                                                          * tool) is kept clear of them along the
                                                          * returned path; slots from n_obstacles on = 0 */
} SonnplanPlanRequest;

typedef struct SonnplanPlanResponse {
    uint64_t id;
    uint64_t graph_version;
    uint32_t status;
    uint32_t dof;
    uint32_t n_waypoints;
    uint32_t compute_ns;
    uint32_t detail;
    uint32_t detail_index;
    uint32_t searches;       /* graph searches run */
    uint32_t excluded_edges; /* edges excluded because they collided */
    uint32_t done_flags;     /* request flags carried out to completion (SMOOTH only if finished) */
    uint32_t raw_waypoints;  /* rows before smoothing */
    float path_length;       /* joint-space length of the returned path (rad) */
    float duration_s;        /* timed trajectory's duration (s), 0 unless TIMED done */
    float waypoints[SONNPLAN_MAX_WAYPOINTS][SONNPLAN_MAX_DOF];
    float times[SONNPLAN_MAX_WAYPOINTS];  /* TIMED done: centre of waypoint i's blend (s), times[0] = blends[0]/2 */
    float blends[SONNPLAN_MAX_WAYPOINTS]; /* TIMED done: duration of waypoint i's parabolic blend (s);
                                           * sample with sonnplan_trajectory_sample */
    uint32_t edges_checked;  /* edges an obstacle may block that the exact check decided */
    uint32_t bridge_nodes;   /* nodes grown by bridges (ends and cuts), 0 = none */
} SonnplanPlanResponse;

typedef struct SonnplanStatusRequest {
    uint64_t reserved;
} SonnplanStatusRequest;

typedef struct SonnplanSwapState {
    uint64_t active_version;
    uint64_t active_checksum;
    uint64_t swaps;
    uint64_t refusals;
    uint64_t last_swap_pause_ns;
    uint64_t max_swap_pause_ns;
    uint64_t last_publish_to_active_ns;
    uint64_t last_refusal_version;
    uint64_t notices;
    uint64_t loading_version;
    uint32_t refusal_code; /* SonnplanRefusalCode */
    uint32_t reason_len;
    uint32_t active_path_len;
    uint32_t _pad;
    uint8_t active_path[SONNPLAN_PATH_BYTES];
    uint8_t reason[SONNPLAN_REASON_BYTES];
} SonnplanSwapState;

typedef struct SonnplanStatusResponse {
    uint32_t pid;
    uint32_t wait_mode;
    uint64_t uptime_ms;
    uint64_t graph_version;
    uint32_t ready;
    uint32_t dof;
    uint32_t n_neurons;
    uint32_t n_edges;
    uint64_t requests;
    uint64_t statuses[SONNPLAN_STATUS_SLOTS];
    uint64_t compute_hist[SONNPLAN_HIST_BUCKETS];
    uint32_t graph_path_len;
    uint32_t _pad;
    uint8_t graph_path[SONNPLAN_PATH_BYTES];
    SonnplanSwapState swap;
    uint64_t bridged;        /* OK answers with a bridged start or goal */
} SonnplanStatusResponse;

typedef struct SonnplanGraphNotice {
    uint64_t version;           /* == the file header's graph_version */
    uint64_t size;              /* == the file length */
    uint64_t checksum;          /* == the header's payload CRC-32 */
    uint32_t path_len;
    uint32_t dof;
    uint64_t published_unix_ns; /* publisher's clock at send */
    uint32_t publisher_pid;
    uint32_t _pad;
    uint8_t path[SONNPLAN_PATH_BYTES]; /* absolute, UTF-8 */
} SonnplanGraphNotice;

#if defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L
_Static_assert(sizeof(SonnplanObstacle) == 48, "Obstacle layout");
_Static_assert(sizeof(SonnplanPlanRequest) == 480, "PlanRequest layout");
_Static_assert(sizeof(SonnplanPlanResponse) == 10312, "PlanResponse layout");
_Static_assert(sizeof(SonnplanGraphNotice) == 304, "GraphNotice layout");
_Static_assert(sizeof(SonnplanSwapState) == 608, "SwapState layout");
#endif

#endif /* SONNPLAN_H */
