/* The kernel socket transports: SocketCAN (a CAN_RAW socket) and loopback (UDP multicast on
 * 127.0.0.1, TTL 0). Both are non-blocking sockets with kernel receive timestamps and the kernel's
 * drop counter, and share the receive loop and the mapping of errors to statuses; they differ in
 * how a frame is written (encode) and read (decode), so each has its own operations table. */
#define _GNU_SOURCE
#include "can_bus_ops.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#define UFM_LOOPBACK_GROUP "239.255.76.81"
#define UFM_LOOPBACK_PORT 7681
#define UFM_WIRE_PORT 7682 /* a "wire:" bus's default port: its own bus, not the plain loopback's */
/* Loopback datagram: magic, version, length, kind, sender, sequence, id, data, time. Fixed
 * layout, little endian. Kind: a frame on a plain loopback bus; on a "wire:" bus, a node's
 * request to send, or a frame the bus carried (its time: the end of the frame on the wire). */
#define UFM_LB_MAGIC 0x4e414355u /* "UCAN" */
#define UFM_LB_VERSION 2
#define UFM_LB_SIZE 36
enum { LB_FRAME = 0, LB_REQUEST = 1, LB_CARRIED = 2 };
/* The roles on a loopback group: a node of a plain bus, a node of a wire: bus, the wire itself. */
enum { ROLE_PLAIN = 0, ROLE_WIRED = 1, ROLE_WIRE = 2 };
#define MAX_FILTER 64

typedef struct sock sock_t;

/* One datagram of @p n bytes into *f: 1 = a frame, 0 = skipped (counted where it is not ours). */
typedef int (*decode_fn)(sock_t *s, const uint8_t *buf, ssize_t n, ufm_can_frame_t *f);

struct sock {
    int fd;
    decode_fn decode; /* how this transport's datagrams read */
    char name[IFNAMSIZ + 16];
    ufm_can_bus_stats_t stats;
    uint32_t last_ovfl; /* the kernel's cumulative drop counter, as last seen (if have_ovfl) */
    int have_ovfl;
    /* loopback only: the group, our node id (our own frames come back to us) and the filter */
    struct sockaddr_in group;
    uint32_t node_id, tx_seq;
    uint32_t filter[MAX_FILTER];
    size_t n_filter;
    int role;              /* ROLE_* */
    uint32_t last_sender;  /* the wire: who asked for the frame just read */
    int64_t carried_ns;    /* a wired node: the end on the wire of the frame just read (0: none) */
};

static int64_t now_ns(clockid_t c)
{
    struct timespec ts;
    clock_gettime(c, &ts);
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

/* ---- what both share ----------------------------------------------------------------------- */

/* A handle on @p ops with no socket yet, or NULL (and the reason) if out of memory. */
static ufm_can_bus_t *sock_new(const ufm_can_bus_ops_t *ops, decode_fn decode, char *err, size_t len)
{
    ufm_can_bus_t *b = ufm_can_bus_new_(ops, sizeof(sock_t));
    if (!b) {
        ufm_can_say_(err, len, UFM_BUS_E_SYS, "out of memory");
        return NULL;
    }
    sock_t *s = ufm_can_bus_state_(b);
    s->fd = -1;
    s->decode = decode;
    return b;
}

/* Hand an opened handle out, or close a half-opened one: the status of the open. */
static ufm_bus_status_t sock_opened(ufm_can_bus_t *b, ufm_bus_status_t st, ufm_can_bus_t **bus)
{
    if (st != UFM_BUS_OK)
        ufm_can_bus_close(b);
    else
        *bus = b;
    return st;
}

static void sock_close(void *state)
{
    sock_t *s = state;
    if (s->fd >= 0)
        close(s->fd);
}

static int sock_fd(const void *state) { return ((const sock_t *)state)->fd; }

static const char *sock_name(const void *state) { return ((const sock_t *)state)->name; }

static ufm_can_bus_stats_t sock_stats(const void *state) { return ((const sock_t *)state)->stats; }

/* A frame neither transport can carry is refused before it reaches the socket. */
static int sendable(sock_t *s, const ufm_can_frame_t *f)
{
    if (f->dlc > 8 || f->id > CAN_SFF_MASK) {
        s->stats.tx_failed++;
        return 0;
    }
    return 1;
}

/* The status of a write of @p n of @p want bytes, with errno as the write left it. */
static ufm_bus_status_t sent(sock_t *s, ssize_t n, ssize_t want)
{
    if (n == want) {
        s->stats.tx++;
        return UFM_BUS_OK;
    }
    s->stats.tx_failed++;
    if (n < 0 && errno == ENETDOWN) {
        s->stats.tx_down++;
        return UFM_BUS_E_DOWN;
    }
    /* The interface was deleted: the kernel has unbound the socket (ENXIO from then on). */
    if (n < 0 && (errno == ENODEV || errno == ENXIO))
        return UFM_BUS_E_IFACE;
    return (n < 0 && (errno == EAGAIN || errno == ENOBUFS)) ? UFM_BUS_E_AGAIN : UFM_BUS_E_SYS;
}

/* The timestamp and the drop counter from the control messages of one recvmsg. */
static int64_t read_cmsgs(sock_t *s, struct msghdr *msg)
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
            s->stats.rx_dropped += s->have_ovfl ? (uint32_t)(ovfl - s->last_ovfl) : ovfl;
            s->last_ovfl = ovfl;
            s->have_ovfl = 1;
        }
    }
    return t ? t : now_ns(CLOCK_REALTIME);
}

