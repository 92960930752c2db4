#define _GNU_SOURCE
#include "ufm/can_bus.h"

#include "can_fault_impl.h"
#include "can_mem_impl.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#define UFM_LOOPBACK_GROUP "239.255.76.81"
#define UFM_LOOPBACK_PORT 7681
/* Loopback datagram: magic, version, sender, sequence, frame. Fixed layout, little endian. */
#define UFM_LB_MAGIC 0x4e414355u /* "UCAN" */
#define UFM_LB_VERSION 1
#define UFM_LB_SIZE 28

typedef enum { BUS_SOCKETCAN, BUS_LOOPBACK, BUS_FAULT, BUS_MEM } bus_kind_t;

struct ufm_can_bus {
    bus_kind_t kind;
    int fd;
    char name[IFNAMSIZ + 16];
    ufm_can_bus_stats_t stats;
    /* SocketCAN */
    uint32_t last_ovfl;
    int have_ovfl;
    /* loopback */
    struct sockaddr_in group;
    uint32_t node_id, tx_seq;
    uint32_t filter[64];
    size_t n_filter;
    /* fault: every call goes to can_fault.c, which wraps an inner transport */
    ufm_can_fault_t *fault;
    /* mem: every call goes to can_mem.c, this handle's port on an in-memory wire */
    ufm_can_mem_port_t *mem;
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

static ufm_bus_status_t say(char *err, size_t len, ufm_bus_status_t st, const char *fmt, ...)
{
    if (err && len) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, len, fmt, ap);
        va_end(ap);
    }
    return st;
}

static int64_t realtime_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; ++i)
        p[i] = (uint8_t)(v >> (8 * i));
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static int passes_filter(const ufm_can_bus_t *b, uint32_t id)
{
    if (b->n_filter == 0)
        return 1;
    for (size_t i = 0; i < b->n_filter; ++i)
        if (b->filter[i] == id)
            return 1;
    return 0;
}

