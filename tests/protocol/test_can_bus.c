/* The loopback transport has bus semantics (every other node sees every frame, in order, and a
 * node never sees its own), filters work, garbage is counted and never handed out, bad specs are
 * refused with a message, and the candump log line is byte-exact.
 * With UFM_TEST_CAN_SPEC=socketcan:vcan0 (the vcan test runs it so inside the VM) the same
 * semantics are checked on a real SocketCAN interface; the datagram-garbage case is loopback's,
 * and the interface-down case SocketCAN's (it sets the interface down and up: root only). */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <check.h>
#include <errno.h>
#include <net/if.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "ufm/can_bus.h"
#include "ufm/can_fault.h"
#include "ufm/can_mailbox.h"
#include "ufm/can_protocol.h"
#include "ufm_check.h"

static char spec[64];
static unsigned port;

static int socketcan;

static void setup(void)
{
    const char *env = getenv("UFM_TEST_CAN_SPEC");
    if (env && *env) {
        snprintf(spec, sizeof spec, "%s", env);
        socketcan = strncmp(env, "socketcan:", 10) == 0;
        return;
    }
    /* A port of our own: tests may run in parallel with other processes on the default group. */
    port = 20000u + (unsigned)getpid() % 20000u;
    snprintf(spec, sizeof spec, "loopback:239.255.76.82:%u", port);
}

static ufm_can_bus_t *open_ok(const uint32_t *ids, size_t n)
{
    ufm_can_bus_t *b = NULL;
    char err[256];
    ufm_bus_status_t st = ufm_can_bus_open(spec, ids, n, &b, err, sizeof err);
    ck_assert_msg(st == UFM_BUS_OK, "%s", err);
    return b;
}

START_TEST(test_bus_semantics)
{
    ufm_can_bus_t *a = open_ok(NULL, 0), *b = open_ok(NULL, 0), *c = open_ok(NULL, 0);
    ufm_can_frame_t f, g;
    enum { N = 2000 };
    for (int i = 0; i < N; ++i) {
        f.id = (uint32_t)(0x100 + i % 16);
        f.dlc = (uint8_t)(i % 9);
        for (int k = 0; k < 8; ++k)
            f.data[k] = (uint8_t)(i * 7 + k);
        ck_assert_int_eq(ufm_can_bus_send(a, &f), UFM_BUS_OK);
        for (int r = 0; r < 2; ++r) {
            ufm_can_bus_t *rx = r ? c : b;
            ck_assert_int_eq(ufm_can_bus_recv(rx, &g, 100000000), UFM_BUS_OK);
            ck_assert_uint_eq(g.id, f.id);
            ck_assert_uint_eq(g.dlc, f.dlc);
            ck_assert_int_eq(memcmp(g.data, f.data, f.dlc), 0);
            for (int k = f.dlc; k < 8; ++k)
                ck_assert_uint_eq(g.data[k], 0); /* bytes past dlc carry nothing */
            ck_assert_int_gt(g.t_ns, 0);
        }
    }
    ck_assert_int_eq(ufm_can_bus_recv(a, &g, 0), UFM_BUS_TIMEOUT); /* never its own */
    ufm_can_bus_stats_t sa = ufm_can_bus_stats(a), sb = ufm_can_bus_stats(b);
    ck_assert_uint_eq(sa.tx, N);
    ck_assert_uint_eq(sa.rx, 0);
    ck_assert_uint_eq(sb.rx, N);
    ck_assert_uint_eq(sb.rx_dropped, 0);
    /* B answers: A sees it, B does not. */
    f.id = 0x80;
    f.dlc = 8;
    ck_assert_int_eq(ufm_can_bus_send(b, &f), UFM_BUS_OK);
    ck_assert_int_eq(ufm_can_bus_recv(a, &g, 100000000), UFM_BUS_OK);
    ck_assert_uint_eq(g.id, 0x80);
    ck_assert_int_eq(ufm_can_bus_recv(b, &g, 0), UFM_BUS_TIMEOUT);
    ufm_can_bus_close(a);
    ufm_can_bus_close(b);
    ufm_can_bus_close(c);
}
END_TEST

