/* For test_lcmtypes_fields.py: reads lines "TYPE HEX" (an LCM message encoded by the Python
 * types), decodes each with the C types and prints every field as "name value" lines, the
 * field list written out here by hand from lcmtypes/, then "end". The Python side compares them
 * with its own decode field by field: the C and Python code generated from the same .lcm agree
 * on every field's name, type, position and value. Integers in decimal, doubles as %a (exact),
 * strings quoted as they are. */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ufm_bus_stats_t.h"
#include "ufm_ctrl_state_t.h"
#include "ufm_event_t.h"
#include "ufm_loop_timing_t.h"
#include "ufm_plant_truth_t.h"

#define I(f) printf(#f " %lld\n", (long long)m.f)
#define D(f) printf(#f " %a\n", m.f)
#define D2(f) printf(#f " %a %a\n", m.f[0], m.f[1])
#define D3(f) printf(#f " %a %a %a\n", m.f[0], m.f[1], m.f[2])
#define S(f) printf(#f " '%s'\n", m.f)
#define HEADER() (I(header.seq), I(header.t_mono_ns), D(header.t_sim))

static void ctrl_state(const ufm_ctrl_state_t m)
{
    HEADER();
    I(law), I(mode), I(saturated), I(fast_enabled), I(sensors_stale), I(cmd_lag);
    D2(theta_ref), D2(dtheta_ref), D2(ddtheta_ref), D2(theta_meas), D2(e), D2(de), D2(s), D2(K1), D2(K2), D2(w);
    D2(x1_hat), D2(x2_hat), D2(x3_hat), D2(q_meas), D2(s_f);
    printf("zeta_hat %a %a %a %a %a %a\n", m.zeta_hat[0][0], m.zeta_hat[0][1], m.zeta_hat[0][2], m.zeta_hat[1][0],
           m.zeta_hat[1][1], m.zeta_hat[1][2]);
    D2(tau_slow), D2(tau_fast), D2(tau_cmd), D2(ee_ref);
}

static void plant_truth(const ufm_plant_truth_t m)
{
    HEADER();
    I(model), I(mode);
    D2(theta), D2(dtheta), D2(q), D2(dq), D(w_tip), D(w_qs), D2(ee_task), D2(ee_world), D3(carrier), D3(carrier_rate);
    D2(tau_applied), D2(tau_hydro), D2(strain), D(energy);
}

static void loop_timing(const ufm_loop_timing_t m)
{
    HEADER();
    I(cycle), I(period_ns), I(wakeup_latency_ns), I(exec_ns), I(skipped), I(miss_cause), I(misses_wakeup);
    I(misses_exec), I(injected_stall_ns);
}

static void event(const ufm_event_t m)
{
    HEADER();
    S(node), I(severity), I(code), I(count), D(value), S(text);
}

static void bus_stats(const ufm_bus_stats_t m)
{
    HEADER();
    S(node), S(iface), I(tx), I(tx_failed), I(tx_down), I(rx), I(rx_dropped), I(rx_error_frames), I(rx_malformed);
    I(rx_down), I(rx_unknown_id), I(rx_bad_dlc), I(rx_bad_crc), I(rx_bad_range), I(rx_lost), I(rx_repeated);
    I(rx_late), I(rx_accepted), I(rx_resent);
}

#define DECODE(T, show)                                                                                       \
    do {                                                                                                      \
        T m;                                                                                                  \
        if (T##_decode(buf, 0, n, &m) != n) {                                                                 \
            printf("error decode\n");                                                                         \
            break;                                                                                            \
        }                                                                                                     \
        show(m);                                                                                              \
        T##_decode_cleanup(&m);                                                                               \
    } while (0)

int main(void)
{
    static char line[1 << 16];
    static unsigned char buf[1 << 15];
    char type[64];
    while (fgets(line, sizeof line, stdin)) {
        const char *hex = strchr(line, ' ');
        if (!hex || (size_t)(hex - line) >= sizeof type)
            return EXIT_FAILURE;
        memcpy(type, line, (size_t)(hex - line));
        type[hex - line] = '\0';
        int n = 0;
        for (++hex; hex[0] && hex[1] && hex[0] != '\n' && n < (int)sizeof buf; hex += 2) {
            unsigned v;
            if (sscanf(hex, "%2x", &v) != 1)
                return EXIT_FAILURE;
            buf[n++] = (unsigned char)v;
        }
        if (strcmp(type, "ctrl_state_t") == 0)
            DECODE(ufm_ctrl_state_t, ctrl_state);
        else if (strcmp(type, "plant_truth_t") == 0)
            DECODE(ufm_plant_truth_t, plant_truth);
        else if (strcmp(type, "loop_timing_t") == 0)
            DECODE(ufm_loop_timing_t, loop_timing);
        else if (strcmp(type, "event_t") == 0)
            DECODE(ufm_event_t, event);
        else if (strcmp(type, "bus_stats_t") == 0)
            DECODE(ufm_bus_stats_t, bus_stats);
        else
            printf("error type %s\n", type);
        printf("end\n");
        fflush(stdout);
    }
    return EXIT_SUCCESS;
}
