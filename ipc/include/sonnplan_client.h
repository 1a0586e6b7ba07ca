/* sonnplan C client: plan over iceoryx2 shared memory from C or C++.
 *
 * Link libsonnplan_capi (crate ipc/capi: `cargo build --release -p sonnplan-capi`):
 *   cc  app.c   -I ipc/include -L target/release -lsonnplan_capi -Wl,-rpath,target/release
 *   c++ app.cpp -I ipc/include target/release/libsonnplan_capi.a -lpthread -ldl -lm -lrt
 *
 *   SonnplanClient *c = sonnplan_client_open("sonnplan/", NULL);
 *   if (!c) { fprintf(stderr, "%s\n", sonnplan_last_error()); return 1; }
 *   static SonnplanPlanResponse r;   (10312 bytes: keep it off small stacks)
 *   if (sonnplan_plan(c, start, goal, 6, NULL, 0, 0, SONNPLAN_DEFAULT_DEADLINE_US, 1000000, &r) == SONNPLAN_E_OK
 *       && r.status == SONNPLAN_OK) { ... r.waypoints[0 .. r.n_waypoints) ... }
 *   sonnplan_client_close(c);
 *
 * Conventions:
 * - int32_t results are SONNPLAN_E_OK (0) or a SonnplanError; then
 *   sonnplan_last_error() says what was wrong. A plan the service refused is
 *   not an API error: SONNPLAN_E_OK, and response.status / .detail say why.
 * - No panic or exception leaves the library (a bug becomes SONNPLAN_E_PANIC).
 * - Threads: a client belongs to the thread that opened it (iceoryx2's ipc
 *   ports are not thread-safe). Calls on it from another thread return
 *   SONNPLAN_E_WRONG_THREAD and do nothing. Open one client per thread;
 *   clients on different threads run concurrently.
 * - Per request nothing is allocated: the request goes straight into the
 *   loaned shared-memory sample, the response is copied once out of it.
 * ipc/capi/tests/header.rs checks every declaration below against the Rust.
 */
#ifndef SONNPLAN_CLIENT_H
#define SONNPLAN_CLIENT_H

#include <stdint.h>

#include "sonnplan.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Results of the int32_t functions. */
typedef enum SonnplanError {
    SONNPLAN_E_OK = 0,
    SONNPLAN_E_NULL_ARGUMENT = 1, /* a required pointer is NULL */
    SONNPLAN_E_BAD_ARGUMENT = 2,  /* dof, obstacle count, timeout 0, wait mode, prefix not UTF-8 */
    SONNPLAN_E_NOT_FOUND = 3,     /* no service under the prefix: is `sonnplan serve` running? */
    SONNPLAN_E_TIMEOUT = 4,       /* no response within the timeout (server busy, dead, restarting) */
    SONNPLAN_E_IPC = 5,           /* an iceoryx2 call failed */
    SONNPLAN_E_CONFIG = 6,        /* the iceoryx2 config file could not be loaded, or the runtime directory or shared memory is not this user's */
    SONNPLAN_E_WRONG_THREAD = 7,  /* the client was opened on another thread */
    SONNPLAN_E_PANIC = 8          /* a bug inside the library, caught at the boundary */
} SonnplanError;

#define SONNPLAN_CLIENT_WAIT_EVENT 0u /* block on the client's own response event */
#define SONNPLAN_CLIENT_WAIT_SPIN 1u  /* poll the pending response: lowest latency, burns a core */

typedef struct SonnplanClientOptions {
    uint32_t wait;               /* SONNPLAN_CLIENT_WAIT_* (default EVENT) */
    uint32_t notify_server;      /* non-zero (default): notify the request event after sending */
    uint32_t connect_timeout_ms; /* wait this long for the service to appear; 0 (default) = try once */
    uint32_t reserved;           /* 0 */
    const char *iceoryx2_config; /* iceoryx2 config file; NULL (default) = built-in defaults */
} SonnplanClientOptions;

/* Opaque client. */
typedef struct SonnplanClient SonnplanClient;

/* Fills *out with the defaults. Any thread. */
void sonnplan_client_options_default(SonnplanClientOptions *out);

/* Connects under prefix (NULL = "sonnplan/") with opts (NULL = defaults).
 * NULL on failure (sonnplan_last_error_code(): SONNPLAN_E_NOT_FOUND if no server).
 * Any thread; the client belongs to the calling thread. */
SonnplanClient *sonnplan_client_open(const char *prefix, const SonnplanClientOptions *opts);

/* Plans start -> goal (dof joints, rad) around obstacles[0..n_obstacles)
 * (FLAG_OBSTACLES is added when n_obstacles > 0), with SONNPLAN_FLAG_* flags,
 * the service's budget deadline_us, waiting up to timeout_us (> 0).
 * On SONNPLAN_E_OK *out_response holds the answer: every field before
 * waypoints, waypoints, times and blends [0..n_waypoints) (one copy
 * out of shared memory); later rows are left untouched.
 * Only on the client's thread. */
int32_t sonnplan_plan(SonnplanClient *client, const float *start, const float *goal, uint32_t dof,
                      const SonnplanObstacle *obstacles, uint32_t n_obstacles, uint32_t flags,
                      uint32_t deadline_us, uint64_t timeout_us,
                      SonnplanPlanResponse *out_response);

/* The timed trajectory (FLAG_TIMED done) of a response from sonnplan_plan at
 * t s from the start: dof positions (rad) into q and, unless NULL, velocities
 * (rad/s) into qd and accelerations (rad/s^2) into qdd. Linear segments with
 * parabolic blends (sonnplan.h, blends[]); before 0 the start, from the end
 * on the goal, at rest. SONNPLAN_E_BAD_ARGUMENT if not OK or not timed.
 * Any thread; allocates nothing. */
int32_t sonnplan_trajectory_sample(const SonnplanPlanResponse *response, double t, double *q,
                                   double *qd, double *qdd);

/* *out = when the timed trajectory of response ends (s). Any thread. */
int32_t sonnplan_trajectory_duration(const SonnplanPlanResponse *response, double *out);

/* The service's state and counters. Only on the client's thread. */
int32_t sonnplan_status(SonnplanClient *client, uint64_t timeout_us, SonnplanStatusResponse *out);

/* Closes and frees the client; NULL is a no-op. Only on the client's thread
 * (from another: SONNPLAN_E_WRONG_THREAD, the client stays open). */
int32_t sonnplan_client_close(SonnplanClient *client);

/* Message of this thread's last failed call ("" if none); valid until this
 * thread's next failing call. Any thread. */
const char *sonnplan_last_error(void);

/* Code of this thread's last failed call (SONNPLAN_E_OK if none). Any thread. */
int32_t sonnplan_last_error_code(void);

/* "OK", "NO_PATH", ... ("UNKNOWN" for other values); static strings. Any thread. */
const char *sonnplan_status_name(uint32_t status);

/* "NONE", "FLAG_COMBINATION", ... ("UNKNOWN" for other values); static. Any thread. */
const char *sonnplan_detail_name(uint32_t detail);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* SONNPLAN_CLIENT_H */