static ufm_bus_status_t open_socketcan(ufm_can_bus_t *b, const char *ifname, const uint32_t *ids,
                                       size_t n_ids, char *err, size_t len)
{
    if (strlen(ifname) == 0 || strlen(ifname) >= IFNAMSIZ)
        return say(err, len, UFM_BUS_E_SPEC, "socketcan: bad interface name '%s'", ifname);
    b->fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (b->fd < 0) {
        if (errno == EAFNOSUPPORT)
            return say(err, len, UFM_BUS_E_NOCAN,
                       "socketcan: this kernel has no CAN support (socket(PF_CAN): %s); use "
                       "--can loopback, or run inside a VM with tools/vm-run", strerror(errno));
        return say(err, len, UFM_BUS_E_SYS, "socketcan: socket(PF_CAN): %s", strerror(errno));
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    if (ioctl(b->fd, SIOCGIFINDEX, &ifr) < 0)
        return say(err, len, UFM_BUS_E_IFACE,
                   "socketcan: no interface '%s' (%s); create it with tools/vcan-up", ifname,
                   strerror(errno));
    if (n_ids > 0) {
        struct can_filter flt[64];
        if (n_ids > 64)
            return say(err, len, UFM_BUS_E_SPEC, "socketcan: at most 64 filter ids");
        for (size_t i = 0; i < n_ids; ++i) {
            flt[i].can_id = ids[i];
            flt[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
        }
        if (setsockopt(b->fd, SOL_CAN_RAW, CAN_RAW_FILTER, flt, (socklen_t)(n_ids * sizeof *flt)) < 0)
            return say(err, len, UFM_BUS_E_SYS, "socketcan: CAN_RAW_FILTER: %s", strerror(errno));
    }
    can_err_mask_t em = CAN_ERR_MASK; /* error frames are counted: a bus-off is not silent */
    int one = 1;
    if (setsockopt(b->fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em) < 0 ||
        setsockopt(b->fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) < 0 ||
        setsockopt(b->fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0)
        return say(err, len, UFM_BUS_E_SYS, "socketcan: setsockopt: %s", strerror(errno));
    struct sockaddr_can addr = {.can_family = AF_CAN, .can_ifindex = ifr.ifr_ifindex};
    if (bind(b->fd, (struct sockaddr *)&addr, sizeof addr) < 0)
        return say(err, len, UFM_BUS_E_SYS, "socketcan: bind %s: %s", ifname, strerror(errno));
    b->kind = BUS_SOCKETCAN;
    snprintf(b->name, sizeof b->name, "%s", ifname);
    return UFM_BUS_OK;
}

static ufm_bus_status_t open_loopback(ufm_can_bus_t *b, const char *args, const uint32_t *ids,
                                      size_t n_ids, char *err, size_t len)
{
    char group[64] = UFM_LOOPBACK_GROUP;
    unsigned port = UFM_LOOPBACK_PORT;
    if (*args) {
        char extra;
        if (sscanf(args, "%63[0-9.]:%u%c", group, &port, &extra) != 2 || port == 0 || port > 65535)
            return say(err, len, UFM_BUS_E_SPEC,
                       "loopback: expected loopback:<group>:<port>, e.g. loopback:%s:%d, got '%s'",
                       UFM_LOOPBACK_GROUP, UFM_LOOPBACK_PORT, args);
    }
    memset(&b->group, 0, sizeof b->group);
    b->group.sin_family = AF_INET;
    b->group.sin_port = htons((uint16_t)port);
    if (inet_pton(AF_INET, group, &b->group.sin_addr) != 1 ||
        !IN_MULTICAST(ntohl(b->group.sin_addr.s_addr)))
        return say(err, len, UFM_BUS_E_SPEC, "loopback: '%s' is not a multicast group", group);
    if (n_ids > sizeof b->filter / sizeof *b->filter)
        return say(err, len, UFM_BUS_E_SPEC, "loopback: at most 64 filter ids");
    if (n_ids > 0) /* memcpy from NULL is undefined even for 0 bytes (UBSan) */
        memcpy(b->filter, ids, n_ids * sizeof *ids);
    b->n_filter = n_ids;

    b->fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (b->fd < 0)
        return say(err, len, UFM_BUS_E_SYS, "loopback: socket: %s", strerror(errno));
    int one = 1, zero = 0;
    struct in_addr lo = {.s_addr = htonl(INADDR_LOOPBACK)};
    struct ip_mreq mreq = {.imr_multiaddr = b->group.sin_addr, .imr_interface = lo};
    unsigned char ttl = 0, loop = 1;
    int rcvbuf = 2 * 1024 * 1024;
    if (setsockopt(b->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) < 0 ||
        setsockopt(b->fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) < 0 ||
        setsockopt(b->fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0)
        return say(err, len, UFM_BUS_E_SYS, "loopback: setsockopt: %s", strerror(errno));
    /* A small buffer only risks drops, which are counted; it is not worth failing over. */
    (void)setsockopt(b->fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    struct sockaddr_in bind_addr = b->group;
    if (bind(b->fd, (struct sockaddr *)&bind_addr, sizeof bind_addr) < 0)
        return say(err, len, UFM_BUS_E_SYS, "loopback: bind %s:%u: %s", group, port, strerror(errno));
    if (setsockopt(b->fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) < 0 ||
        setsockopt(b->fd, IPPROTO_IP, IP_MULTICAST_IF, &lo, sizeof lo) < 0 ||
        setsockopt(b->fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) < 0 ||
        setsockopt(b->fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) < 0 ||
        setsockopt(b->fd, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof zero) < 0)
        return say(err, len, UFM_BUS_E_SYS, "loopback: multicast on 127.0.0.1: %s", strerror(errno));
    /* Our own frames come back to us through IP_MULTICAST_LOOP; a random node id filters them. */
    uint32_t seed = 0;
    int ur = open("/dev/urandom", O_RDONLY | O_CLOEXEC);
    if (ur < 0 || read(ur, &seed, sizeof seed) != (ssize_t)sizeof seed)
        seed = (uint32_t)getpid() ^ (uint32_t)realtime_ns();
    if (ur >= 0)
        close(ur);
    b->node_id = seed ? seed : 1;
    b->kind = BUS_LOOPBACK;
    snprintf(b->name, sizeof b->name, "lo:%u", port);
    return UFM_BUS_OK;
}

ufm_bus_status_t ufm_can_bus_open(const char *spec, const uint32_t *ids, size_t n_ids,
                                  ufm_can_bus_t **bus, char *err, size_t err_len)
{
    if (!bus)
        return say(err, err_len, UFM_BUS_E_SPEC, "no handle to open into");
    *bus = NULL;
    if (!spec)
        return say(err, err_len, UFM_BUS_E_SPEC, "no transport given (--can socketcan:vcan0 or --can loopback)");
    ufm_can_bus_t *b = calloc(1, sizeof *b);
    if (!b)
        return say(err, err_len, UFM_BUS_E_SYS, "out of memory");
    b->fd = -1;
    ufm_bus_status_t st;
    if (strncmp(spec, "socketcan:", 10) == 0)
        st = open_socketcan(b, spec + 10, ids, n_ids, err, err_len);
    else if (strcmp(spec, "loopback") == 0)
        st = open_loopback(b, "", ids, n_ids, err, err_len);
    else if (strncmp(spec, "loopback:", 9) == 0 && spec[9] != '\0')
        st = open_loopback(b, spec + 9, ids, n_ids, err, err_len);
    else if (strncmp(spec, "fault:", 6) == 0) {
        st = ufm_can_fault_open_(spec + 6, ids, n_ids, &b->fault, err, err_len);
        b->kind = BUS_FAULT;
    } else
        st = say(err, err_len, UFM_BUS_E_SPEC,
                 "unknown transport '%s': use socketcan:<ifname>, loopback[:<group>:<port>] or "
                 "fault:<faults>:<inner spec>", spec);
    if (st != UFM_BUS_OK) {
        ufm_can_bus_close(b);
        return st;
    }
    *bus = b;
    return UFM_BUS_OK;
}

ufm_bus_status_t ufm_can_bus_wrap_fault(const char *params, ufm_clock_t *clock, ufm_can_bus_t **bus,
                                        char *err, size_t err_len)
{
    ufm_can_bus_t *b = calloc(1, sizeof *b);
    if (!b)
        return say(err, err_len, UFM_BUS_E_SYS, "out of memory");
    b->fd = -1;
    b->kind = BUS_FAULT;
    ufm_bus_status_t st = ufm_can_fault_wrap_(params, *bus, clock, &b->fault, err, err_len);
    if (st != UFM_BUS_OK) {
        free(b);
        return st;
    }
    *bus = b;
    return UFM_BUS_OK;
}

void ufm_can_bus_close(ufm_can_bus_t *bus)
{
    if (!bus)
        return;
    if (bus->fd >= 0)
        close(bus->fd);
    ufm_can_fault_close_(bus->fault);
    ufm_can_mem_close_(bus->mem);
    free(bus);
}

ufm_can_bus_t *ufm_can_bus_wrap_mem_(ufm_can_mem_port_t *p)
{
    ufm_can_bus_t *b = calloc(1, sizeof *b);
    if (b) {
        b->kind = BUS_MEM;
        b->fd = -1;
        b->mem = p;
    }
    return b;
}

int ufm_can_bus_fd(const ufm_can_bus_t *bus)
{
    if (bus->mem)
        return -1; /* nothing to poll: frames are there or not at the handle's virtual time */
    return bus->fault ? ufm_can_fault_fd_(bus->fault) : bus->fd;
}

const char *ufm_can_bus_name(const ufm_can_bus_t *bus)
{
    if (bus->mem)
        return ufm_can_mem_name_(bus->mem);
    return bus->fault ? ufm_can_fault_name_(bus->fault) : bus->name;
}

ufm_can_bus_stats_t ufm_can_bus_stats(const ufm_can_bus_t *bus)
{
    if (bus->mem)
        return ufm_can_mem_bus_stats_(bus->mem);
    return bus->fault ? ufm_can_fault_bus_stats_(bus->fault) : bus->stats;
}

const ufm_can_fault_t *ufm_can_bus_fault_(const ufm_can_bus_t *bus) { return bus->fault; }

ufm_bus_status_t ufm_can_bus_send(ufm_can_bus_t *bus, const ufm_can_frame_t *f)
{
    if (bus->fault)
        return ufm_can_fault_send_(bus->fault, f);
    if (bus->mem)
        return ufm_can_mem_send_(bus->mem, f);
    if (f->dlc > 8 || f->id > CAN_SFF_MASK) {
        bus->stats.tx_failed++;
        return UFM_BUS_E_FRAME;
    }
    ssize_t n, want;
    if (bus->kind == BUS_SOCKETCAN) {
        struct can_frame cf;
        memset(&cf, 0, sizeof cf);
        cf.can_id = f->id;
        cf.can_dlc = f->dlc;
        memcpy(cf.data, f->data, f->dlc);
        want = (ssize_t)sizeof cf;
        n = write(bus->fd, &cf, sizeof cf);
        /* A down transition leaves ENETDOWN pending on the socket until some call reads it, and
         * a write does: after a down and up that nobody saw, the first write fails although the
         * interface is up again. The second attempt asks the interface itself (af_can refuses
         * each frame while it is down), so a frame is only dropped while the bus really is. */
        if (n < 0 && errno == ENETDOWN)
            n = write(bus->fd, &cf, sizeof cf);
    } else {
        uint8_t d[UFM_LB_SIZE] = {0};
        put_u32(d + 0, UFM_LB_MAGIC);
        d[4] = UFM_LB_VERSION;
        put_u32(d + 8, bus->node_id);
        put_u32(d + 12, bus->tx_seq++);
        put_u32(d + 16, f->id);
        d[5] = f->dlc;
        memcpy(d + 20, f->data, f->dlc);
        want = UFM_LB_SIZE;
        n = sendto(bus->fd, d, sizeof d, MSG_DONTWAIT, (struct sockaddr *)&bus->group, sizeof bus->group);
    }
    if (n != want) {
        bus->stats.tx_failed++;
        if (n < 0 && errno == ENETDOWN) {
            bus->stats.tx_down++;
            return UFM_BUS_E_DOWN;
        }
        /* The interface was deleted: the kernel has unbound the socket (ENXIO from then on). */
        if (n < 0 && (errno == ENODEV || errno == ENXIO))
            return UFM_BUS_E_IFACE;
        return (n < 0 && (errno == EAGAIN || errno == ENOBUFS)) ? UFM_BUS_E_AGAIN : UFM_BUS_E_SYS;
    }
    bus->stats.tx++;
    return UFM_BUS_OK;
}

/* Read the timestamp and the drop counter from the control messages of one recvmsg. */
static int64_t read_cmsgs(ufm_can_bus_t *bus, struct msghdr *msg)
{
    int64_t t = 0;
    for (struct cmsghdr *c = CMSG_FIRSTHDR(msg); c; c = CMSG_NXTHDR(msg, c)) {
        if (c->cmsg_level != SOL_SOCKET)
            continue;
        if (c->cmsg_type == SO_TIMESTAMPNS) {
            struct timespec ts;
            memcpy(&ts, CMSG_DATA(c), sizeof ts);
            t = (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
        } else if (c->cmsg_type == SO_RXQ_OVFL) {
            uint32_t ovfl;
            memcpy(&ovfl, CMSG_DATA(c), sizeof ovfl);
            /* The kernel's counter is cumulative per socket; count its increments. */
            bus->stats.rx_dropped += bus->have_ovfl ? (uint32_t)(ovfl - bus->last_ovfl) : ovfl;
            bus->last_ovfl = ovfl;
            bus->have_ovfl = 1;
        }
    }
    return t ? t : realtime_ns();
}

/* One non-blocking read: 1 = frame in *f, 0 = nothing (or skipped), -1 = error (errno). */
static int read_one(ufm_can_bus_t *bus, ufm_can_frame_t *f)
{
    uint8_t buf[64];
    char ctrl[CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t)) + 64];
    struct iovec iov = {.iov_base = buf, .iov_len = sizeof buf};
    struct msghdr msg = {.msg_iov = &iov, .msg_iovlen = 1, .msg_control = ctrl,
                         .msg_controllen = sizeof ctrl};
    ssize_t n = recvmsg(bus->fd, &msg, MSG_DONTWAIT);
    if (n < 0)
        return (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) ? 0 : -1;
    int64_t t = read_cmsgs(bus, &msg);
    if (bus->kind == BUS_SOCKETCAN) {
        struct can_frame cf;
        if (n != (ssize_t)sizeof cf) {
            bus->stats.rx_malformed++;
            return 0;
        }
        memcpy(&cf, buf, sizeof cf);
        if (cf.can_id & CAN_ERR_FLAG) {
            bus->stats.rx_error_frames++;
            return 0;
        }
        if ((cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) || cf.can_dlc > 8) {
            bus->stats.rx_malformed++; /* extended or remote frames are not ours */
            return 0;
        }
        f->id = cf.can_id & CAN_SFF_MASK;
        f->dlc = cf.can_dlc;
        memset(f->data, 0, sizeof f->data);
        memcpy(f->data, cf.data, cf.can_dlc);
    } else {
        if (n != UFM_LB_SIZE || get_u32(buf) != UFM_LB_MAGIC || buf[4] != UFM_LB_VERSION ||
            buf[5] > 8 || get_u32(buf + 16) > CAN_SFF_MASK) {
            bus->stats.rx_malformed++;
            return 0;
        }
        if (get_u32(buf + 8) == bus->node_id)
            return 0; /* our own frame */
        f->id = get_u32(buf + 16);
        if (!passes_filter(bus, f->id))
            return 0;
        f->dlc = buf[5];
        memset(f->data, 0, sizeof f->data);
        memcpy(f->data, buf + 20, f->dlc);
    }
    f->t_ns = t;
    bus->stats.rx++;
    return 1;
}

static int64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

/* The status of a failed receive. A down interface is not an error of the handle: SocketCAN
 * reports the transition once, as the socket's pending error (POLLERR, then ENETDOWN from the
 * next recvmsg, ahead of frames still queued), and reading it clears it, so the next call waits
 * as on a silent bus instead of spinning on the error. */
static ufm_bus_status_t recv_failed(ufm_can_bus_t *bus, int err)
{
    if (err == ENETDOWN) {
        bus->stats.rx_down++;
        return UFM_BUS_E_DOWN;
    }
    /* The interface was deleted: the kernel has unbound the socket, nothing will come again. */
    if (err == ENODEV)
        return UFM_BUS_E_IFACE;
    return UFM_BUS_E_SYS;
}

ufm_bus_status_t ufm_can_bus_recv(ufm_can_bus_t *bus, ufm_can_frame_t *f, int64_t timeout_ns)
{
    if (bus->fault)
        return ufm_can_fault_recv_(bus->fault, f, timeout_ns);
    if (bus->mem)
        return ufm_can_mem_recv_(bus->mem, f, timeout_ns);
    const int64_t deadline = timeout_ns > 0 ? mono_ns() + timeout_ns : 0;
    for (;;) {
        /* Drain what is already queued first: skipped datagrams must not cost a poll each. */
        for (;;) {
            int r = read_one(bus, f);
            if (r > 0)
                return UFM_BUS_OK;
            if (r < 0)
                return recv_failed(bus, errno);
            int more;
            if (ioctl(bus->fd, FIONREAD, &more) < 0 || more == 0)
                break;
        }
        struct timespec ts, *tsp = NULL;
        if (timeout_ns == 0)
            return UFM_BUS_TIMEOUT;
        if (timeout_ns > 0) {
            int64_t left = deadline - mono_ns();
            if (left <= 0)
                return UFM_BUS_TIMEOUT;
            ts.tv_sec = (time_t)(left / 1000000000);
            ts.tv_nsec = (long)(left % 1000000000);
            tsp = &ts;
        }
        struct pollfd p = {.fd = bus->fd, .events = POLLIN};
        if (ppoll(&p, 1, tsp, NULL) < 0 && errno != EINTR)
            return UFM_BUS_E_SYS;
    }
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
