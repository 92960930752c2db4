/* What a foreign frame costs a node now that no id filter sits in the kernel: each one is read
 * from the socket and counted by the mailbox (as an unknown id). Sends bursts of 64 frames of id
 * 0x000 on the loopback transport (a UDP socket, as a CAN_RAW one: one recvmsg per frame) and,
 * once they have arrived, times the drain that takes them; the mem transport gives the mailbox's share without a socket.
 * Prints one JSON line per transport:
 *   {"bench": "can_rx_foreign", "transport": .., "ns_per_frame": .., "drain64_us_p99": ..,
 *    "us_per_ms_at_1mbit": ..}
 * us_per_ms_at_1mbit: the read cost of a saturated 1 Mbit/s bus of such frames (about 9 frames a
 * period at 1 kHz) per 1 ms cycle. Without multicast on lo the loopback line says why. */
#define _POSIX_C_SOURCE 200809L
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ufm/can_mailbox.h"
#include "ufm/can_mem.h"

enum { ROUNDS = 2000, BURST = UFM_CAN_DRAIN_MAX };

/* Frames a saturated 1 Mbit/s bus carries per ms: 8-byte frames of about 111 bits with stuffing. */
static const double FRAMES_PER_MS_1MBIT = 1000.0 / 111.0;

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int cmp_i64(const void *a, const void *b)
{
    const int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* Time ROUNDS drains of BURST frames sent by @p tx and taken by @p rx; prints the line. */
static int measure(const char *transport, ufm_can_bus_t *tx, ufm_can_bus_t *rx, ufm_clock_t *clock)
{
    static int64_t t[ROUNDS];
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS), 0);
    int64_t seen[UFM_MSG_COUNT] = {0};
    ufm_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.dlc = 8;
    for (int r = 0; r < ROUNDS; ++r) {
        for (int i = 0; i < BURST; ++i) {
            f.data[0] = (uint8_t)i;
            ufm_can_bus_send(tx, &f);
        }
        /* The datagrams are looped back by a softirq: let them all arrive, then time the reads. */
        const int fd = ufm_can_bus_fd(rx);
        if (fd >= 0) {
            struct pollfd pfd = {.fd = fd, .events = POLLIN};
            (void)poll(&pfd, 1, 10);
            nanosleep(&(struct timespec){0, 200000}, NULL);
        }
        int got = 0;
        const int64_t t0 = now_ns();
        for (int tries = 0; got < BURST && tries < 100; ++tries)
            got += ufm_can_mailbox_drain(&mb, rx, clock, 0, seen);
        t[r] = now_ns() - t0;
        if (got != BURST) {
            printf("{\"bench\": \"can_rx_foreign\", \"transport\": \"%s\", \"error\": \"round %d: %d of %d frames\"}\n",
                   transport, r, got, BURST);
            return 1;
        }
    }
    qsort(t, ROUNDS, sizeof *t, cmp_i64);
    const double per_frame = (double)t[ROUNDS / 2] / BURST;
    printf("{\"bench\": \"can_rx_foreign\", \"transport\": \"%s\", \"ns_per_frame\": %.1f, \"drain64_us_p99\": %.2f, "
           "\"us_per_ms_at_1mbit\": %.2f, \"unknown_id\": %llu}\n",
           transport, per_frame, 1e-3 * (double)t[ROUNDS * 99 / 100], 1e-3 * per_frame * FRAMES_PER_MS_1MBIT,
           (unsigned long long)mb.unknown_id);
    return 0;
}

static int bench_loopback(void)
{
    char err[256];
    ufm_can_bus_t *tx = NULL, *rx = NULL;
    const char *spec = "loopback:239.255.76.99:7699";
    if (ufm_can_bus_open(spec, NULL, 0, &tx, err, sizeof err) != UFM_BUS_OK ||
        ufm_can_bus_open(spec, NULL, 0, &rx, err, sizeof err) != UFM_BUS_OK) {
        printf("{\"bench\": \"can_rx_foreign\", \"transport\": \"loopback\", \"error\": \"%s\"}\n", err);
        ufm_can_bus_close(tx);
        return 1;
    }
    const int rc = measure("loopback", tx, rx, ufm_clock_real());
    ufm_can_bus_close(tx);
    ufm_can_bus_close(rx);
    return rc;
}

static int bench_mem(void)
{
    char err[256];
    ufm_can_mem_t *w = ufm_can_mem_create(BURST, err, sizeof err);
    ufm_vclock_t ca, cb;
    ufm_vclock_init(&ca, 0);
    ufm_vclock_init(&cb, 0);
    ufm_can_bus_t *tx = NULL, *rx = NULL;
    if (!w || ufm_can_bus_open_mem(w, &ca.base, "tx", NULL, 0, &tx, err, sizeof err) != UFM_BUS_OK ||
        ufm_can_bus_open_mem(w, &cb.base, "rx", NULL, 0, &rx, err, sizeof err) != UFM_BUS_OK) {
        fprintf(stderr, "bench_can_rx: mem: %s\n", err);
        return 1;
    }
    const int rc = measure("mem", tx, rx, &cb.base);
    ufm_can_bus_close(tx);
    ufm_can_bus_close(rx);
    ufm_can_mem_destroy(w);
    return rc;
}

int main(void)
{
    const int a = bench_loopback();
    const int b = bench_mem();
    return a || b;
}