/* One non-blocking read: 1 = frame in *f, 0 = nothing (or skipped), -1 = error (errno). */
static int read_one(sock_t *s, ufm_can_frame_t *f)
{
    uint8_t buf[64];
    char ctrl[CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t)) + 64];
    struct iovec iov = {.iov_base = buf, .iov_len = sizeof buf};
    struct msghdr msg = {.msg_iov = &iov, .msg_iovlen = 1, .msg_control = ctrl,
                         .msg_controllen = sizeof ctrl};
    ssize_t n = recvmsg(s->fd, &msg, MSG_DONTWAIT);
    if (n < 0)
        return (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) ? 0 : -1;
    int64_t t = read_cmsgs(s, &msg);
    s->carried_ns = 0;
    if (!s->decode(s, buf, n, f))
        return 0;
    f->t_ns = s->carried_ns ? s->carried_ns : t;
    s->stats.rx++;
    return 1;
}

/* The status of a failed receive. A down interface is reported once per transition, as the
 * socket's pending error that this read cleared: the next call waits as on a silent bus. */
static ufm_bus_status_t recv_failed(sock_t *s, int err)
{
    if (err == ENETDOWN) {
        s->stats.rx_down++;
        return UFM_BUS_E_DOWN;
    }
    /* The interface was deleted: the kernel has unbound the socket, nothing will come again. */
    if (err == ENODEV)
        return UFM_BUS_E_IFACE;
    return UFM_BUS_E_SYS;
}

static ufm_bus_status_t sock_recv(void *state, ufm_can_frame_t *f, int64_t timeout_ns)
{
    sock_t *s = state;
    const int64_t deadline = timeout_ns > 0 ? now_ns(CLOCK_MONOTONIC) + timeout_ns : 0;
    for (;;) {
        /* Drain what is already queued first: skipped datagrams must not cost a poll each. */
        for (;;) {
            int r = read_one(s, f);
            if (r > 0)
                return UFM_BUS_OK;
            if (r < 0)
                return recv_failed(s, errno);
            int more;
            if (ioctl(s->fd, FIONREAD, &more) < 0 || more == 0)
                break;
        }
        struct timespec ts, *tsp = NULL;
        if (timeout_ns == 0)
            return UFM_BUS_TIMEOUT;
        if (timeout_ns > 0) {
            int64_t left = deadline - now_ns(CLOCK_MONOTONIC);
            if (left <= 0)
                return UFM_BUS_TIMEOUT;
            ts.tv_sec = (time_t)(left / 1000000000);
            ts.tv_nsec = (long)(left % 1000000000);
            tsp = &ts;
        }
        struct pollfd p = {.fd = s->fd, .events = POLLIN};
        if (ppoll(&p, 1, tsp, NULL) < 0 && errno != EINTR)
            return UFM_BUS_E_SYS;
    }
}

/* ---- SocketCAN ----------------------------------------------------------------------------- */

