/* The bus interface (ufm/can_bus.h): a handle is its provider's operations and state, and every
 * call dispatches through the operations (can_bus_ops.h). This file picks the provider for a
 * spec and holds what every provider shares; the transports themselves are can_socket.c
 * (SocketCAN, loopback), can_fault.c and can_mem.c. */
#include "ufm/can_bus.h"

#include "can_bus_ops.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct ufm_can_bus {
    const ufm_can_bus_ops_t *ops;
    max_align_t state[]; /* the provider's, allocated with the handle */
};

typedef ufm_bus_status_t (*open_fn)(const char *args, const uint32_t *ids, size_t n_ids,
                                    ufm_can_bus_t **bus, char *err, size_t len);

/* The spec prefixes, tried in order, and what may follow each: "loopback" alone is the default
 * group, "loopback:" needs a group and port after it. */
typedef enum { ARGS_ANY, ARGS_NONE, ARGS_SOME } args_rule_t;

static const struct {
    const char *prefix;
    args_rule_t args;
    open_fn open;
} transports[] = {
    {"socketcan:", ARGS_ANY, ufm_can_socketcan_open_},
    {"loopback", ARGS_NONE, ufm_can_loopback_open_},
    {"loopback:", ARGS_SOME, ufm_can_loopback_open_},
    {"wire:", ARGS_ANY, ufm_can_wire_open_},
    {"fault:", ARGS_ANY, ufm_can_fault_open_},
};

const char *ufm_bus_strerror(ufm_bus_status_t st)
{
    switch (st) {
    case UFM_BUS_OK: return "ok";
    case UFM_BUS_TIMEOUT: return "timeout";
    case UFM_BUS_E_SPEC: return "bad transport spec";
    case UFM_BUS_E_NOCAN: return "kernel has no CAN support";
    case UFM_BUS_E_IFACE: return "no such CAN interface";
    case UFM_BUS_E_DOWN: return "CAN interface is down";
    case UFM_BUS_E_SYS: return "system call failed";
    case UFM_BUS_E_AGAIN: return "transmit queue full";
    case UFM_BUS_E_FRAME: return "malformed frame";
    }
    return "unknown status";
}

ufm_bus_status_t ufm_can_say_(char *err, size_t len, ufm_bus_status_t st, const char *fmt, ...)
{
    if (err && len) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, len, fmt, ap);
        va_end(ap);
    }
    return st;
}

int ufm_can_filter_passes_(const uint32_t *ids, size_t n_ids, uint32_t id)
{
    if (n_ids == 0)
        return 1;
    for (size_t i = 0; i < n_ids; ++i)
        if (ids[i] == id)
            return 1;
    return 0;
}

ufm_can_bus_t *ufm_can_bus_new_(const ufm_can_bus_ops_t *ops, size_t state_size)
{
    ufm_can_bus_t *b = calloc(1, sizeof *b + state_size);
    if (b)
        b->ops = ops;
    return b;
}

void *ufm_can_bus_state_(ufm_can_bus_t *bus) { return bus->state; }

const void *ufm_can_bus_state_of_(const ufm_can_bus_t *bus, const ufm_can_bus_ops_t *ops)
{
    return bus->ops == ops ? bus->state : NULL;
}

ufm_bus_status_t ufm_can_bus_open(const char *spec, const uint32_t *ids, size_t n_ids,
                                  ufm_can_bus_t **bus, char *err, size_t err_len)
{
    if (!bus)
        return ufm_can_say_(err, err_len, UFM_BUS_E_SPEC, "no handle to open into");
    *bus = NULL;
    if (!spec)
        return ufm_can_say_(err, err_len, UFM_BUS_E_SPEC,
                            "no transport given (--can socketcan:vcan0 or --can loopback)");
    for (size_t i = 0; i < sizeof transports / sizeof *transports; ++i) {
        const size_t n = strlen(transports[i].prefix);
        const char *args = spec + n;
        if (strncmp(spec, transports[i].prefix, n) != 0 ||
            (transports[i].args == ARGS_NONE && *args) || (transports[i].args == ARGS_SOME && !*args))
            continue;
        return transports[i].open(args, ids, n_ids, bus, err, err_len);
    }
    return ufm_can_say_(err, err_len, UFM_BUS_E_SPEC,
                        "unknown transport '%s': use socketcan:<ifname>, loopback[:<group>:<port>], "
                        "wire:<bitrate>[:<group>:<port>] or fault:<faults>:<inner spec>", spec);
}

