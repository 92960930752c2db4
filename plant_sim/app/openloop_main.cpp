// ufm_openloop: the plant without a controller, to study the models. A torque history goes in,
// the true state history comes out as CSV, one row per output period:
//   ufm_openloop --config config/ufm.ini --model amm|bullet [--torque tau.csv] [--out state.csv]
//                [--duration S] [--rate HZ] [--theta0 TH1,TH2] [--brakes]
// The torque file has rows "t,tau1,tau2" [s, N m, N m] with increasing t (a header line is
// allowed); the torque is held from one row to the next (zero-order hold, like a controller).
// Without --torque the torques are zero. The start pose is the scenario's (reference at t = 0
// plus the offset) unless --theta0 gives one; the carrier moves as the scenario says.
#include <getopt.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

extern "C" {
#include "ufm/plant/plant.h"
}

namespace {

struct Row {
    double t, tau[2];
};

int read_torques(const char *path, std::vector<Row> *rows)
{
    std::FILE *f = std::fopen(path, "r");
    if (!f) {
        std::fprintf(stderr, "ufm_openloop: cannot read %s: %s\n", path, std::strerror(errno));
        return -1;
    }
    char line[512];
    int n = 0;
    while (std::fgets(line, sizeof line, f)) {
        ++n;
        Row r;
        char extra;
        if (std::sscanf(line, "%lf,%lf,%lf %c", &r.t, &r.tau[0], &r.tau[1], &extra) != 3) {
            if (n == 1 || line[0] == '#' || line[0] == '\n')
                continue;  // header or comment
            std::fprintf(stderr, "ufm_openloop: %s line %d: expected t,tau1,tau2\n", path, n);
            std::fclose(f);
            return -1;
        }
        if (!std::isfinite(r.t) || !std::isfinite(r.tau[0]) || !std::isfinite(r.tau[1]) ||
            (!rows->empty() && r.t <= rows->back().t)) {
            std::fprintf(stderr, "ufm_openloop: %s line %d: non-finite value or time not increasing\n", path, n);
            std::fclose(f);
            return -1;
        }
        rows->push_back(r);
    }
    std::fclose(f);
    return 0;
}

}  // namespace

