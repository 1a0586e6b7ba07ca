// A C++ controller that plans over shared memory: a small RAII wrapper over
// libsonnplan_capi (C API, sonnplan_client.h); same arguments and output as
// ipc/examples/c/plan.c.
//
// usage: plan_cpp PREFIX START_CSV GOAL_CSV [--flags N] [--deadline-us N]
//                 [--box cx,cy,cz,hx,hy,hz] [--sphere cx,cy,cz,r] [--spin] [--bench N]
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sonnplan_client.h"

namespace sonnplan {

// Thrown for API errors (not for plans the service refused: see status()).
struct Error : std::runtime_error {
    int32_t code;
    Error(int32_t c, const std::string &what) : std::runtime_error(what), code(c) {}
};

// One client, bound to the thread that created it (iceoryx2 ports are not
// thread-safe); movable, not copyable.
class Client {
  public:
    explicit Client(const std::string &prefix, const SonnplanClientOptions *opts = nullptr)
        : c_(sonnplan_client_open(prefix.c_str(), opts)) {
        if (!c_) throw Error(sonnplan_last_error_code(), sonnplan_last_error());
    }

    // Plans into `out` (no allocation); throws on API errors.
    void plan(const float *start, const float *goal, uint32_t dof, const SonnplanObstacle *obs,
              uint32_t n_obs, uint32_t flags, uint32_t deadline_us, uint64_t timeout_us,
              SonnplanPlanResponse &out) {
        int32_t e = sonnplan_plan(c_.get(), start, goal, dof, obs, n_obs, flags, deadline_us,
                                  timeout_us, &out);
        if (e != SONNPLAN_E_OK) throw Error(e, sonnplan_last_error());
    }

  private:
    struct Close {
        void operator()(SonnplanClient *c) const { sonnplan_client_close(c); }
    };
    std::unique_ptr<SonnplanClient, Close> c_;
};

}  // namespace sonnplan

static std::vector<float> parse_csv(const std::string &s) {
    std::vector<float> v;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ',')) v.push_back(std::stof(item));
    return v;
}

int main(int argc, char **argv) try {
    if (argc < 4) {
        std::fprintf(stderr, "usage: %s PREFIX START_CSV GOAL_CSV [options]\n", argv[0]);
        return 2;
    }
    const std::vector<float> start = parse_csv(argv[2]), goal = parse_csv(argv[3]);
    if (start.empty() || start.size() != goal.size() || start.size() > SONNPLAN_MAX_DOF) {
        std::fprintf(stderr, "start and goal need the same number of joints (1..%d)\n",
                     SONNPLAN_MAX_DOF);
        return 2;
    }
    std::array<SonnplanObstacle, SONNPLAN_MAX_OBSTACLES> obs{};  // zeroed: unused fields must be 0
    uint32_t n_obs = 0, flags = 0, deadline_us = SONNPLAN_DEFAULT_DEADLINE_US;
    long bench = 0;
    SonnplanClientOptions opts;
    sonnplan_client_options_default(&opts);
    opts.connect_timeout_ms = 5000;
    for (int i = 4; i < argc; ++i) {
        const std::string a = argv[i];
        const bool has = i + 1 < argc;
        if (a == "--flags" && has) {
            flags = static_cast<uint32_t>(std::stoul(argv[++i], nullptr, 0));
        } else if (a == "--deadline-us" && has) {
            deadline_us = static_cast<uint32_t>(std::stoul(argv[++i]));
        } else if (a == "--bench" && has) {
            bench = std::stol(argv[++i]);
        } else if (a == "--spin") {
            opts.wait = SONNPLAN_CLIENT_WAIT_SPIN;
        } else if ((a == "--box" || a == "--sphere") && has && n_obs < obs.size()) {
            const std::vector<float> v = parse_csv(argv[++i]);
            SonnplanObstacle &o = obs[n_obs++];
            if (a == "--box" && v.size() == 6) {
                o.kind = SONNPLAN_OBSTACLE_BOX;
                std::copy(v.begin(), v.begin() + 3, o.center);
                std::copy(v.begin() + 3, v.end(), o.half_extents);
            } else if (a == "--sphere" && v.size() == 4) {
                o.kind = SONNPLAN_OBSTACLE_SPHERE;
                std::copy(v.begin(), v.begin() + 3, o.center);
                o.half_extents[0] = v[3];
            } else {
                std::fprintf(stderr, "bad %s\n", a.c_str());
                return 2;
            }
        } else {
            std::fprintf(stderr, "bad option %s\n", a.c_str());
            return 2;
        }
    }

    sonnplan::Client client(argv[1], &opts);
    // 10312 bytes, reused for every request: no allocation in the loop.
    auto resp = std::make_unique<SonnplanPlanResponse>();
    const auto dof = static_cast<uint32_t>(start.size());
    client.plan(start.data(), goal.data(), dof, obs.data(), n_obs, flags, deadline_us, 1000000, *resp);
    const SonnplanPlanResponse &r = *resp;
    std::printf("%s %s %u %u %#llx %u\n", sonnplan_status_name(r.status),
                sonnplan_detail_name(r.detail), r.detail_index, r.n_waypoints,
                static_cast<unsigned long long>(r.graph_version), r.done_flags);
    for (uint32_t i = 0; i < r.n_waypoints; ++i) {
        for (uint32_t j = 0; j < r.dof; ++j) std::printf(j ? " %.9g" : "%.9g", r.waypoints[i][j]);
        std::printf("\n");
    }
    if (r.done_flags & SONNPLAN_FLAG_TIMED) {
        std::printf("times");
        for (uint32_t i = 0; i < r.n_waypoints; ++i) std::printf(" %.9g", r.times[i]);
        std::printf("\n");
    }
    const int rc = r.status == SONNPLAN_OK ? 0 : 1;

    if (bench > 0) {
        std::vector<double> rt(static_cast<size_t>(bench));
        for (auto &x : rt) {
            const auto t0 = std::chrono::steady_clock::now();
            client.plan(start.data(), goal.data(), dof, obs.data(), n_obs, flags, deadline_us,
                        1000000, *resp);
            x = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0)
                    .count();
        }
        std::sort(rt.begin(), rt.end());
        const size_t n = rt.size();
        std::printf("bench %zu p50 %.1f p90 %.1f p99 %.1f max %.1f\n", n, rt[n / 2], rt[n * 9 / 10],
                    rt[n * 99 / 100], rt[n - 1]);
    }
    return rc;
} catch (const sonnplan::Error &e) {
    std::fprintf(stderr, "sonnplan error %d: %s\n", e.code, e.what());
    return 2;
} catch (const std::exception &e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
}