void ufm_can_bus_close(ufm_can_bus_t *bus)
{
    if (!bus)
        return;
    bus->ops->close(bus->state);
    free(bus);
}

int ufm_can_bus_fd(const ufm_can_bus_t *bus) { return bus->ops->fd(bus->state); }

const char *ufm_can_bus_name(const ufm_can_bus_t *bus) { return bus->ops->name(bus->state); }

ufm_can_bus_stats_t ufm_can_bus_stats(const ufm_can_bus_t *bus) { return bus->ops->stats(bus->state); }

ufm_bus_status_t ufm_can_bus_send(ufm_can_bus_t *bus, const ufm_can_frame_t *f)
{
    return bus->ops->send(bus->state, f);
}

ufm_bus_status_t ufm_can_bus_recv(ufm_can_bus_t *bus, ufm_can_frame_t *f, int64_t timeout_ns)
{
    return bus->ops->recv(bus->state, f, timeout_ns);
}

int ufm_can_log_format(const ufm_can_frame_t *f, const char *ifname, char *out, size_t out_len)
{
    int64_t t = f->t_ns;
    int k = snprintf(out, out_len, "(%lld.%06lld) %s %03X#", (long long)(t / 1000000000),
                     (long long)((t % 1000000000) / 1000), ifname, (unsigned)f->id);
    if (k < 0 || (size_t)k >= out_len)
        return -1;
    for (int i = 0; i < f->dlc && i < 8; ++i) {
        int w = snprintf(out + k, out_len - (size_t)k, "%02X", f->data[i]);
        if (w < 0 || (size_t)(k + w) >= out_len)
            return -1;
        k += w;
    }
    return k;
}

static int hex_digit(int c)
{
    return c >= '0' && c <= '9' ? c - '0' : c >= 'A' && c <= 'F' ? c - 'A' + 10 : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
}

/* Hex digits [s, s + n), n <= 8, as a number, or -1 if one is not a hex digit. */
static long hex_run(const char *s, size_t n)
{
    long v = 0;
    for (size_t i = 0; i < n; ++i) {
        const int d = hex_digit((unsigned char)s[i]);
        if (d < 0)
            return -1;
        v = v << 4 | d;
    }
    return v;
}

ufm_can_log_kind_t ufm_can_log_parse(const char *line, ufm_can_frame_t *f)
{
    long long sec = 0;
    char frac[16], iface[64], tok[160];
    if (!line || !f || sscanf(line, " (%lld.%15[0-9]) %63s %159s", &sec, frac, iface, tok) != 4 || sec < 0 ||
        sec > 9000000000LL || strlen(frac) > 9)
        return UFM_CAN_LOG_NONE;
    const char *hash = strchr(tok, '#');
    if (!hash)
        return UFM_CAN_LOG_NONE;
    const size_t id_len = (size_t)(hash - tok);
    if (id_len == 8 && hex_run(tok, 8) >= 0)
        return UFM_CAN_LOG_OTHER; /* extended id, or an error frame (CAN_ERR_FLAG) */
    if (id_len != 3 || hex_run(tok, 3) < 0 || hex_run(tok, 3) > 0x7FF)
        return UFM_CAN_LOG_NONE;
    if (hash[1] == '#' || hash[1] == 'R' || hash[1] == 'r')
        return UFM_CAN_LOG_OTHER; /* CAN FD, remote request */
    const char *d = hash + 1;
    const size_t n = strlen(d);
    if (n % 2 || n > 16 || hex_run(d, n / 2) < 0 || hex_run(d + n / 2, n - n / 2) < 0)
        return UFM_CAN_LOG_NONE;
    memset(f, 0, sizeof *f);
    f->id = (uint32_t)hex_run(tok, 3);
    f->dlc = (uint8_t)(n / 2);
    for (size_t i = 0; i < n; i += 2)
        f->data[i / 2] = (uint8_t)hex_run(d + i, 2);
    long long ns = 0;
    for (size_t i = 0; i < 9; ++i)
        ns = ns * 10 + (i < strlen(frac) ? frac[i] - '0' : 0);
    f->t_ns = sec * 1000000000LL + ns;
    return UFM_CAN_LOG_FRAME;
}
