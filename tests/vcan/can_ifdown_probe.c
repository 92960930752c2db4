/* can_ifdown_probe IFACE
 *
 * Records what a PF_CAN raw socket sees while IFACE is set down and up again with `ip link set`,
 * and checks the few facts that protocol/src/can_socket.c builds its UFM_BUS_E_DOWN handling on:
 *   - write() on a socket bound to a down interface fails with ENETDOWN, every time (af_can's
 *     can_send checks IFF_UP per frame), so a sender learns of the outage frame by frame;
 *   - the down transition also sets the socket's pending error (sk_err = ENETDOWN, raw.c's
 *     NETDEV_DOWN notifier): poll() reports POLLERR and the next recvmsg() fails with ENETDOWN,
 *     once, ahead of frames already queued; after that poll and recvmsg behave as on a silent bus
 *     (no POLLERR, EAGAIN), so a receive loop does not spin while the interface stays down;
 *   - a poll() that is already waiting is woken by the transition;
 *   - after `up` the same sockets send and receive again, without reopening or rebinding;
 *   - unlike a deleted interface (on a vcan of its own), which unbinds the socket for good.
 * It prints one line per observation (the report quotes them) and exits 0 when all of that holds,
 * 1 when something differs, 2 on bad arguments. Run as root in tools/vm-run: this host's kernel
 * has no CAN. It leaves IFACE up.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define TMP_IFACE "ufmdel0" /* created and deleted by the probe */

static const char *ifname;
static int failures;