START_TEST(test_filter_and_garbage)
{
    const uint32_t ids[] = {0x110};
    ufm_can_bus_t *tx = open_ok(NULL, 0), *rx = open_ok(ids, 1);
    ufm_can_frame_t f = {.dlc = 8}, g;
    f.id = 0x120;
    ufm_can_bus_send(tx, &f);
    f.id = 0x110;
    f.data[0] = 42;
    ufm_can_bus_send(tx, &f);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &g, 100000000), UFM_BUS_OK);
    ck_assert_uint_eq(g.id, 0x110);
    ck_assert_uint_eq(g.data[0], 42);
    if (socketcan) { /* the kernel, not we, parses SocketCAN frames */
        ufm_can_bus_close(tx);
        ufm_can_bus_close(rx);
        return;
    }

    /* Datagrams that are not our frames: short, wrong magic, dlc 9, extended id. */
    int s = socket(AF_INET, SOCK_DGRAM, 0);
    struct in_addr lo = {.s_addr = htonl(INADDR_LOOPBACK)};
    unsigned char ttl = 0;
    setsockopt(s, IPPROTO_IP, IP_MULTICAST_IF, &lo, sizeof lo);
    setsockopt(s, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
    struct sockaddr_in to = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    inet_pton(AF_INET, "239.255.76.82", &to.sin_addr);
    /* version 2: magic, version, dlc, kind (0: a frame of a plain bus), sender, sequence, id,
     * data, time */
    uint8_t good[36] = {0x55, 0x43, 0x41, 0x4e, 2, 8, 0, 0, 9, 9, 9, 9, 0, 0, 0, 0, 0x10, 0x01};
    enum { N_BAD = 7 };
    uint8_t bad[N_BAD][36];
    for (int i = 0; i < N_BAD; ++i)
        memcpy(bad[i], good, sizeof good);
    bad[1][0] = 0;       /* magic */
    bad[2][5] = 9;       /* dlc */
    bad[3][18] = 0x01;   /* id 0x10110 > 11 bits */
    bad[4][4] = 1;       /* version 1 */
    bad[5][6] = 3;       /* no such kind */
    bad[6][6] = 1;       /* a request to a wire: not this bus's, passed by uncounted */
    sendto(s, good, 10, 0, (struct sockaddr *)&to, sizeof to); /* short */
    sendto(s, good, 28, 0, (struct sockaddr *)&to, sizeof to); /* version 1's length */
    for (int i = 1; i < N_BAD; ++i)
        sendto(s, bad[i], sizeof bad[i], 0, (struct sockaddr *)&to, sizeof to);
    sendto(s, good, sizeof good, 0, (struct sockaddr *)&to, sizeof to); /* a valid one last */
    close(s);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &g, 100000000), UFM_BUS_OK);
    ck_assert_uint_eq(g.id, 0x110);
    ck_assert_uint_eq(ufm_can_bus_stats(rx).rx_malformed, 7);
    ufm_can_bus_close(tx);
    ufm_can_bus_close(rx);
}
END_TEST

START_TEST(test_timeout_and_bad_frames)
{
    ufm_can_bus_t *a = open_ok(NULL, 0);
    ufm_can_frame_t f = {.id = 0x800, .dlc = 8}, g;
    ck_assert_int_eq(ufm_can_bus_send(a, &f), UFM_BUS_E_FRAME);
    f.id = 0x100;
    f.dlc = 9;
    ck_assert_int_eq(ufm_can_bus_send(a, &f), UFM_BUS_E_FRAME);
    ck_assert_uint_eq(ufm_can_bus_stats(a).tx_failed, 2);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    ck_assert_int_eq(ufm_can_bus_recv(a, &g, 3000000), UFM_BUS_TIMEOUT);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double dt = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    ck_assert_double_ge(dt, 3e-3); /* waits at least as long as asked; never an upper bound */
    ufm_can_bus_close(a);
}
END_TEST

START_TEST(test_bad_specs)
{
    const char *bad[] = {"", "foo", "can0", "loopback:", "loopback:1.2.3.4:7000",
                         "loopback:239.1.1.1:0", "loopback:239.1.1.1:70000", "loopback:239.1.1.1",
                         "loopback:239.1.1.1:7000x", "socketcan:", "socketcan:waytoolonginterfacename0"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; ++i) {
        ufm_can_bus_t *b = (ufm_can_bus_t *)1;
        char err[256] = "";
        ck_assert_msg(ufm_can_bus_open(bad[i], NULL, 0, &b, err, sizeof err) == UFM_BUS_E_SPEC,
                      "spec '%s' was not refused", bad[i]);
        ck_assert_ptr_null(b);
        ck_assert_int_gt((int)strlen(err), 10);
    }
    ufm_can_bus_t *b = NULL;
    ck_assert_int_eq(ufm_can_bus_open(NULL, NULL, 0, &b, NULL, 0), UFM_BUS_E_SPEC);
}
END_TEST