static ufm_bus_status_t socketcan_send(void *state, const ufm_can_frame_t *f)
{
    sock_t *s = state;
    if (!sendable(s, f))
        return UFM_BUS_E_FRAME;
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id;
    cf.can_dlc = f->dlc;
    memcpy(cf.data, f->data, f->dlc);
    ssize_t n = write(s->fd, &cf, sizeof cf);
    /* A write takes the socket's pending ENETDOWN of a down transition nobody saw, although the
     * interface may be up again: the second write asks the interface itself. */
    if (n < 0 && errno == ENETDOWN)
        n = write(s->fd, &cf, sizeof cf);
    return sent(s, n, (ssize_t)sizeof cf);
}

static int socketcan_decode(sock_t *s, const uint8_t *buf, ssize_t n, ufm_can_frame_t *f)
{
    struct can_frame cf;
    if (n != (ssize_t)sizeof cf) {
        s->stats.rx_malformed++;
        return 0;
    }
    memcpy(&cf, buf, sizeof cf);
    if (cf.can_id & CAN_ERR_FLAG) {
        s->stats.rx_error_frames++;
        return 0;
    }
    if ((cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) || cf.can_dlc > 8) {
        s->stats.rx_malformed++; /* extended or remote frames are not ours */
        return 0;
    }
    f->id = cf.can_id & CAN_SFF_MASK;
    f->dlc = cf.can_dlc;
    memset(f->data, 0, sizeof f->data);
    memcpy(f->data, cf.data, cf.can_dlc);
    return 1;
}

static const ufm_can_bus_ops_t socketcan_ops = {
    .send = socketcan_send, .recv = sock_recv, .fd = sock_fd,
    .name = sock_name, .stats = sock_stats, .close = sock_close,
};

