/* The wire contract from C without transport: builds a plan request and
 * checks a response laid out by sonnplan.h (no library needed). To plan over
 * shared memory, link libsonnplan_capi and use sonnplan_client.h: see plan.c. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sonnplan.h"

static void make_request(SonnplanPlanRequest *r, uint64_t id, const float *start,
                         const float *goal, uint32_t dof) {
    memset(r, 0, sizeof *r); /* padding, unused joints and obstacles must be 0 */
    r->id = id;
    r->dof = dof;
    r->deadline_us = SONNPLAN_DEFAULT_DEADLINE_US;
    for (uint32_t j = 0; j < dof; ++j) {
        r->start[j] = start[j];
        r->goal[j] = goal[j];
    }
}

static int check_response(const SonnplanPlanResponse *r, uint64_t id) {
    if (r->id != id) return 1;
    if (r->status != SONNPLAN_OK) return r->status == SONNPLAN_OK ? 0 : 2;
    if (r->n_waypoints < 2 || r->n_waypoints > SONNPLAN_MAX_WAYPOINTS) return 3;
    for (uint32_t i = 0; i < r->n_waypoints; ++i)
        for (uint32_t j = 0; j < r->dof; ++j)
            if (!isfinite(r->waypoints[i][j])) return 4;
    return 0;
}

int main(void) {
    const float s[6] = {0, 0, 0, 0, 0, 0}, g[6] = {0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f};
    static SonnplanPlanRequest req;
    static SonnplanPlanResponse resp;
    make_request(&req, 42, s, g, 6);
    memset(&resp, 0, sizeof resp);
    resp.id = 42;
    resp.status = SONNPLAN_OK;
    resp.dof = 6;
    resp.n_waypoints = 2;
    memcpy(resp.waypoints[0], s, sizeof s);
    memcpy(resp.waypoints[1], g, sizeof g);
    printf("%s %zu %s %zu check %d\n", SONNPLAN_TYPE_NAME_PLAN_REQUEST, sizeof req,
           SONNPLAN_TYPE_NAME_PLAN_RESPONSE, sizeof resp, check_response(&resp, 42));
    return check_response(&resp, 42);
}