START_TEST(test_socketcan_open_explains)
{
    /* On a kernel without CAN the error says so; on one with CAN an absent interface says that. */
    int s = socket(PF_CAN, SOCK_RAW, 1);
    int nocan = s < 0 && errno == EAFNOSUPPORT;
    if (s >= 0)
        close(s);
    ufm_can_bus_t *b = NULL;
    char err[256];
    ufm_bus_status_t st = ufm_can_bus_open("socketcan:ufmnope0", NULL, 0, &b, err, sizeof err);
    ck_assert_ptr_null(b);
    if (nocan) {
        ck_assert_int_eq(st, UFM_BUS_E_NOCAN);
        ck_assert_ptr_nonnull(strstr(err, "no CAN support"));
    } else {
        ck_assert_int_eq(st, UFM_BUS_E_IFACE);
        ck_assert_ptr_nonnull(strstr(err, "ufmnope0"));
    }
}
END_TEST

/* Set the interface of the SocketCAN spec up or down: 0, or the errno (EPERM without
 * CAP_NET_ADMIN). ioctl rather than `ip link`: the same dev_change_flags in the kernel. */
static int link_set(int up)
{
    int s = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%.15s", spec + strlen("socketcan:")); /* IFNAMSIZ */
    int e = 0;
    if (s < 0 || ioctl(s, SIOCGIFFLAGS, &ifr) < 0)
        e = errno;
    if (!e) {
        ifr.ifr_flags = (short)(up ? ifr.ifr_flags | IFF_UP : ifr.ifr_flags & ~IFF_UP);
        if (ioctl(s, SIOCSIFFLAGS, &ifr) < 0)
            e = errno;
    }
    if (s >= 0)
        close(s);
    return e;
}

static double since(const struct timespec *t0)
{
    struct timespec t1;
    clock_gettime(CLOCK_MONOTONIC, &t1);
    return (double)(t1.tv_sec - t0->tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0->tv_nsec);
}

/* A failed check must not leave the interface down for the cases after this one. */
static void ifdown_teardown(void)
{
    if (socketcan)
        link_set(1);
}

START_TEST(test_interface_down)
{
    if (!socketcan) {
        printf("can_bus: interface down/up: not checked, loopback has no interface to take down\n");
        return;
    }
    ufm_can_bus_t *tx = open_ok(NULL, 0), *rx = open_ok(NULL, 0);
    int e = link_set(0);
    if (e == EPERM) {
        printf("can_bus: interface down/up: not checked, setting %s down needs CAP_NET_ADMIN\n", spec);
        ufm_can_bus_close(tx);
        ufm_can_bus_close(rx);
        return;
    }
    ck_assert_msg(e == 0, "setting %s down: %s", spec, strerror(e));
    ufm_can_frame_t f = {.id = 0x123, .dlc = 2, .data = {1, 2}}, g;
    /* Every frame while down is refused as such, not as a system error. */
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_E_DOWN);
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_E_DOWN);
    ufm_can_bus_stats_t st = ufm_can_bus_stats(tx);
    ck_assert_uint_eq(st.tx, 0);
    ck_assert_uint_eq(st.tx_failed, 2);
    ck_assert_uint_eq(st.tx_down, 2);
    /* The receiver hears of the transition at once, once; then it waits as on a silent bus. */
    struct timespec t0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &g, 1000000000), UFM_BUS_E_DOWN);
    ck_assert_double_lt(since(&t0), 0.5);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &g, 100000000), UFM_BUS_TIMEOUT);
    ck_assert_double_ge(since(&t0), 0.1); /* no busy loop on the error */
    ck_assert_uint_eq(ufm_can_bus_stats(rx).rx_down, 1);

    ck_assert_int_eq(link_set(1), 0);
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK); /* the same handles, not reopened */
    ck_assert_int_eq(ufm_can_bus_recv(rx, &g, 1000000000), UFM_BUS_OK);
    ck_assert_uint_eq(g.id, 0x123);

    /* A down and up that neither handle saw: the stale error costs the sender no frame, and the
     * receiver is told of the outage once, before the frame. */
    ck_assert_int_eq(link_set(0), 0);
    ck_assert_int_eq(link_set(1), 0);
    f.data[0] = 7;
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
    ck_assert_uint_eq(ufm_can_bus_stats(tx).tx_down, 2);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &g, 1000000000), UFM_BUS_E_DOWN);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &g, 1000000000), UFM_BUS_OK);
    ck_assert_uint_eq(g.data[0], 7);
    ck_assert_uint_eq(ufm_can_bus_stats(rx).rx_down, 2);
    ck_assert_str_eq(ufm_bus_strerror(UFM_BUS_E_DOWN), "CAN interface is down");
    ufm_can_bus_close(tx);
    ufm_can_bus_close(rx);
}
END_TEST

