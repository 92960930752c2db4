/* can_raw_probe IFACE ID#DATA [READY_FILE]
 *
 * Proves that a program can use SocketCAN: opens a PF_CAN raw socket, asks for kernel receive
 * timestamps (SO_TIMESTAMP), binds it to IFACE with a filter for ID, creates READY_FILE (so that a
 * script knows when to send), then waits up to 30 s for one classic frame ID#DATA (candump/cansend
 * notation, standard 11-bit ID) and checks its ID, length, payload and timestamp.
 * Exit status 0 when all of that holds, 1 otherwise, 2 on bad arguments. Part of the vcan smoke
 * test, run inside tools/vm-run (this host's kernel has no CAN: socket() fails with EAFNOSUPPORT).
 */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

static int fail(const char *what) {
  fprintf(stderr, "can_raw_probe: %s: %s\n", what, strerror(errno));
  return 1;
}

static int hexval(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

/* "123#DEADBE" -> id 0x123, len 3, data DE AD BE. Returns 0 on success. */
static int parse_frame(const char *s, struct can_frame *f) {
  memset(f, 0, sizeof *f);
  const char *hash = strchr(s, '#');
  if (!hash || hash - s != 3) return -1;
  for (const char *p = s; p < hash; p++) {
    int v = hexval(*p);
    if (v < 0) return -1;
    f->can_id = (f->can_id << 4) | (canid_t)v;
  }
  if (f->can_id > CAN_SFF_MASK) return -1;
  const char *d = hash + 1;
  size_t n = strlen(d);
  if (n % 2 != 0 || n / 2 > CAN_MAX_DLEN) return -1;
  for (size_t i = 0; i < n / 2; i++) {
    int hi = hexval(d[2 * i]), lo = hexval(d[2 * i + 1]);
    if (hi < 0 || lo < 0) return -1;
    f->data[i] = (__u8)(hi << 4 | lo);
  }
  f->len = (__u8)(n / 2);
  return 0;
}

static void format_frame(const struct can_frame *f, char *buf, size_t size) {
  int k = snprintf(buf, size, "%03X#", f->can_id & CAN_SFF_MASK);
  for (unsigned i = 0; i < f->len && i < CAN_MAX_DLEN && k > 0 && (size_t)k + 3 <= size; i++) {
    k += snprintf(buf + k, size - (size_t)k, "%02X", f->data[i]);
  }
}

int main(int argc, char **argv) {
  if (argc < 3 || argc > 4) {
    fprintf(stderr, "usage: can_raw_probe IFACE ID#DATA [READY_FILE]\n");
    return 2;
  }
  const char *ifname = argv[1];
  struct can_frame want;
  if (parse_frame(argv[2], &want) != 0) {
    fprintf(stderr, "can_raw_probe: '%s' is not ID#DATA with a 3-digit hex ID and <= 8 bytes\n",
            argv[2]);
    return 2;
  }

  int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s < 0) return fail("socket(PF_CAN, SOCK_RAW, CAN_RAW)");
  int on = 1;
  if (setsockopt(s, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) != 0)
    return fail("setsockopt(SO_TIMESTAMP)");
  struct can_filter filter = {.can_id = want.can_id,
                              .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
  if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, &filter, sizeof filter) != 0)
    return fail("setsockopt(CAN_RAW_FILTER)");
  struct timeval rcvtimeo = {.tv_sec = 30, .tv_usec = 0};
  if (setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &rcvtimeo, sizeof rcvtimeo) != 0)
    return fail("setsockopt(SO_RCVTIMEO)");
  unsigned ifindex = if_nametoindex(ifname);
  if (ifindex == 0) return fail(ifname);
  struct sockaddr_can addr = {.can_family = AF_CAN, .can_ifindex = (int)ifindex};
  if (bind(s, (struct sockaddr *)&addr, sizeof addr) != 0) return fail("bind");

  if (argc == 4) {
    int fd = open(argv[3], O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0 || close(fd) != 0) return fail(argv[3]);
  }

  struct can_frame got;
  char ctrl[CMSG_SPACE(sizeof(struct timeval))];
  struct iovec iov = {.iov_base = &got, .iov_len = sizeof got};
  struct sockaddr_can from;
  struct msghdr msg = {.msg_name = &from, .msg_namelen = sizeof from, .msg_iov = &iov,
                       .msg_iovlen = 1, .msg_control = ctrl, .msg_controllen = sizeof ctrl};
  ssize_t n = recvmsg(s, &msg, 0);
  if (n < 0) return fail(errno == EAGAIN ? "recvmsg: no frame within 30 s" : "recvmsg");
  struct timeval now;
  gettimeofday(&now, NULL);
  close(s);
  if (n != (ssize_t)sizeof got) {
    fprintf(stderr, "can_raw_probe: read %zd bytes, not a classic CAN frame (%zu)\n", n, sizeof got);
    return 1;
  }

  char want_s[32], got_s[32];
  format_frame(&want, want_s, sizeof want_s);
  format_frame(&got, got_s, sizeof got_s);
  if ((got.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0 || got.can_id != want.can_id ||
      got.len != want.len || memcmp(got.data, want.data, want.len) != 0) {
    fprintf(stderr, "can_raw_probe: received %s (can_id 0x%X), expected %s\n", got_s, got.can_id,
            want_s);
    return 1;
  }

  const struct timeval *ts = NULL;
  for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMP) ts = (const void *)CMSG_DATA(c);
  }
  if (!ts) {
    fprintf(stderr, "can_raw_probe: no SCM_TIMESTAMP with the frame\n");
    return 1;
  }
  double t_rx = (double)ts->tv_sec + 1e-6 * (double)ts->tv_usec;
  double t_now = (double)now.tv_sec + 1e-6 * (double)now.tv_usec;
  double age = t_now - t_rx;
  /* The stamp is taken when the kernel queues the frame, so it must precede our wake-up. */
  if (ts->tv_sec == 0 || age < 0.0 || age > 30.0) {
    fprintf(stderr, "can_raw_probe: implausible kernel timestamp %.6f (now %.6f)\n", t_rx, t_now);
    return 1;
  }
  char ifn[IF_NAMESIZE] = "?";
  if_indextoname((unsigned)from.can_ifindex, ifn);
  printf("can_raw_probe: PF_CAN raw socket on %s received %s from %s, kernel rx timestamp (%.6f), "
         "%.0f us before user space had it\n",
         ifname, got_s, ifn, t_rx, age * 1e6);
  return 0;
}