int main(int argc, char **argv)
{
    const char *config = nullptr, *torque = nullptr, *out = "-";
    int model = -1, brakes = 0, have_theta0 = 0;
    double duration = -1.0, rate = 1000.0, theta0[2] = {0, 0};
    static const struct option opts[] = {
        {"config", required_argument, nullptr, 'c'}, {"model", required_argument, nullptr, 'm'},
        {"torque", required_argument, nullptr, 't'}, {"out", required_argument, nullptr, 'o'},
        {"duration", required_argument, nullptr, 'd'}, {"rate", required_argument, nullptr, 'r'},
        {"theta0", required_argument, nullptr, 'a'}, {"brakes", no_argument, nullptr, 'b'},
        {"help", no_argument, nullptr, 'h'},          {nullptr, 0, nullptr, 0}};
    for (int o; (o = getopt_long(argc, argv, "c:m:t:o:d:r:a:bh", opts, nullptr)) != -1;) {
        char *end = nullptr;
        switch (o) {
        case 'c': config = optarg; break;
        case 'm':
            if (ufm_plant_model_parse(optarg, &model) != 0) {
                std::fprintf(stderr, "ufm_openloop: --model '%s': use bullet or amm\n", optarg);
                return 2;
            }
            break;
        case 't': torque = optarg; break;
        case 'o': out = optarg; break;
        case 'd':
            duration = std::strtod(optarg, &end);
            if (*end || !(duration > 0)) { std::fprintf(stderr, "ufm_openloop: bad --duration\n"); return 2; }
            break;
        case 'r':
            rate = std::strtod(optarg, &end);
            if (*end || !(rate > 0)) { std::fprintf(stderr, "ufm_openloop: bad --rate\n"); return 2; }
            break;
        case 'a':
            if (std::sscanf(optarg, "%lf,%lf", &theta0[0], &theta0[1]) != 2) {
                std::fprintf(stderr, "ufm_openloop: --theta0 needs TH1,TH2 [rad]\n");
                return 2;
            }
            have_theta0 = 1;
            break;
        case 'b': brakes = 1; break;
        case 'h':
            std::printf("usage: ufm_openloop --config FILE [--model bullet|amm] [--torque CSV] [--out CSV]\n"
                        "       [--duration S] [--rate HZ] [--theta0 TH1,TH2] [--brakes]\n");
            return 0;
        default: return 2;
        }
    }
    if (!config || optind != argc) {
        std::fprintf(stderr, "ufm_openloop: --config FILE is required (see --help)\n");
        return 2;
    }
    ufm_plant_config_t cfg;
    char err[512];
    if (ufm_plant_config_load(config, &cfg, err, sizeof err) != UFM_CFG_OK) {
        std::fprintf(stderr, "ufm_openloop: %s\n", err);
        return 2;
    }
    if (model >= 0)
        cfg.plant.model = model;
    std::vector<Row> rows;
    if (torque && read_torques(torque, &rows) != 0)
        return 2;
    if (duration <= 0)
        duration = rows.empty() ? cfg.scenario.duration : rows.back().t;
    if (!have_theta0 && ufm_plant_initial_pose(&cfg, theta0, err, sizeof err) != 0) {
        std::fprintf(stderr, "ufm_openloop: %s; give --theta0\n", err);
        return 2;
    }
    ufm_plant_t *plant = ufm_plant_create(&cfg, theta0, err, sizeof err);
    if (!plant) {
        std::fprintf(stderr, "ufm_openloop: %s\n", err);
        return 2;
    }
    std::FILE *f = std::strcmp(out, "-") == 0 ? stdout : std::fopen(out, "w");
    if (!f) {
        std::fprintf(stderr, "ufm_openloop: cannot write %s: %s\n", out, std::strerror(errno));
        ufm_plant_destroy(plant);
        return 2;
    }
    std::fprintf(f, "t,theta1,theta2,dtheta1,dtheta2,q1,q2,dq1,dq2,w_tip,x_task,y_task,x_world,y_world,"
                    "tau1,tau2,strain1,strain2,energy\n");
    const double dt = 1.0 / rate;
    const long n = std::lround(duration / dt);
    size_t k_row = 0;
    int rc = 0;
    for (long k = 0; k <= n; ++k) {
        ufm_plant_truth_state_t s;
        ufm_plant_truth(plant, &s);
        std::fprintf(f, "%.6f,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,"
                        "%.12g,%.12g,%.12g,%.12g,%.12g\n",
                     s.t, s.theta[0], s.theta[1], s.dtheta[0], s.dtheta[1], s.q[0], s.q[1], s.dq[0], s.dq[1],
                     s.w_tip, s.ee_task[0], s.ee_task[1], s.ee_world[0], s.ee_world[1], s.tau_applied[0],
                     s.tau_applied[1], s.strain[0], s.strain[1], s.energy);
        if (k == n)
            break;
        const double t = k * dt;
        while (k_row + 1 < rows.size() && rows[k_row + 1].t <= t + 1e-12)
            ++k_row;
        double tau[2] = {0.0, 0.0};
        if (!rows.empty() && t + 1e-12 >= rows[0].t) {
            tau[0] = rows[k_row].tau[0];
            tau[1] = rows[k_row].tau[1];
        }
        if (ufm_plant_advance(plant, tau, brakes, dt, err, sizeof err) != 0) {
            std::fprintf(stderr, "ufm_openloop: %s\n", err);
            rc = 1;
            break;
        }
    }
    if (f != stdout)
        std::fclose(f);
    ufm_plant_destroy(plant);
    return rc;
}