/* Unlike a down interface, a deleted one is gone for good: the kernel unbinds the socket. On an
 * interface of its own (vcan, created with ip as root), so that the spec's stays. */
START_TEST(test_interface_deleted)
{
    if (!socketcan || system("ip link add dev ufmdel1 type vcan 2>/dev/null && ip link set dev ufmdel1 up") != 0) {
        printf("can_bus: interface deleted: not checked, needs SocketCAN, ip and CAP_NET_ADMIN\n");
        return;
    }
    ufm_can_bus_t *tx = NULL, *rx = NULL;
    char err[256];
    ck_assert_msg(ufm_can_bus_open("socketcan:ufmdel1", NULL, 0, &tx, err, sizeof err) == UFM_BUS_OK, "%s", err);
    ck_assert_msg(ufm_can_bus_open("socketcan:ufmdel1", NULL, 0, &rx, err, sizeof err) == UFM_BUS_OK, "%s", err);
    ck_assert_int_eq(system("ip link del dev ufmdel1"), 0);
    ufm_can_frame_t f = {.id = 0x123, .dlc = 1}, g;
    ck_assert_int_eq(ufm_can_bus_recv(rx, &g, 1000000000), UFM_BUS_E_IFACE);
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_E_IFACE);
    ck_assert_uint_eq(ufm_can_bus_stats(tx).tx_down, 0);
    ufm_can_bus_close(tx);
    ufm_can_bus_close(rx);
}
END_TEST

/* How a spec picks its transport, and what each refusal says: "loopback" alone and
 * "loopback:<group>:<port>" (not "loopback:" or "loopbackx"), "fault:<faults>:<inner>", the
 * unknown ones listed with the forms that exist; no handle or no spec; a message buffer of
 * NULL or of length 0 is never written; every status has its own text. */
