/* A C controller that plans over shared memory: links libsonnplan_capi.
 *
 * usage: plan PREFIX START_CSV GOAL_CSV [--flags N] [--deadline-us N]
 *             [--box cx,cy,cz,hx,hy,hz] [--sphere cx,cy,cz,r] [--spin] [--bench N]
 * prints: STATUS DETAIL detail_index n_waypoints graph_version done_flags,
 *         then one line per waypoint (and "times ...", "blends ..." and
 *         "trajectory <duration> <peak |qd|> <peak |qdd|> <end q...>" sampled at
 *         500 Hz when FLAG_TIMED was done);
 *         with --bench N: N more identical requests and "bench N p50 p90 p99 max" (µs).
 * exit: 0 status OK, 1 refused (status says why), 2 API error (message on stderr).
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "sonnplan_client.h"

static int parse_csv(const char *s, float *out, int max) {
    int n = 0;
    while (*s && n < max) {
        char *end;
        out[n++] = strtof(s, &end);
        if (end == s) return -1;
        s = (*end == ',') ? end + 1 : end;
    }
    return n;
}

static double now_us(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e6 + t.tv_nsec * 1e-3;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* 10312 bytes: static, not on the stack. */
static SonnplanPlanResponse resp;

int main(int argc, char **argv) {
    if (argc < 4) {
        fprintf(stderr, "usage: %s PREFIX START_CSV GOAL_CSV [options]\n", argv[0]);
        return 2;
    }
    float start[SONNPLAN_MAX_DOF], goal[SONNPLAN_MAX_DOF];
    int dof = parse_csv(argv[2], start, SONNPLAN_MAX_DOF);
    if (dof < 1 || parse_csv(argv[3], goal, SONNPLAN_MAX_DOF) != dof) {
        fprintf(stderr, "start and goal need the same number of joints (1..%d)\n", SONNPLAN_MAX_DOF);
        return 2;
    }
    SonnplanObstacle obs[SONNPLAN_MAX_OBSTACLES];
    memset(obs, 0, sizeof obs); /* unused fields must be 0 */
    uint32_t n_obs = 0, flags = 0, deadline_us = SONNPLAN_DEFAULT_DEADLINE_US;
    long bench = 0;
    SonnplanClientOptions opts;
    sonnplan_client_options_default(&opts);
    opts.connect_timeout_ms = 5000;
    for (int i = 4; i < argc; ++i) {
        float v[6];
        if (!strcmp(argv[i], "--flags") && i + 1 < argc) {
            flags = (uint32_t)strtoul(argv[++i], NULL, 0);
        } else if (!strcmp(argv[i], "--deadline-us") && i + 1 < argc) {
            deadline_us = (uint32_t)strtoul(argv[++i], NULL, 0);
        } else if (!strcmp(argv[i], "--bench") && i + 1 < argc) {
            bench = strtol(argv[++i], NULL, 0);
        } else if (!strcmp(argv[i], "--spin")) {
            opts.wait = SONNPLAN_CLIENT_WAIT_SPIN;
        } else if (!strcmp(argv[i], "--box") && i + 1 < argc && n_obs < SONNPLAN_MAX_OBSTACLES &&
                   parse_csv(argv[++i], v, 6) == 6) {
            SonnplanObstacle *o = &obs[n_obs++];
            o->kind = SONNPLAN_OBSTACLE_BOX;
            memcpy(o->center, v, sizeof o->center);
            memcpy(o->half_extents, v + 3, sizeof o->half_extents);
        } else if (!strcmp(argv[i], "--sphere") && i + 1 < argc && n_obs < SONNPLAN_MAX_OBSTACLES &&
                   parse_csv(argv[++i], v, 4) == 4) {
            SonnplanObstacle *o = &obs[n_obs++];
            o->kind = SONNPLAN_OBSTACLE_SPHERE;
            memcpy(o->center, v, sizeof o->center);
            o->half_extents[0] = v[3];
        } else {
            fprintf(stderr, "bad option %s\n", argv[i]);
            return 2;
        }
    }

    SonnplanClient *c = sonnplan_client_open(argv[1], &opts);
    if (!c) {
        fprintf(stderr, "open: %s\n", sonnplan_last_error());
        return 2;
    }
    int32_t e = sonnplan_plan(c, start, goal, (uint32_t)dof, obs, n_obs, flags, deadline_us, 1000000, &resp);
    if (e != SONNPLAN_E_OK) {
        fprintf(stderr, "plan: %s\n", sonnplan_last_error());
        sonnplan_client_close(c);
        return 2;
    }
    printf("%s %s %u %u %#llx %u\n", sonnplan_status_name(resp.status), sonnplan_detail_name(resp.detail),
           resp.detail_index, resp.n_waypoints, (unsigned long long)resp.graph_version, resp.done_flags);
    for (uint32_t i = 0; i < resp.n_waypoints; ++i) {
        for (uint32_t j = 0; j < resp.dof; ++j) printf(j ? " %.9g" : "%.9g", resp.waypoints[i][j]);
        printf("\n");
    }
    if (resp.done_flags & SONNPLAN_FLAG_TIMED) {
        printf("times");
        for (uint32_t i = 0; i < resp.n_waypoints; ++i) printf(" %.9g", resp.times[i]);
        printf("\nblends");
        for (uint32_t i = 0; i < resp.n_waypoints; ++i) printf(" %.9g", resp.blends[i]);
        printf("\n");
        /* Run it at 500 Hz as a controller would: peak |qd|, |qdd| and the end state. */
        double end = 0.0, q[SONNPLAN_MAX_DOF], qd[SONNPLAN_MAX_DOF], qdd[SONNPLAN_MAX_DOF];
        double peak_v = 0.0, peak_a = 0.0;
        sonnplan_trajectory_duration(&resp, &end);
        for (long k = 0; k <= (long)(end * 500.0) + 1; ++k) {
            double t = k / 500.0 < end ? k / 500.0 : end;
            sonnplan_trajectory_sample(&resp, t, q, qd, qdd);
            for (uint32_t j = 0; j < resp.dof; ++j) {
                if (fabs(qd[j]) > peak_v) peak_v = fabs(qd[j]);
                if (fabs(qdd[j]) > peak_a) peak_a = fabs(qdd[j]);
            }
        }
        printf("trajectory %.9g %.9g %.9g", end, peak_v, peak_a);
        for (uint32_t j = 0; j < resp.dof; ++j) printf(" %.9g", q[j]);
        printf("\n");
    }
    int rc = resp.status == SONNPLAN_OK ? 0 : 1;

    if (bench > 0) {
        double *rt = malloc((size_t)bench * sizeof *rt);
        if (!rt) return 2;
        for (long k = 0; k < bench; ++k) {
            double t0 = now_us();
            e = sonnplan_plan(c, start, goal, (uint32_t)dof, obs, n_obs, flags, deadline_us, 1000000, &resp);
            rt[k] = now_us() - t0;
            if (e != SONNPLAN_E_OK) {
                fprintf(stderr, "bench request %ld: %s\n", k, sonnplan_last_error());
                free(rt);
                sonnplan_client_close(c);
                return 2;
            }
        }
        qsort(rt, (size_t)bench, sizeof *rt, cmp_double);
        printf("bench %ld p50 %.1f p90 %.1f p99 %.1f max %.1f\n", bench, rt[bench / 2],
               rt[bench * 9 / 10], rt[bench * 99 / 100], rt[bench - 1]);
        free(rt);
    }
    sonnplan_client_close(c);
    return rc;
}
