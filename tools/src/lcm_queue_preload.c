/* LD_PRELOAD library for lcm-logger: gives each LCM subscription a deep receive queue.
 *
 * Why: LCM keeps at most 30 messages per subscription between its receive thread and
 * lcm_handle (lcm.h: the default of lcm_subscription_set_queue_capacity) and drops the rest, and
 * lcm-logger (1.3.1 and upstream alike) never raises it. The stack publishes about 4000 messages
 * a second, so any 7.5 ms in which the logger's main thread does not run loses messages
 * (docs/real-time.md has the figures). With this library a stalled logger loses nothing
 * (tests/common/check_logger_stall.py).
 *
 * How: lcm_subscribe is wrapped; after the real one returns, the subscription's capacity is set
 * to $UFM_LCM_QUEUE_CAPACITY messages (default 65536: 16 s at 4 kHz, a bounded amount of memory;
 * 0 would mean no limit). Nothing else of lcm-logger changes.
 *     LD_PRELOAD=build/tools/libufm_lcm_queue.so lcm-logger --lcm-url=... FILE
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>

typedef lcm_subscription_t *(*subscribe_fn)(lcm_t *, const char *, lcm_msg_handler_t, void *);

lcm_subscription_t *lcm_subscribe(lcm_t *lcm, const char *channel, lcm_msg_handler_t handler, void *userdata)
{
    subscribe_fn real = (subscribe_fn)dlsym(RTLD_NEXT, "lcm_subscribe");
    if (!real) {
        fprintf(stderr, "libufm_lcm_queue: lcm_subscribe not found behind the preload\n");
        abort();
    }
    lcm_subscription_t *s = real(lcm, channel, handler, userdata);
    if (s) {
        long cap = 65536;
        const char *env = getenv("UFM_LCM_QUEUE_CAPACITY");
        if (env && *env) {
            char *end = NULL;
            long v = strtol(env, &end, 10);
            if (*end || v < 0 || v > 100000000)
                fprintf(stderr, "libufm_lcm_queue: UFM_LCM_QUEUE_CAPACITY='%s' is not a count: using %ld\n", env, cap);
            else
                cap = v;
        }
        lcm_subscription_set_queue_capacity(s, (int)cap);
    }
    return s;
}