START_TEST(test_open_dispatch)
{
    char err[256];
    ufm_can_bus_t *b = NULL;
    ck_assert_msg(ufm_can_bus_open("loopback", NULL, 0, &b, err, sizeof err) == UFM_BUS_OK, "%s", err);
    ufm_can_bus_close(b);
    char fspec[96];
    snprintf(fspec, sizeof fspec, "fault::%s", spec);
    ck_assert_msg(ufm_can_bus_open(fspec, NULL, 0, &b, err, sizeof err) == UFM_BUS_OK, "%s", err);
    ck_assert(strncmp(ufm_can_bus_name(b), "fault:", 6) == 0);
    ufm_can_bus_close(b);
    static const struct { const char *spec; const char *says; } bad[] = {
        {"loopbackx", "unknown transport 'loopbackx': use socketcan:<ifname>, loopback[:<group>:<port>], wire:<bitrate>[:<group>:<port>] or fault:<faults>:<inner spec>"},
        {"wire", "unknown transport 'wire'"},
        {"wire:", "wire: expected wire:<bitrate>"},
        {"wire:fast", "wire: expected wire:<bitrate>"},
        {"wire:9999", "wire: expected wire:<bitrate>"},
        {"wire:1000001", "wire: expected wire:<bitrate>"},
        {"wire:1000000x", "wire: expected wire:<bitrate>"},
        {"wire:1000000:1.2.3.4:7000", "loopback: '1.2.3.4' is not a multicast group"},
        {"wire:1000000:239.1.1.1", "loopback: expected loopback:<group>:<port>"},
        {"", "unknown transport ''"},
        {"Loopback", "unknown transport 'Loopback'"},
        {"fault", "unknown transport 'fault'"},
        {"fault:", "fault: expected fault:<key=value,...>:<inner spec>"},
        {"zzzzzzzzzzzzzz", "unknown transport 'zzzzzzzzzzzzzz'"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; ++i) {
        b = (ufm_can_bus_t *)1;
        ck_assert_int_eq(ufm_can_bus_open(bad[i].spec, NULL, 0, &b, err, sizeof err), UFM_BUS_E_SPEC);
        ck_assert_ptr_null(b);
        ck_assert_msg(strstr(err, bad[i].says) == err, "'%s': '%s'", bad[i].spec, err);
    }
    /* "socketcan:" is socketcan's to refuse (it says why), not an unknown transport */
    ck_assert_int_eq(ufm_can_bus_open("socketcan:", NULL, 0, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_msg(strstr(err, "unknown transport") == NULL, "%s", err);
    /* the fault counters of a handle that is not a fault: one */
    ck_assert_msg(ufm_can_bus_open(spec, NULL, 0, &b, err, sizeof err) == UFM_BUS_OK, "%s", err);
    ufm_can_fault_stats_t fs;
    ck_assert_int_eq(ufm_can_fault_stats(b, &fs), -1);
    ufm_can_bus_close(b);
    ck_assert_int_eq(ufm_can_bus_open("loopback", NULL, 0, NULL, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_str_eq(err, "no handle to open into");
    ck_assert_int_eq(ufm_can_bus_open(NULL, NULL, 0, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_str_eq(err, "no transport given (--can socketcan:vcan0 or --can loopback)");
    ck_assert_int_eq(ufm_can_bus_open("nonsense", NULL, 0, &b, NULL, 64), UFM_BUS_E_SPEC);
    strcpy(err, "untouched");
    ck_assert_int_eq(ufm_can_bus_open("nonsense", NULL, 0, &b, err, 0), UFM_BUS_E_SPEC);
    ck_assert_str_eq(err, "untouched");
    for (int a = UFM_BUS_OK; a <= UFM_BUS_E_DOWN; ++a) { /* the last status */
        const char *t = ufm_bus_strerror((ufm_bus_status_t)a);
        ck_assert_msg(strlen(t) > 1 && strcmp(t, "unknown status") != 0, "status %d: '%s'", a, t);
        for (int c = UFM_BUS_OK; c < a; ++c)
            ck_assert_str_ne(t, ufm_bus_strerror((ufm_bus_status_t)c));
    }
    ck_assert_str_eq(ufm_bus_strerror(UFM_BUS_OK), "ok");
    ck_assert_str_eq(ufm_bus_strerror((ufm_bus_status_t)99), "unknown status");
    ufm_can_bus_close(NULL);
}
END_TEST

START_TEST(test_candump_log_format)
{
    ufm_can_frame_t f = {.id = 0x100, .dlc = 8, .data = {0x40, 0x42, 0x0F, 0x00, 0x80, 0x84, 0x1E, 0x00},
                         .t_ns = 1609779922655421000LL};
    char line[64];
    ck_assert_int_eq(ufm_can_log_format(&f, "vcan0", line, sizeof line), 46);
    ck_assert_str_eq(line, "(1609779922.655421) vcan0 100#40420F0080841E00");
    f.dlc = 0;
    f.id = 0x7;
    f.t_ns = 5000;
    ufm_can_log_format(&f, "vcan0", line, sizeof line);
    ck_assert_str_eq(line, "(0.000005) vcan0 007#");
    ck_assert_int_eq(ufm_can_log_format(&f, "vcan0", line, 10), -1);
    /* a frame that says more than 8 bytes: its 8 */
    f = (ufm_can_frame_t){.id = 0x123, .dlc = 12, .data = {1, 2, 3, 4, 5, 6, 7, 8}, .t_ns = 0};
    ck_assert_int_eq(ufm_can_log_format(&f, "vcan0", line, sizeof line), 37);
    ck_assert_str_eq(line, "(0.000000) vcan0 123#0102030405060708");
    /* exactly the room it needs (the line and its NUL), no more: and nothing past out_len */
    f = (ufm_can_frame_t){.id = 0x100, .dlc = 2, .data = {0xAB, 0xCD}, .t_ns = 1000000000};
    ck_assert_int_eq(ufm_can_log_format(&f, "vcan0", line, sizeof line), 25);
    ck_assert_str_eq(line, "(1.000000) vcan0 100#ABCD");
    ck_assert_int_eq(ufm_can_log_format(&f, "vcan0", line, 26), 25);
    for (size_t len = 1; len <= 25; ++len) {
        memset(line, '~', sizeof line);
        ck_assert_int_eq(ufm_can_log_format(&f, "vcan0", line, len), -1);
        for (size_t k = len; k < sizeof line; ++k)
            ck_assert_msg(line[k] == '~', "out_len %zu: byte %zu written", len, k);
    }
}
END_TEST

/* A wire: bus: a node's frames go to the bus process only, as requests with its id; what the
 * bus puts on it reaches every other node, stamped with the end the bus gave it, and not its
 * sender; a plain loopback node on the same group and port sees neither. */
START_TEST(test_wire_transport)
{
    char wspec[96], err[256];
    snprintf(wspec, sizeof wspec, "wire:500000:239.255.76.82:%u", port + 1);
    ufm_can_bus_t *bus = NULL, *a = NULL, *b = NULL, *plain = NULL;
    long bitrate = 0;
    ck_assert_msg(ufm_can_wire_port_open(wspec, &bus, &bitrate, err, sizeof err) == UFM_BUS_OK, "%s", err);
    ck_assert_int_eq(bitrate, 500000);
    ck_assert_msg(ufm_can_bus_open(wspec, NULL, 0, &a, err, sizeof err) == UFM_BUS_OK, "%s", err);
    ck_assert_msg(ufm_can_bus_open(wspec, NULL, 0, &b, err, sizeof err) == UFM_BUS_OK, "%s", err);
    char pspec[96];
    snprintf(pspec, sizeof pspec, "loopback:239.255.76.82:%u", port + 1);
    ck_assert_msg(ufm_can_bus_open(pspec, NULL, 0, &plain, err, sizeof err) == UFM_BUS_OK, "%s", err);
    ck_assert(strncmp(ufm_can_bus_name(a), "wire:", 5) == 0);
    ufm_can_frame_t f = {.id = 0x110, .dlc = 3, .data = {1, 2, 3}}, g;
    uint32_t from_a = 0, from_b = 0;
    ck_assert_int_eq(ufm_can_bus_send(a, &f), UFM_BUS_OK);
    f.id = 0x080;
    ck_assert_int_eq(ufm_can_bus_send(b, &f), UFM_BUS_OK);
    ck_assert_int_eq(ufm_can_wire_port_take(bus, &g, &from_a, 100000000), UFM_BUS_OK);
    ck_assert_uint_eq(g.id, 0x110);
    ck_assert_int_gt(g.t_ns, 0);
    ck_assert_int_eq(ufm_can_wire_port_take(bus, &g, &from_b, 100000000), UFM_BUS_OK);
    ck_assert_uint_eq(g.id, 0x080);
    ck_assert(from_a != 0 && from_b != 0 && from_a != from_b);
    /* requests reach no node */
    ck_assert_int_eq(ufm_can_bus_recv(a, &g, 20000000), UFM_BUS_TIMEOUT);
    ck_assert_int_eq(ufm_can_bus_recv(b, &g, 0), UFM_BUS_TIMEOUT);
    ck_assert_int_eq(ufm_can_bus_recv(plain, &g, 0), UFM_BUS_TIMEOUT);
    /* a's frame carried, with its end on the wire */
    f = (ufm_can_frame_t){.id = 0x110, .dlc = 3, .data = {1, 2, 3}, .t_ns = 1234567890123456789LL};
    ck_assert_int_eq(ufm_can_wire_port_put(bus, &f, from_a), UFM_BUS_OK);
    ck_assert_int_eq(ufm_can_bus_recv(b, &g, 100000000), UFM_BUS_OK);
    ck_assert(g.id == 0x110 && g.dlc == 3 && g.data[2] == 3 && g.t_ns == 1234567890123456789LL);
    ck_assert_int_eq(ufm_can_bus_recv(a, &g, 20000000), UFM_BUS_TIMEOUT); /* not to its sender */
    ck_assert_int_eq(ufm_can_bus_recv(plain, &g, 0), UFM_BUS_TIMEOUT);
    ck_assert_int_eq(ufm_can_wire_port_take(bus, &g, &from_a, 0), UFM_BUS_TIMEOUT); /* nor the bus */
    ck_assert_uint_eq(ufm_can_bus_stats(plain).rx_malformed, 0);
    /* what only the bus may do */
    ck_assert_int_eq(ufm_can_wire_port_put(a, &f, from_a), UFM_BUS_E_SPEC);
    ck_assert_int_eq(ufm_can_wire_port_put(plain, &f, from_a), UFM_BUS_E_SPEC);
    ufm_can_bus_t *none = (ufm_can_bus_t *)1;
    ck_assert_int_eq(ufm_can_wire_port_open(pspec, &none, &bitrate, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_ptr_null(none);
    ck_assert_int_eq(ufm_can_wire_port_open("wire:12", &none, &bitrate, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_ptr_null(none);
    ufm_can_bus_close(a);
    ufm_can_bus_close(b);
    ufm_can_bus_close(plain);
    ufm_can_bus_close(bus);
}
END_TEST

/* Independent of the parser: the frame a line must give, written out by hand. */
static void expect_frame(const char *line, uint32_t id, const char *hex, int64_t t_ns)
{
    ufm_can_frame_t f;
    memset(&f, 0xA5, sizeof f);
    ck_assert_msg(ufm_can_log_parse(line, &f) == UFM_CAN_LOG_FRAME, "'%s' is a frame", line);
    ck_assert_uint_eq(f.id, id);
    ck_assert_uint_eq(f.dlc, strlen(hex) / 2);
    for (size_t i = 0; i < strlen(hex) / 2; ++i) {
        unsigned b = 0;
        sscanf(hex + 2 * i, "%2x", &b);
        ck_assert_uint_eq(f.data[i], b);
    }
    for (size_t i = strlen(hex) / 2; i < 8; ++i)
        ck_assert_uint_eq(f.data[i], 0);
    ck_assert_int_eq(f.t_ns, t_ns);
}

START_TEST(test_candump_log_parse)
{
    expect_frame("(1609779922.655421) vcan0 100#40420F0080841E00", 0x100, "40420F0080841E00", 1609779922655421000LL);
    expect_frame("(0.000005) vcan0 007#\n", 0x007, "", 5000);
    expect_frame("  (12.5) can0 7FF#abCD  \r\n", 0x7FF, "ABCD", 12500000000LL);
    expect_frame("(3.123456789) mem0 080#01", 0x080, "01", 3123456789LL);
    expect_frame("(3.000000001) x 000#0000000000000000", 0x000, "0000000000000000", 3000000001LL);
    expect_frame("(4.0) vcan0 0af#ff0a9F", 0x0AF, "FF0A9F", 4000000000LL); /* every edge digit, either case */
    /* frames of other kinds: extended ids, error frames, remote requests, CAN FD */
    const char *other[] = {"(1.0) vcan0 12345678#00", "(1.0) vcan0 20000080#0000000000000000",
                           "(1.0) vcan0 00000000#00", /* extended id 0 */ "(1.0) vcan0 123#R",
                           "(1.0) vcan0 123#r", "(1.0) vcan0 123##1112233"};
    for (size_t i = 0; i < sizeof other / sizeof *other; ++i) {
        ufm_can_frame_t f;
        ck_assert_msg(ufm_can_log_parse(other[i], &f) == UFM_CAN_LOG_OTHER, "'%s' is another kind", other[i]);
    }
    /* no frame: each line one way off */
    const char *none[] = {"", "\n", "# a comment", "(1.0) vcan0", "(1.0) vcan0 100", "(1.0) vcan0 100#0",
                          "(1.0) vcan0 100#000000000000000000", "(1.0) vcan0 10G#00", "(1.0) vcan0 100#0G",
                          "(1.0) vcan0 800#00", "(1.0) vcan0 1000#00", "(1.0) vcan0 10#00", "(1.0) vcan0 1234567G#00",
                          "1.0 vcan0 100#00", "(1) vcan0 100#00", "(1.0000000001) vcan0 100#00", "(-1.0) vcan0 100#00",
                          "(9000000001.0) vcan0 100#00", "(x.0) vcan0 100#00", "(1.0 vcan0 100#00",
                          /* the neighbours of the hex digits, in the id and in each half of the data */
                          "(1.0) vcan0 10g#00", "(1.0) vcan0 100#gg", "(1.0) vcan0 100#0`", "(1.0) vcan0 100#@0",
                          "(1.0) vcan0 100#/0", "(1.0) vcan0 100#:0", "(1.0) vcan0 100#1z22", "(1.0) vcan0 100#0011g2334455"};
    for (size_t i = 0; i < sizeof none / sizeof *none; ++i) {
        ufm_can_frame_t f;
        ck_assert_msg(ufm_can_log_parse(none[i], &f) == UFM_CAN_LOG_NONE, "'%s' is no frame", none[i]);
    }
    ufm_can_frame_t f;
    ck_assert_int_eq(ufm_can_log_parse(NULL, &f), UFM_CAN_LOG_NONE);
    ck_assert_int_eq(ufm_can_log_parse("(1.0) vcan0 100#00", NULL), UFM_CAN_LOG_NONE);
    /* what the writer writes, the parser reads back: 20000 frames of every id, length and time */
    uint64_t x = 88172645463325252ULL;
    for (int n = 0; n < 20000; ++n) {
        ufm_can_frame_t a = {0}, b;
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        a.id = (uint32_t)(x & 0x7FF);
        a.dlc = (uint8_t)((x >> 11) % 9);
        for (int i = 0; i < a.dlc; ++i)
            a.data[i] = (uint8_t)(x >> (16 + 5 * i));
        a.t_ns = (int64_t)((x >> 3) % 4000000000000000000ULL) / 1000 * 1000; /* the log keeps microseconds */
        char line[64];
        ck_assert_int_gt(ufm_can_log_format(&a, "vcan0", line, sizeof line), 0);
        ck_assert_msg(ufm_can_log_parse(line, &b) == UFM_CAN_LOG_FRAME, "%s", line);
        ck_assert(b.id == a.id && b.dlc == a.dlc && memcmp(b.data, a.data, 8) == 0 && b.t_ns == a.t_ns);
    }
}
END_TEST

typedef struct {
    ufm_can_bus_t *tx;
    ufm_can_frame_t f;
} later_t;

static void *send_later(void *arg)
{
    later_t *l = arg;
    struct timespec ts = {0, 200000000};
    nanosleep(&ts, NULL);
    ufm_can_bus_send(l->tx, &l->f);
    return NULL;
}

/* A drain waits up to its timeout for the first frame - one sent 200 ms later by another thread
 * comes in that wait - and takes what follows it without waiting; with timeout 0 it waits for
 * nothing. */
START_TEST(test_drain_waits_for_the_first)
{
    ufm_can_bus_t *a = open_ok(NULL, 0), *b = open_ok(NULL, 0);
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS), 0);
    int64_t seen[UFM_MSG_COUNT] = {0};
    ck_assert_int_eq(ufm_can_mailbox_drain(&mb, b, ufm_clock_real(), 0, seen), 0);
    later_t l = {a, {0}};
    const ufm_msg_joints_t j = {{3.0, 0.3}, 0};
    ck_assert_int_eq(ufm_can_encode_joints(&j, 1, &l.f), UFM_CAN_OK);
    pthread_t th;
    ck_assert_int_eq(pthread_create(&th, NULL, send_later, &l), 0);
    ck_assert_int_eq(ufm_can_mailbox_drain(&mb, b, ufm_clock_real(), 10000000000LL, seen), 1);
    pthread_join(th, NULL);
    ck_assert_int_gt(seen[UFM_MSG_JOINTS], 0);
    ufm_can_bus_close(a);
    ufm_can_bus_close(b);
}
END_TEST

int main(void)
{
    setup();
    Suite *su = suite_create("can_bus");
    TCase *tc = tcase_create("loopback");
    tcase_set_timeout(tc, 30);
    tcase_add_test(tc, test_bus_semantics);
    tcase_add_test(tc, test_drain_waits_for_the_first);
    tcase_add_test(tc, test_filter_and_garbage);
    tcase_add_test(tc, test_timeout_and_bad_frames);
    tcase_add_test(tc, test_bad_specs);
    tcase_add_test(tc, test_socketcan_open_explains);
    printf("can_bus: transport under test: %s\n", spec);
    tcase_add_test(tc, test_candump_log_format);
    tcase_add_test(tc, test_candump_log_parse);
    tcase_add_test(tc, test_wire_transport);
    tcase_add_test(tc, test_open_dispatch);
    suite_add_tcase(su, tc);
    TCase *down = tcase_create("interface_down");
    tcase_set_timeout(down, 30);
    tcase_add_checked_fixture(down, NULL, ifdown_teardown);
    tcase_add_test(down, test_interface_down);
    tcase_add_test(down, test_interface_deleted);
    suite_add_tcase(su, down);
    return ufm_check_run(su, CK_ENV, CK_NOFORK); /* one process: the port is ours for the whole suite */
}
