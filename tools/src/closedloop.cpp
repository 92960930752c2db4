// closedloop: the controller's per-cycle computation and the plant in one process, without
// transport: the same configuration, sensor models, control core and physics as the two
// processes in lockstep, but no CAN and no LCM, so that sweeps and tuning run as fast as the
// physics allows. Writes one CSV row per control period with the columns tools/analyze.py uses.
//   closedloop --config FILE [--law NAME] [--model bullet|amm] [--seed N] [--set KEY=V[,V]]...
//              [--out CSV] [--duration S] [--loss P [--burst N] [--hold]]
//              [--cmd-loss P [--cmd-burst N]] [--lag N] [--jitter N] [--no-echo]
// --loss drops each period's sensor sample (joints and gauges together) with probability P, in
// bursts of N periods, from a generator of its own (seeded by --seed): the law then gets the
// last sample marked stale, as the controller process does when a frame is lost; --hold hands
// it over as if new instead (predict_stale = 0), for comparison.
// --cmd-loss P [--cmd-burst N] drops torque commands on their way to the plant the same way (its
// own generator): the plant keeps applying the last command it got, as the plant process does.
// --lag N: the plant applies each command N periods after the one it was computed for (1 is the
// real-time plant: its period starts before the command arrives). The law is told which command
// acted (the plant's echo, JointAngles.applied) unless --no-echo (torque_echo = 0).
// --jitter N delays every sample on its way to the law and every command on its way to the plant
// by 0..N periods more, uniformly (a generator of its own), order kept: the fault transport's
// delay_ms = jitter_ms = N/2 periods on both nodes. A period without a newer sample is stale.
// --set overrides a controller parameter by its library name (e.g. anfsmc.C1=25,25, obs.L=5).
#include <getopt.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

extern "C" {
#include "ctl_config.h"
#include "ctl_config.h"
#include "ufm/ctl/core.h"
#include "ufm/ctl/echo.h"
#include "ufm/reference.h"
#include "ufm/plant/plant.h"
}

namespace {

// A probability in [0, 1) for flag; -1 with a message naming it.
int parse_prob(const char *s, const char *flag, double *v)
{
    char *end = nullptr;
    *v = std::strtod(s, &end);
    if (*end || end == s || !(*v >= 0.0 && *v < 1.0)) {
        std::fprintf(stderr, "closedloop: %s needs 0 <= P < 1, not '%s'\n", flag, s);
        return -1;
    }
    return 0;
}

// An integer in [lo, hi] for flag; -1 with a message naming it.
int parse_count(const char *s, const char *flag, long lo, long hi, long *v)
{
    char *end = nullptr;
    *v = std::strtol(s, &end, 10);
    if (*end || end == s || *v < lo || *v > hi) {
        std::fprintf(stderr, "closedloop: %s needs an integer in [%ld, %ld], not '%s'\n", flag, lo, hi, s);
        return -1;
    }
    return 0;
}

// The next output of a xorshift64* generator.
uint64_t xorshift64s(uint64_t &rng)
{
    rng ^= rng >> 12, rng ^= rng << 25, rng ^= rng >> 27;
    return rng * 2685821657736338717ULL;
}

// Delays of 0..n periods, uniform, in order: a frame never arrives before the one ahead of it.
struct Jitter {
    uint64_t rng;
    long n, last;
    long arrival(long k)
    {
        long d = 0;
        if (n > 0)
            d = static_cast<long>((xorshift64s(rng) >> 33) % static_cast<uint64_t>(n + 1));
        last = k + d > last ? k + d : last;
        return last;
    }
};

// Losses in bursts: each period not already in a burst starts one of n periods with probability
// p, from a generator of its own (xorshift64*).
struct Drops {
    uint64_t rng;
    double p;
    long burst, left;
    long count;
    bool next(long k)
    {
        if (p > 0.0 && k > 0 && left == 0) {
            if (static_cast<double>(xorshift64s(rng) >> 11) * 0x1.0p-53 < p)
                left = burst;
        }
        if (left == 0)
            return false;
        --left;
        ++count;
        return true;
    }
};

int apply_set(ufm_ctl_params_t *p, const char *kv)
{
    char key[96];
    const char *eq = std::strchr(kv, '=');
    if (!eq || eq - kv >= static_cast<long>(sizeof key)) {
        std::fprintf(stderr, "closedloop: --set needs KEY=VALUE[,VALUE], got '%s'\n", kv);
        return -1;
    }
    std::memcpy(key, kv, static_cast<size_t>(eq - kv));
    key[eq - kv] = '\0';
    double v[2];
    int n = std::sscanf(eq + 1, "%lf,%lf", &v[0], &v[1]);
    if (std::strcmp(key, "law") == 0) {
        int law = ufm_ctl_law_parse(eq + 1);
        if (law < 0) {
            std::fprintf(stderr, "closedloop: unknown law '%s'\n", eq + 1);
            return -1;
        }
        v[0] = law;
        n = 1;
    }
    if (n < 1 || ufm_ctl_params_set(p, key, v, n) != UFM_CTL_OK) {
        std::fprintf(stderr, "closedloop: cannot set '%s'\n", kv);
        return -1;
    }
    return 0;
}

}  // namespace