static void check(int ok, const char *what)
{
    printf("can_ifdown_probe: %s %s\n", ok ? "ok  " : "FAIL", what);
    if (!ok)
        failures++;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int open_bound(void)
{
    int s = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (s < 0) {
        fprintf(stderr, "can_ifdown_probe: socket(PF_CAN): %s\n", strerror(errno));
        exit(1);
    }
    struct sockaddr_can a = {.can_family = AF_CAN, .can_ifindex = (int)if_nametoindex(ifname)};
    if (a.can_ifindex == 0 || bind(s, (struct sockaddr *)&a, sizeof a) != 0) {
        fprintf(stderr, "can_ifdown_probe: bind %s: %s\n", ifname, strerror(errno));
        exit(1);
    }
    return s;
}

static void link_set(const char *state)
{
    char cmd[64];
    snprintf(cmd, sizeof cmd, "ip link set dev %s %s", ifname, state);
    if (system(cmd) != 0) {
        fprintf(stderr, "can_ifdown_probe: '%s' failed\n", cmd);
        exit(1);
    }
}

/* write() one frame: 0 or the errno. */
static int send_one(int s, canid_t id)
{
    struct can_frame f = {.can_id = id, .len = 2, .data = {0xAB, 0xCD}};
    return write(s, &f, sizeof f) == (ssize_t)sizeof f ? 0 : errno;
}

/* recvmsg() one frame without waiting: the id, or -errno. */
static long recv_one(int s)
{
    struct can_frame f;
    ssize_t n = recv(s, &f, sizeof f, MSG_DONTWAIT);
    return n == (ssize_t)sizeof f ? (long)f.can_id : n < 0 ? -(long)errno : -(long)EPROTO;
}

static const char *rx_text(long r, char *buf, size_t len)
{
    if (r >= 0)
        snprintf(buf, len, "frame %03lX", r);
    else
        snprintf(buf, len, "-1 %s", strerrorname_np((int)-r) ? strerrorname_np((int)-r) : "?");
    return buf;
}

static const char *ev_text(short ev, char *buf, size_t len)
{
    snprintf(buf, len, "%s%s%s%s%s", ev ? "" : "0", ev & POLLIN ? "POLLIN " : "", ev & POLLOUT ? "POLLOUT " : "",
             ev & POLLERR ? "POLLERR " : "", ev & POLLHUP ? "POLLHUP " : "");
    return buf;
}

static short poll_now(int s, short events)
{
    struct pollfd p = {.fd = s, .events = events};
    return poll(&p, 1, 0) > 0 ? p.revents : 0;
}

static const char *en(int e) { return e ? strerrorname_np(e) : "0 (sent)"; }

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: can_ifdown_probe IFACE\n");
        return 2;
    }
    ifname = argv[1];
    setvbuf(stdout, NULL, _IOLBF, 0);
    char b1[64], b2[64], b3[64];
    int tx = open_bound(), rx = open_bound();

    check(send_one(tx, 0x101) == 0 && poll(&(struct pollfd){.fd = rx, .events = POLLIN}, 1, 1000) == 1 &&
              recv_one(rx) == 0x101,
          "baseline: a frame goes from one socket to the other");
    /* One frame left queued at rx across the transition: does the error come before it? */
    check(send_one(tx, 0x102) == 0, "a second frame is sent and left queued at the receiver");

    link_set("down");
    short ev_rx = poll_now(rx, POLLIN), ev_tx = poll_now(tx, POLLOUT);
    printf("can_ifdown_probe: after down: poll(rx, POLLIN) -> %s, poll(tx, POLLOUT) -> %s\n",
           ev_text(ev_rx, b1, sizeof b1), ev_text(ev_tx, b2, sizeof b2));
    check((ev_rx & POLLERR) && (ev_tx & POLLERR), "the down transition makes both sockets poll POLLERR");
    long r1 = recv_one(rx), r2 = recv_one(rx), r3 = recv_one(rx);
    printf("can_ifdown_probe: rx recv x3 while down -> %s | %s | %s\n", rx_text(r1, b1, sizeof b1),
           rx_text(r2, b2, sizeof b2), rx_text(r3, b3, sizeof b3));
    check(r1 == -ENETDOWN, "the first recv after down fails with ENETDOWN (the pending socket error)");
    check(r2 == 0x102 && r3 == -EAGAIN,
          "then the queued frame is still delivered, then EAGAIN: the error is reported once");
    ev_rx = poll_now(rx, POLLIN);
    printf("can_ifdown_probe: poll(rx) after that -> %s\n", ev_text(ev_rx, b1, sizeof b1));
    check(ev_rx == 0, "no POLLERR any more once the error was read: a receive loop waits, not spins");
    int w1 = send_one(tx, 0x103), w2 = send_one(tx, 0x103), w3 = send_one(tx, 0x103);
    printf("can_ifdown_probe: tx write x3 while down -> %s | %s | %s\n", en(w1), en(w2), en(w3));
    check(w1 == ENETDOWN && w2 == ENETDOWN && w3 == ENETDOWN, "every write while down fails with ENETDOWN");
    ev_tx = poll_now(tx, POLLOUT);
    printf("can_ifdown_probe: poll(tx, POLLOUT) after those writes -> %s\n", ev_text(ev_tx, b1, sizeof b1));
    check(!(ev_tx & POLLERR), "a write consumes the pending error too (sock_alloc_send_skb reads sk_err)");
    double t0 = now_s();
    int pr = poll(&(struct pollfd){.fd = rx, .events = POLLIN}, 1, 300);
    double waited = now_s() - t0;
    printf("can_ifdown_probe: poll(rx, 300 ms) while down -> %d after %.0f ms\n", pr, waited * 1e3);
    check(pr == 0 && waited > 0.25, "a poll while the interface stays down times out (nothing to report)");
    int late = open_bound();
    short ev_late = poll_now(late, POLLIN);
    long rl = recv_one(late);
    printf("can_ifdown_probe: a socket bound while down: bind ok, poll -> %s, recv -> %s\n",
           ev_text(ev_late, b1, sizeof b1), rx_text(rl, b2, sizeof b2));
    check(rl == -ENETDOWN, "binding to a down interface succeeds and reports ENETDOWN once");

    link_set("up");
    ev_rx = poll_now(rx, POLLIN);
    r1 = recv_one(rx);
    printf("can_ifdown_probe: after up: poll(rx) -> %s, recv -> %s\n", ev_text(ev_rx, b1, sizeof b1),
           rx_text(r1, b2, sizeof b2));
    check(ev_rx == 0 && r1 == -EAGAIN, "up sets no error: nothing is pending");
    w1 = send_one(tx, 0x104);
    int got = poll(&(struct pollfd){.fd = rx, .events = POLLIN}, 1, 1000);
    r1 = recv_one(rx);
    r2 = recv_one(late);
    printf("can_ifdown_probe: after up: write -> %s, rx recv -> %s, late socket recv -> %s\n", en(w1),
           rx_text(r1, b1, sizeof b1), rx_text(r2, b2, sizeof b2));
    check(w1 == 0 && got == 1 && r1 == 0x104 && r2 == 0x104, "frames flow again on the same sockets");

    /* A down and up that nobody saw: the pending error outlives the outage. */
    link_set("down");
    link_set("up");
    w1 = send_one(tx, 0x105);
    w2 = send_one(tx, 0x105);
    r1 = recv_one(rx);
    printf("can_ifdown_probe: down+up unseen, then: write -> %s, write -> %s, rx recv -> %s\n", en(w1), en(w2),
           rx_text(r1, b1, sizeof b1));
    check(w1 == ENETDOWN && w2 == 0,
          "a stale pending error fails the first write after up with ENETDOWN; the next one is sent");

    /* A poll that is already waiting when the interface goes down. */
    for (long r; (r = recv_one(rx)) >= 0 || r == -ENETDOWN;) {
    }
    pid_t child = fork();
    if (child == 0) {
        usleep(200000);
        link_set("down");
        _exit(0);
    }
    t0 = now_s();
    struct pollfd p = {.fd = rx, .events = POLLIN};
    pr = poll(&p, 1, 5000);
    waited = now_s() - t0;
    r1 = recv_one(rx);
    waitpid(child, NULL, 0);
    printf("can_ifdown_probe: poll(rx, 5 s) waiting across down -> %d (%s) after %.0f ms, recv -> %s\n", pr,
           ev_text(p.revents, b1, sizeof b1), waited * 1e3, rx_text(r1, b2, sizeof b2));
    check(pr == 1 && (p.revents & POLLERR) && waited < 4.0 && r1 == -ENETDOWN,
          "a waiting poll is woken by the down transition with POLLERR");
    link_set("up");
    /* tx has not touched its pending error of this transition yet: its first write takes it. */
    w1 = send_one(tx, 0x106);
    w2 = send_one(tx, 0x106);
    check(w1 == ENETDOWN && w2 == 0 && poll(&(struct pollfd){.fd = rx, .events = POLLIN}, 1, 1000) == 1 &&
              recv_one(rx) == 0x106,
          "after the second up: the sender's first write takes its stale ENETDOWN, the next flows");
    close(tx);
    close(rx);
    close(late);

    /* For contrast, a deleted interface: the socket is unbound for good, not just silent. */
    char cmd[96];
    snprintf(cmd, sizeof cmd, "ip link add dev %s type vcan && ip link set dev %s up", TMP_IFACE, TMP_IFACE);
    if (system(cmd) != 0) {
        fprintf(stderr, "can_ifdown_probe: '%s' failed\n", cmd);
        return 1;
    }
    const char *keep = ifname;
    ifname = TMP_IFACE;
    tx = open_bound();
    rx = open_bound();
    snprintf(cmd, sizeof cmd, "ip link del dev %s", TMP_IFACE);
    if (system(cmd) != 0) {
        fprintf(stderr, "can_ifdown_probe: '%s' failed\n", cmd);
        return 1;
    }
    r1 = recv_one(rx);
    r2 = recv_one(rx);
    w1 = send_one(tx, 0x107);
    w2 = send_one(tx, 0x107);
    printf("can_ifdown_probe: after ip link del: rx recv x2 -> %s | %s, tx write x2 -> %s | %s\n",
           rx_text(r1, b1, sizeof b1), rx_text(r2, b2, sizeof b2), en(w1), en(w2));
    check(r1 == -ENODEV && r2 == -EAGAIN && (w1 == ENODEV || w1 == ENXIO) && w2 == ENXIO,
          "a deleted interface: ENODEV once (pending error), then the unbound socket writes ENXIO");
    close(tx);
    close(rx);
    ifname = keep;
    printf("can_ifdown_probe: %s\n", failures ? "the kernel does not behave as can_socket.c assumes" : "all as assumed");
    return failures ? 1 : 0;
}