/* The kernel filters by id; error frames are let through to be counted (a bus-off is not silent). */
static ufm_bus_status_t socketcan_filter(sock_t *s, const uint32_t *ids, size_t n_ids, char *err,
                                         size_t len)
{
    if (n_ids > 0) {
        struct can_filter flt[MAX_FILTER];
        if (n_ids > MAX_FILTER)
            return ufm_can_say_(err, len, UFM_BUS_E_SPEC, "socketcan: at most 64 filter ids");
        for (size_t i = 0; i < n_ids; ++i) {
            flt[i].can_id = ids[i];
            flt[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
        }
        if (setsockopt(s->fd, SOL_CAN_RAW, CAN_RAW_FILTER, flt, (socklen_t)(n_ids * sizeof *flt)) < 0)
            return ufm_can_say_(err, len, UFM_BUS_E_SYS, "socketcan: CAN_RAW_FILTER: %s", strerror(errno));
    }
    can_err_mask_t em = CAN_ERR_MASK;
    int one = 1;
    if (setsockopt(s->fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em) < 0 ||
        setsockopt(s->fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) < 0 ||
        setsockopt(s->fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0)
        return ufm_can_say_(err, len, UFM_BUS_E_SYS, "socketcan: setsockopt: %s", strerror(errno));
    return UFM_BUS_OK;
}

static ufm_bus_status_t socketcan_bind(sock_t *s, const char *ifname, const uint32_t *ids,
                                       size_t n_ids, char *err, size_t len)
{
    if (strlen(ifname) == 0 || strlen(ifname) >= IFNAMSIZ)
        return ufm_can_say_(err, len, UFM_BUS_E_SPEC, "socketcan: bad interface name '%s'", ifname);
    s->fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (s->fd < 0) {
        if (errno == EAFNOSUPPORT)
            return ufm_can_say_(err, len, UFM_BUS_E_NOCAN,
                                "socketcan: this kernel has no CAN support (socket(PF_CAN): %s); use "
                                "--can loopback, or run inside a VM with tools/vm-run", strerror(errno));
        return ufm_can_say_(err, len, UFM_BUS_E_SYS, "socketcan: socket(PF_CAN): %s", strerror(errno));
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    if (ioctl(s->fd, SIOCGIFINDEX, &ifr) < 0)
        return ufm_can_say_(err, len, UFM_BUS_E_IFACE,
                            "socketcan: no interface '%s' (%s); create it with tools/vcan-up", ifname,
                            strerror(errno));
    ufm_bus_status_t st = socketcan_filter(s, ids, n_ids, err, len);
    if (st != UFM_BUS_OK)
        return st;
    struct sockaddr_can addr = {.can_family = AF_CAN, .can_ifindex = ifr.ifr_ifindex};
    if (bind(s->fd, (struct sockaddr *)&addr, sizeof addr) < 0)
        return ufm_can_say_(err, len, UFM_BUS_E_SYS, "socketcan: bind %s: %s", ifname, strerror(errno));
    snprintf(s->name, sizeof s->name, "%s", ifname);
    return UFM_BUS_OK;
}

ufm_bus_status_t ufm_can_socketcan_open_(const char *args, const uint32_t *ids, size_t n_ids,
                                         ufm_can_bus_t **bus, char *err, size_t len)
{
    ufm_can_bus_t *b = sock_new(&socketcan_ops, socketcan_decode, err, len);
    if (!b)
        return UFM_BUS_E_SYS;
    return sock_opened(b, socketcan_bind(ufm_can_bus_state_(b), args, ids, n_ids, err, len), bus);
}

/* ---- loopback ------------------------------------------------------------------------------ */

/* One datagram of kind @p kind for @p f as @p sender's, stamped @p t_ns (LB_CARRIED). */
static ufm_bus_status_t loopback_put(sock_t *s, const ufm_can_frame_t *f, int kind, uint32_t sender, int64_t t_ns)
{
    if (!sendable(s, f))
        return UFM_BUS_E_FRAME;
    uint8_t d[UFM_LB_SIZE] = {0};
    put_u32(d + 0, UFM_LB_MAGIC);
    d[4] = UFM_LB_VERSION;
    d[5] = f->dlc;
    d[6] = (uint8_t)kind;
    put_u32(d + 8, sender);
    put_u32(d + 12, s->tx_seq++);
    put_u32(d + 16, f->id);
    memcpy(d + 20, f->data, f->dlc);
    put_u32(d + 28, (uint32_t)((uint64_t)t_ns & 0xFFFFFFFFu));
    put_u32(d + 32, (uint32_t)((uint64_t)t_ns >> 32));
    ssize_t n = sendto(s->fd, d, sizeof d, MSG_DONTWAIT, (struct sockaddr *)&s->group, sizeof s->group);
    return sent(s, n, UFM_LB_SIZE);
}

static ufm_bus_status_t loopback_send(void *state, const ufm_can_frame_t *f)
{
    sock_t *s = state;
    return loopback_put(s, f, s->role == ROLE_WIRED ? LB_REQUEST : LB_FRAME, s->node_id, 0);
}

/* The kind of datagram each role reads: a plain node frames, a wired node what the wire
 * carried, the wire the requests. Others are another role's and pass by uncounted. */
static int loopback_decode(sock_t *s, const uint8_t *buf, ssize_t n, ufm_can_frame_t *f)
{
    static const int reads[] = {[ROLE_PLAIN] = LB_FRAME, [ROLE_WIRED] = LB_CARRIED, [ROLE_WIRE] = LB_REQUEST};
    if (n != UFM_LB_SIZE || get_u32(buf) != UFM_LB_MAGIC || buf[4] != UFM_LB_VERSION ||
        buf[5] > 8 || buf[6] > LB_CARRIED || get_u32(buf + 16) > CAN_SFF_MASK) {
        s->stats.rx_malformed++;
        return 0;
    }
    if (buf[6] != reads[s->role])
        return 0;
    const uint32_t sender = get_u32(buf + 8);
    if (sender == s->node_id)
        return 0; /* our own frame */
    f->id = get_u32(buf + 16);
    if (!ufm_can_filter_passes_(s->filter, s->n_filter, f->id))
        return 0;
    f->dlc = buf[5];
    memset(f->data, 0, sizeof f->data);
    memcpy(f->data, buf + 20, f->dlc);
    s->last_sender = sender;
    if (s->role == ROLE_WIRED)
        s->carried_ns = (int64_t)((uint64_t)get_u32(buf + 28) | (uint64_t)get_u32(buf + 32) << 32);
    return 1;
}

static const ufm_can_bus_ops_t loopback_ops = {
    .send = loopback_send, .recv = sock_recv, .fd = sock_fd,
    .name = sock_name, .stats = sock_stats, .close = sock_close,
};

/* The group and port of "<group>:<port>" ("" for the default) and the filter, into @p s. */
static ufm_bus_status_t loopback_args(sock_t *s, const char *args, const uint32_t *ids, size_t n_ids,
                                      char group[64], unsigned *port, char *err, size_t len)
{
    if (*args) {
        char extra;
        if (sscanf(args, "%63[0-9.]:%u%c", group, port, &extra) != 2 || *port == 0 || *port > 65535)
            return ufm_can_say_(err, len, UFM_BUS_E_SPEC,
                                "loopback: expected loopback:<group>:<port>, e.g. loopback:%s:%d, got '%s'",
                                UFM_LOOPBACK_GROUP, UFM_LOOPBACK_PORT, args);
    }
    memset(&s->group, 0, sizeof s->group);
    s->group.sin_family = AF_INET;
    s->group.sin_port = htons((uint16_t)*port);
    if (inet_pton(AF_INET, group, &s->group.sin_addr) != 1 ||
        !IN_MULTICAST(ntohl(s->group.sin_addr.s_addr)))
        return ufm_can_say_(err, len, UFM_BUS_E_SPEC, "loopback: '%s' is not a multicast group", group);
    if (n_ids > MAX_FILTER)
        return ufm_can_say_(err, len, UFM_BUS_E_SPEC, "loopback: at most 64 filter ids");
    if (n_ids > 0) /* memcpy from NULL is undefined even for 0 bytes */
        memcpy(s->filter, ids, n_ids * sizeof *ids);
    s->n_filter = n_ids;
    return UFM_BUS_OK;
}

/* A socket on the group, bound to 127.0.0.1 with TTL 0 (nothing leaves the host) and our own
 * frames looped back to us (the node id filters them). */
static ufm_bus_status_t loopback_join(sock_t *s, const char *group, unsigned port, char *err, size_t len)
{
    s->fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (s->fd < 0)
        return ufm_can_say_(err, len, UFM_BUS_E_SYS, "loopback: socket: %s", strerror(errno));
    int one = 1, zero = 0;
    struct in_addr lo = {.s_addr = htonl(INADDR_LOOPBACK)};
    struct ip_mreq mreq = {.imr_multiaddr = s->group.sin_addr, .imr_interface = lo};
    unsigned char ttl = 0, loop = 1;
    int rcvbuf = 2 * 1024 * 1024;
    if (setsockopt(s->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) < 0 ||
        setsockopt(s->fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) < 0 ||
        setsockopt(s->fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0)
        return ufm_can_say_(err, len, UFM_BUS_E_SYS, "loopback: setsockopt: %s", strerror(errno));
    /* A small buffer only risks drops, which are counted; it is not worth failing over. Past
     * net.core.rmem_max only with CAP_NET_ADMIN (a recorder beside a lockstep run: 2 MB hold
     * about 0.2 s of its frames). */
    if (setsockopt(s->fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof rcvbuf) < 0)
        (void)setsockopt(s->fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    struct sockaddr_in bind_addr = s->group;
    if (bind(s->fd, (struct sockaddr *)&bind_addr, sizeof bind_addr) < 0)
        return ufm_can_say_(err, len, UFM_BUS_E_SYS, "loopback: bind %s:%u: %s", group, port, strerror(errno));
    if (setsockopt(s->fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) < 0 ||
        setsockopt(s->fd, IPPROTO_IP, IP_MULTICAST_IF, &lo, sizeof lo) < 0 ||
        setsockopt(s->fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) < 0 ||
        setsockopt(s->fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) < 0 ||
        setsockopt(s->fd, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof zero) < 0)
        return ufm_can_say_(err, len, UFM_BUS_E_SYS, "loopback: multicast on 127.0.0.1: %s", strerror(errno));
    return UFM_BUS_OK;
}

/* A random node id, never 0. */
static uint32_t node_id(void)
{
    uint32_t seed = 0;
    int ur = open("/dev/urandom", O_RDONLY | O_CLOEXEC);
    if (ur < 0 || read(ur, &seed, sizeof seed) != (ssize_t)sizeof seed)
        seed = (uint32_t)getpid() ^ (uint32_t)now_ns(CLOCK_REALTIME);
    if (ur >= 0)
        close(ur);
    return seed ? seed : 1;
}

/* A socket on the group of "<group>:<port>" (args; "" for the default at @p port) in @p role. */
static ufm_bus_status_t group_open(const char *args, unsigned port, int role, const uint32_t *ids, size_t n_ids,
                                   ufm_can_bus_t **bus, char *err, size_t len)
{
    ufm_can_bus_t *b = sock_new(&loopback_ops, loopback_decode, err, len);
    if (!b)
        return UFM_BUS_E_SYS;
    sock_t *s = ufm_can_bus_state_(b);
    s->role = role;
    char group[64] = UFM_LOOPBACK_GROUP;
    ufm_bus_status_t st = loopback_args(s, args, ids, n_ids, group, &port, err, len);
    if (st == UFM_BUS_OK)
        st = loopback_join(s, group, port, err, len);
    if (st == UFM_BUS_OK) {
        s->node_id = role == ROLE_WIRE ? 0 : node_id();
        snprintf(s->name, sizeof s->name, "%s:%u", role == ROLE_PLAIN ? "lo" : "wire", port);
    }
    return sock_opened(b, st, bus);
}

ufm_bus_status_t ufm_can_loopback_open_(const char *args, const uint32_t *ids, size_t n_ids,
                                        ufm_can_bus_t **bus, char *err, size_t len)
{
    return group_open(args, UFM_LOOPBACK_PORT, ROLE_PLAIN, ids, n_ids, bus, err, len);
}

/* "<bitrate>[:<group>:<port>]": the bit rate and what follows it. */
static ufm_bus_status_t wire_args(const char *args, long *bitrate, const char **rest, char *err, size_t len)
{
    char *end = NULL;
    errno = 0;
    const long b = strtol(args, &end, 10);
    if (end == args || errno || b < 10000 || b > 1000000 || (*end && *end != ':'))
        return ufm_can_say_(err, len, UFM_BUS_E_SPEC,
                            "wire: expected wire:<bitrate>[:<group>:<port>], a classic CAN bit rate of 10000 to "
                            "1000000 bit/s (e.g. wire:1000000), got 'wire:%s'", args);
    *bitrate = b;
    *rest = *end ? end + 1 : end;
    return UFM_BUS_OK;
}

ufm_bus_status_t ufm_can_wire_open_(const char *args, const uint32_t *ids, size_t n_ids, ufm_can_bus_t **bus,
                                    char *err, size_t len)
{
    long bitrate;
    const char *rest;
    ufm_bus_status_t st = wire_args(args, &bitrate, &rest, err, len);
    return st != UFM_BUS_OK ? st : group_open(rest, UFM_WIRE_PORT, ROLE_WIRED, ids, n_ids, bus, err, len);
}

ufm_bus_status_t ufm_can_wire_port_open(const char *spec, ufm_can_bus_t **port, long *bitrate, char *err, size_t len)
{
    *port = NULL;
    if (!spec || strncmp(spec, "wire:", 5) != 0)
        return ufm_can_say_(err, len, UFM_BUS_E_SPEC, "wire: expected wire:<bitrate>[:<group>:<port>], got '%s'",
                            spec ? spec : "(null)");
    const char *rest;
    ufm_bus_status_t st = wire_args(spec + 5, bitrate, &rest, err, len);
    return st != UFM_BUS_OK ? st : group_open(rest, UFM_WIRE_PORT, ROLE_WIRE, NULL, 0, port, err, len);
}

ufm_bus_status_t ufm_can_wire_port_take(ufm_can_bus_t *port, ufm_can_frame_t *f, uint32_t *sender, int64_t timeout_ns)
{
    const ufm_bus_status_t st = ufm_can_bus_recv(port, f, timeout_ns);
    const sock_t *s = ufm_can_bus_state_of_(port, &loopback_ops);
    if (st == UFM_BUS_OK && s)
        *sender = s->last_sender;
    return s ? st : UFM_BUS_E_SPEC;
}

ufm_bus_status_t ufm_can_wire_port_put(ufm_can_bus_t *port, const ufm_can_frame_t *f, uint32_t sender)
{
    sock_t *s = (sock_t *)ufm_can_bus_state_of_(port, &loopback_ops);
    if (!s || s->role != ROLE_WIRE)
        return UFM_BUS_E_SPEC;
    return loopback_put(s, f, LB_CARRIED, sender, f->t_ns);
}