int main(int argc, char **argv)
{
    const char *config = nullptr, *out = "-";
    int model = -1, law = -1;
    long long seed = -1;
    double duration = -1.0;
    const char *sets[64];
    int n_sets = 0;
    double loss = 0.0, cmd_loss = 0.0;
    long burst = 1, cmd_burst = 1, lag = 0, jitter = 0;
    int hold = 0, echo = 1;
    static const struct option opts[] = {
        {"config", required_argument, nullptr, 'c'}, {"law", required_argument, nullptr, 'w'},
        {"model", required_argument, nullptr, 'm'},  {"seed", required_argument, nullptr, 's'},
        {"set", required_argument, nullptr, 'S'},    {"out", required_argument, nullptr, 'o'},
        {"duration", required_argument, nullptr, 'd'}, {"help", no_argument, nullptr, 'h'},
        {"loss", required_argument, nullptr, 'L'},   {"burst", required_argument, nullptr, 'B'},
        {"hold", no_argument, nullptr, 'H'},         {"cmd-loss", required_argument, nullptr, 'C'},
        {"cmd-burst", required_argument, nullptr, 'D'}, {"lag", required_argument, nullptr, 'g'},
        {"no-echo", no_argument, nullptr, 'E'}, {"jitter", required_argument, nullptr, 'J'},
        {nullptr, 0, nullptr, 0}};
    for (int o; (o = getopt_long(argc, argv, "c:w:m:s:S:o:d:hL:B:HC:D:g:EJ:", opts, nullptr)) != -1;) {
        char *end = nullptr;
        switch (o) {
        case 'c': config = optarg; break;
        case 'w':
            if ((law = ufm_ctl_law_parse(optarg)) < 0) {
                std::fprintf(stderr, "closedloop: --law '%s': use ANFSMC, NFTSMC, IFTSMC, NFSMC or CTPD\n", optarg);
                return 2;
            }
            break;
        case 'm':
            if (ufm_plant_model_parse(optarg, &model) != 0) {
                std::fprintf(stderr, "closedloop: --model '%s': use bullet or amm\n", optarg);
                return 2;
            }
            break;
        case 's':
            seed = std::strtoll(optarg, &end, 10);
            if (*end || seed < 0) { std::fprintf(stderr, "closedloop: bad --seed\n"); return 2; }
            break;
        case 'S':
            if (n_sets == 64) { std::fprintf(stderr, "closedloop: too many --set\n"); return 2; }
            sets[n_sets++] = optarg;
            break;
        case 'o': out = optarg; break;
        case 'd':
            duration = std::strtod(optarg, &end);
            if (*end || !(duration > 0)) { std::fprintf(stderr, "closedloop: bad --duration\n"); return 2; }
            break;
        case 'L':
            if (parse_prob(optarg, "--loss", &loss) != 0) return 2;
            break;
        case 'B':
            if (parse_count(optarg, "--burst", 1, 1000000, &burst) != 0) return 2;
            break;
        case 'H': hold = 1; break;
        case 'C':
            if (parse_prob(optarg, "--cmd-loss", &cmd_loss) != 0) return 2;
            break;
        case 'D':
            if (parse_count(optarg, "--cmd-burst", 1, 1000000, &cmd_burst) != 0) return 2;
            break;
        case 'g':
            if (parse_count(optarg, "--lag", 0, 8, &lag) != 0) return 2;
            break;
        case 'E': echo = 0; break;
        case 'J':
            if (parse_count(optarg, "--jitter", 0, 8, &jitter) != 0) return 2;
            break;
        case 'h':
            std::printf("usage: closedloop --config FILE [--law NAME] [--model bullet|amm] [--seed N]\n"
                        "                  [--set KEY=V[,V]]... [--out CSV] [--duration S]\n"
                        "                  [--loss P [--burst N] [--hold]]\n"
                        "                  [--cmd-loss P [--cmd-burst N]] [--lag N] [--jitter N]\n"
                        "                  [--no-echo]\n");
            return 0;
        default: return 2;
        }
    }
    if (!config || optind != argc) {
        std::fprintf(stderr, "closedloop: --config FILE is required (see --help)\n");
        return 2;
    }
    char err[512];
    static ufm_ctl_config_t ccfg;
    static ufm_plant_config_t pcfg;
    if (ufm_ctl_config_load(config, &ccfg, err, sizeof err) != UFM_CFG_OK ||
        ufm_plant_config_load(config, &pcfg, err, sizeof err) != UFM_CFG_OK) {
        std::fprintf(stderr, "closedloop: %s\n", err);
        return 2;
    }
    if (law >= 0)
        ccfg.ctl.law = law;
    for (int i = 0; i < n_sets; ++i)
        if (apply_set(&ccfg.ctl, sets[i]) != 0)
            return 2;
    char msg[256];
    if (ufm_ctl_params_validate(&ccfg.ctl, msg, sizeof msg) != UFM_CTL_OK) {
        std::fprintf(stderr, "closedloop: %s\n", msg);
        return 2;
    }
    if (model >= 0)
        pcfg.plant.model = model;
    if (seed >= 0)
        pcfg.sensors.seed = static_cast<uint64_t>(seed);
    static ufm_ctl_core_t core;
    ufm_ctl_core_cfg_t cc;
    ufm_ctl_core_cfg_of(&ccfg, &cc);
    if (ufm_ctl_core_init(&core, &cc, err, sizeof err) != 0) {
        std::fprintf(stderr, "closedloop: %s\n", err);
        return 2;
    }
    double theta0[2];
    if (ufm_plant_initial_pose(&pcfg, theta0, err, sizeof err) != 0) {
        std::fprintf(stderr, "closedloop: %s\n", err);
        return 2;
    }
    ufm_plant_t *plant = ufm_plant_create(&pcfg, theta0, err, sizeof err);
    if (!plant) {
        std::fprintf(stderr, "closedloop: %s\n", err);
        return 2;
    }
    if (pcfg.truth.n_departures)
        std::fprintf(stderr, "closedloop: the plant departs from the controller's model ([truth]): %s\n",
                     pcfg.truth.departures);
    std::FILE *f = std::strcmp(out, "-") == 0 ? stdout : std::fopen(out, "w");
    if (!f) {
        std::fprintf(stderr, "closedloop: cannot write %s: %s\n", out, std::strerror(errno));
        ufm_plant_destroy(plant);
        return 2;
    }
    std::fprintf(f, "t,th1_ref,th2_ref,th1,th2,x_ref,y_ref,x,y,w_tip,q1,q2,tau1,tau2,tau_slow1,tau_slow2,"
                    "tau_fast1,tau_fast2,x1h1,x1h2,x2h1,x2h2,x3h1,x3h2,K1_1,K1_2,s1,s2,dth1_ref,dth2_ref,"
                    "dth1,dth2,z1h1,z2h1,z1h2,z2h2,q1_meas,q2_meas,th1_meas,th2_meas,zeta1_1,zeta1_2,xibar1,xibar2,x1s1,x1s2,horizon,sample,dq1,dq2,w_qs\n");
    const double dt = ccfg.ctl.dt;
    const double T = duration > 0 ? duration : pcfg.scenario.duration;
    const long n = std::lround(std::floor(T / dt + 0.5));
    int rc = 0;
    ufm_plant_sensed_t se{}, fresh{};
    const uint64_t s0 = static_cast<uint64_t>(seed >= 0 ? seed : 1);
    Drops sensor_drops = {0x9E3779B97F4A7C15ULL ^ s0, loss, burst, 0, 0};
    Drops cmd_drops = {0xD1B54A32D192ED03ULL ^ s0, cmd_loss, cmd_burst, 0, 0};
    Jitter sensor_jitter = {0x2545F4914F6CDD1DULL ^ s0, jitter, -1};
    Jitter cmd_jitter = {0x94D049BB133111EBULL ^ s0, jitter, -1};
    // Samples and commands by period, for losses, lags and jitter. The sample of period k is sensed
    // before its period and carries the echo: the command that acted over the period before it.
    // The command acting is the newest that reached the plant (-1: none yet, zero torque).
    constexpr long kRing = 32;
    static ufm_plant_sensed_t sensed[kRing];
    static long sample_arrival[kRing], echo_of[kRing], cmd_arrival[kRing];
    static bool sample_lost[kRing], delivered[kRing];
    static double cmd[kRing][2];
    long acting = -1, used = -1;
    // Every command of this loop is known by its index, the zero ones before the first sample
    // included: the law's run is the whole loop (no ufm_echo_run).
    ufm_echo_t delays;
    ufm_echo_init(&delays, echo);
    for (long k = 0; k < n; ++k) {
        ufm_echo_cycle(&delays, 0);
        const double t = k * dt;
        ufm_plant_truth_state_t tr;
        ufm_plant_truth(plant, &tr);
        // The sensor model draws its errors every period either way, so that the same seed gives
        // the same noise with and without losses.
        ufm_plant_sense(plant, &fresh);
        sensed[k % kRing] = fresh;
        sample_lost[k % kRing] = sensor_drops.next(k);
        sample_arrival[k % kRing] = sensor_jitter.arrival(k);
        echo_of[k % kRing] = acting;
        long m = used;
        for (long i = k; i > used && i > k - kRing; --i)
            if (!sample_lost[i % kRing] && sample_arrival[i % kRing] <= k) {
                m = i;
                break;
            }
        unsigned stale = 0;
        if (m == used) {
            stale = hold ? 0u : UFM_CTL_CORE_THETA_STALE | UFM_CTL_CORE_Q_STALE;
        } else {
            used = m;
            se = sensed[m % kRing];
            // The echo: the command that acted over the period before the sample (-1 before the
            // first one arrived: none, zero torque).
            ufm_echo_sample(&delays, m, echo_of[m % kRing] < 0 ? UFM_ECHO_NONE : echo_of[m % kRing]);
        }
        // Like the controller process, the law starts with the first sample (zero torque until then).
        double tau[2] = {0.0, 0.0};
        const ufm_ctl_delay_t delay = ufm_echo_delay(&delays);
        const ufm_ctl_status_t st =
            used < 0 ? UFM_CTL_OK : ufm_ctl_core_step(&core, t, se.theta, se.strain, stale, &delay, tau);
        if (st != UFM_CTL_OK) {
            std::fprintf(stderr, "closedloop: t = %.3f s: %s\n", t, ufm_ctl_strerror(st));
            rc = 1;
            break;
        }
        const ufm_ctl_output_t &o = core.out;
        // The reference at this period's time (the law's own is for the period its torque acts
        // over, which can be later).
        ufm_ref_t rt;
        ufm_reference(&ccfg.ctl.ref, t, &rt);
        double ee_ref[2], q_meas[2];
        ufm_fk(ccfg.ctl.ref.y_joint1, ccfg.arm.l1, ccfg.arm.l2, rt.theta, ee_ref);
        ufm_ctl_core_q(&core, se.strain, q_meas);
        std::fprintf(f, "%.6f,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,"
                        "%.6g,%.6g,%.6g,%.10g,%.10g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,"
                        "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.10g,%.10g,%.6g,%.6g,%.6g,%.6g,%.10g,%.10g,%d,%ld,%.6g,%.6g,%.6g\n",
                     t, rt.theta[0], rt.theta[1], tr.theta[0], tr.theta[1], ee_ref[0], ee_ref[1],
                     tr.ee_task[0], tr.ee_task[1], tr.w_tip, tr.q[0], tr.q[1], tau[0], tau[1], o.tau_slow[0],
                     o.tau_slow[1], o.tau_fast[0], o.tau_fast[1], o.x1_hat[0], o.x1_hat[1], o.x2_hat[0],
                     o.x2_hat[1], o.x3_hat[0], o.x3_hat[1], o.K1[0], o.K1[1], o.s[0], o.s[1],
                     rt.dtheta[0], rt.dtheta[1], tr.dtheta[0], tr.dtheta[1], o.zeta1_hat[0],
                     o.zeta2_hat[0], o.zeta1_hat[1], o.zeta2_hat[1], q_meas[0], q_meas[1], se.theta[0],
                     se.theta[1], o.zeta1[0], o.zeta1[1], o.xi_bar[0], o.xi_bar[1], o.x1_hat_s[0], o.x1_hat_s[1], o.horizon, used,
                     tr.dq[0], tr.dq[1], tr.w_qs);
        cmd[k % kRing][0] = tau[0];
        cmd[k % kRing][1] = tau[1];
        ufm_echo_sent(&delays, static_cast<uint8_t>(k & 0x0F));
        delivered[k % kRing] = !cmd_drops.next(k);
        cmd_arrival[k % kRing] = cmd_jitter.arrival(k + lag);
        for (long i = k; i > acting && i > k - kRing; --i)
            if (delivered[i % kRing] && cmd_arrival[i % kRing] <= k) {
                acting = i;
                break;
            }
        const double none[2] = {0.0, 0.0};
        const double *act = acting >= 0 ? cmd[acting % kRing] : none;
        if (ufm_plant_advance(plant, act, 0, dt, err, sizeof err) != 0) {
            std::fprintf(stderr, "closedloop: %s\n", err);
            rc = 1;
            break;
        }
    }
    if (f != stdout)
        std::fclose(f);
    if (loss > 0.0)
        std::fprintf(stderr, "closedloop: %ld of %ld sensor samples lost (%s)\n", sensor_drops.count, n,
                     hold ? "held as new" : "predicted through");
    if (cmd_loss > 0.0)
        std::fprintf(stderr, "closedloop: %ld of %ld torque commands lost (the plant held the last one)\n",
                     cmd_drops.count, n);
    ufm_plant_destroy(plant);
    return rc;
}
