/* libFuzzer target: the configuration loader (common/src/config.c over inih).
 *
 * The input is an INI file, given to ufm_cfg_load unchanged through a memfd (/proc/self/fd/N),
 * with a representative key table: doubles with finite and with signed ranges, ints, booleans and
 * strings, in three sections, one of which shares a section with keys the table does not know.
 * Properties checked, abort() on any violation:
 *   - no crash, no sanitizer report, whatever the bytes;
 *   - the error message is always NUL-terminated inside its buffer (a tiny buffer too);
 *   - a returned UFM_CFG_OK means every key of the table was set: doubles finite and in
 *     [min, max], ints integral and in range, booleans 0 or 1, strings shorter than
 *     UFM_CFG_STRLEN (destinations start as sentinels outside every range). */
#define _GNU_SOURCE
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "ufm/config.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define REQUIRE(c)                                                                    \
    do {                                                                              \
        if (!(c)) {                                                                   \
            fprintf(stderr, "fuzz_config: property failed: %s (line %d)\n", #c, __LINE__); \
            abort();                                                                  \
        }                                                                             \
    } while (0)

typedef struct {
    double l1, m1, rho, c1, c2;
    int rate_hz, misses, lockstep, brake;
    char law[UFM_CFG_STRLEN], note[UFM_CFG_STRLEN];
} values_t;

static int g_fd = -1;
static char g_path[64];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (g_fd < 0) {
        g_fd = memfd_create("fuzz_config.ini", MFD_CLOEXEC);
        REQUIRE(g_fd >= 0);
        snprintf(g_path, sizeof g_path, "/proc/self/fd/%d", g_fd);
    }
    /* First byte picks the error buffer's size; the rest is the file. */
    static const size_t err_sizes[] = {256, 1, 0, 17};
    size_t err_len = size ? err_sizes[data[0] & 3] : 256;
    if (size) {
        ++data;
        --size;
    }
    REQUIRE(ftruncate(g_fd, 0) == 0);
    REQUIRE(pwrite(g_fd, data, size, 0) == (ssize_t)size);

    values_t v;
    v.l1 = v.m1 = v.rho = v.c1 = v.c2 = NAN;
    v.rate_hz = v.misses = v.lockstep = v.brake = INT_MIN;
    memset(v.law, 'X', sizeof v.law); /* no terminator: an unset string shows */
    memset(v.note, 'X', sizeof v.note);
    const ufm_cfg_key_t keys[] = {
        {"arm", "l1", UFM_CFG_DOUBLE, &v.l1, 0.1, 5.0},
        {"arm", "m1", UFM_CFG_DOUBLE, &v.m1, 0.0, 1e3},
        {"water", "rho", UFM_CFG_DOUBLE, &v.rho, 900.0, 1100.0},
        {"anfsmc", "C1", UFM_CFG_DOUBLE, &v.c1, -1e300, 1e300},
        {"anfsmc", "C2", UFM_CFG_DOUBLE, &v.c2, -0.0, 0.0},
        {"timing", "rate_hz", UFM_CFG_INT, &v.rate_hz, 1, 10000},
        {"timing", "misses", UFM_CFG_INT, &v.misses, -5, 2000000000},
        {"timing", "lockstep", UFM_CFG_BOOL, &v.lockstep, 0, 1},
        {"plant", "brake", UFM_CFG_BOOL, &v.brake, 0, 1},
        {"anfsmc", "law", UFM_CFG_STRING, v.law, 0, 0},
        {"plant", "note", UFM_CFG_STRING, v.note, 0, 0},
    };
    const size_t n = sizeof keys / sizeof *keys;
    char err[256];
    memset(err, 'E', sizeof err);
    ufm_cfg_status_t st = ufm_cfg_load(g_path, keys, n, err_len ? err : NULL, err_len);
    REQUIRE(st >= UFM_CFG_OK && st <= UFM_CFG_E_TABLE);
    REQUIRE(st != UFM_CFG_E_TABLE && st != UFM_CFG_E_OPEN);
    REQUIRE(ufm_cfg_strerror(st) != NULL);
    if (err_len) {
        REQUIRE(memchr(err, '\0', err_len) != NULL);
        for (size_t i = err_len; i < sizeof err; ++i)
            REQUIRE(err[i] == 'E'); /* nothing written past the stated length */
        if (st != UFM_CFG_OK && err_len > 1)
            REQUIRE(err[0] != '\0'); /* a failure always says something */
    }
    if (st != UFM_CFG_OK)
        return 0;
    for (size_t i = 0; i < n; ++i) {
        const ufm_cfg_key_t *k = &keys[i];
        switch (k->type) {
        case UFM_CFG_DOUBLE: {
            double x = *(const double *)k->dst;
            REQUIRE(isfinite(x) && x >= k->min && x <= k->max);
            break;
        }
        case UFM_CFG_INT: {
            int x = *(const int *)k->dst;
            REQUIRE(x != INT_MIN && x >= k->min && x <= k->max);
            break;
        }
        case UFM_CFG_BOOL: {
            int x = *(const int *)k->dst;
            REQUIRE(x == 0 || x == 1);
            break;
        }
        case UFM_CFG_STRING:
            REQUIRE(memchr(k->dst, '\0', UFM_CFG_STRLEN) != NULL);
            break;
        }
    }
    return 0;
}
