/* Wire time of a classic CAN data frame (ufm/can_wire.h). */
#include "ufm/can_wire.h"

#include <string.h>

/* The frame from SOF to the end of the CRC, unstuffed: one bit per byte; its length. */
static int unstuffed(const ufm_can_frame_t *f, uint8_t bits[34 + 64])
{
    int n = 0;
    const unsigned dlc = f->dlc > 8 ? 8u : f->dlc;
    const uint32_t id = f->id & 0x7FFu;
    bits[n++] = 0; /* SOF */
    for (int b = 10; b >= 0; --b)
        bits[n++] = (uint8_t)((id >> b) & 1u);
    bits[n++] = 0; /* RTR: data frame */
    bits[n++] = 0; /* IDE: base format */
    bits[n++] = 0; /* r0 */
    for (int b = 3; b >= 0; --b)
        bits[n++] = (uint8_t)((dlc >> b) & 1u);
    for (unsigned i = 0; i < dlc; ++i)
        for (int b = 7; b >= 0; --b)
            bits[n++] = (uint8_t)((f->data[i] >> b) & 1u);
    const uint16_t crc = ufm_can_crc15(bits, n);
    for (int b = 14; b >= 0; --b)
        bits[n++] = (uint8_t)((crc >> b) & 1u);
    return n;
}

uint16_t ufm_can_crc15(const uint8_t *bits, int n)
{
    uint16_t crc = 0;
    for (int i = 0; i < n; ++i) {
        const unsigned next = (bits[i] & 1u) ^ ((crc >> 14) & 1u);
        crc = (uint16_t)((crc << 1) & 0x7FFFu);
        if (next)
            crc ^= 0x4599u;
    }
    return crc;
}

int ufm_can_frame_stuff_bits(const ufm_can_frame_t *f)
{
    uint8_t bits[34 + 64];
    const int n = unstuffed(f, bits);
    /* after five equal bits a complement is inserted, and it starts the next run */
    int stuff = 0, run = 1;
    uint8_t last = bits[0];
    for (int i = 1; i < n; ++i) {
        if (bits[i] == last) {
            if (++run == 5) { /* also after the CRC's last bit: it is in the stuffed part */
                stuff++;
                last = (uint8_t)!last;
                run = 1;
            }
        } else {
            last = bits[i];
            run = 1;
        }
    }
    return stuff;
}

int ufm_can_frame_bits(const ufm_can_frame_t *f)
{
    const unsigned dlc = f->dlc > 8 ? 8u : f->dlc;
    return 34 + 8 * (int)dlc + ufm_can_frame_stuff_bits(f) + UFM_CAN_WIRE_TAIL_BITS;
}

int64_t ufm_can_frame_ns(const ufm_can_frame_t *f, long bitrate)
{
    if (bitrate <= 0)
        return -1;
    const int64_t bits = ufm_can_frame_bits(f);
    return (bits * 1000000000LL + bitrate - 1) / bitrate;
}

/* ---- the bus ------------------------------------------------------------------------------- */

int ufm_can_wire_init(ufm_can_wire_t *w, long bitrate, int64_t t0_ns)
{
    if (bitrate <= 0)
        return -1;
    memset(w, 0, sizeof *w);
    w->bitrate = bitrate;
    w->idle_at = t0_ns;
    w->on_wire = -1;
    return 0;
}

int ufm_can_wire_queue(ufm_can_wire_t *w, int node, const ufm_can_frame_t *f, int64_t t_ns)
{
    if (node < 0 || node >= UFM_CAN_WIRE_NODES)
        return -3;
    ufm_can_wire_node_t *n = &w->node[node];
    if (n->len > 0 && t_ns < n->ready[(n->head + n->len - 1) % UFM_CAN_WIRE_QUEUE])
        return -3;
    if (n->bus_off)
        return -2;
    if (n->len == UFM_CAN_WIRE_QUEUE) {
        n->dropped++;
        return -1;
    }
    const int k = (n->head + n->len) % UFM_CAN_WIRE_QUEUE;
    n->f[k] = *f;
    n->ready[k] = t_ns;
    n->len++;
    return 0;
}

/* The winner of the arbitration at the first instant from @p from on at which a first frame is
 * ready: its node (-1: none queued) and that instant. */
static int arbitrate(const ufm_can_wire_t *w, int64_t from, int64_t *at)
{
    int64_t t = INT64_MAX;
    for (int i = 0; i < UFM_CAN_WIRE_NODES; ++i) {
        const ufm_can_wire_node_t *n = &w->node[i];
        if (n->len > 0) {
            const int64_t r = n->ready[n->head] > from ? n->ready[n->head] : from;
            t = r < t ? r : t;
        }
    }
    int best = -1;
    for (int i = 0; i < UFM_CAN_WIRE_NODES; ++i) {
        const ufm_can_wire_node_t *n = &w->node[i];
        if (n->len > 0 && n->ready[n->head] <= t &&
            (best < 0 || (n->f[n->head].id & 0x7FFu) < (w->node[best].f[w->node[best].head].id & 0x7FFu)))
            best = i;
    }
    *at = t;
    return best;
}

/* Put the next frame on the wire if the bus is idle and one is queued. */
static void start_next(ufm_can_wire_t *w)
{
    if (w->on_wire >= 0)
        return;
    int64_t at;
    const int k = arbitrate(w, w->idle_at, &at);
    if (k < 0)
        return;
    const ufm_can_wire_node_t *n = &w->node[k];
    w->on_wire = k;
    w->start_ns = at;
    w->idle_at = at + ufm_can_frame_ns(&n->f[n->head], w->bitrate);
}

int ufm_can_wire_next(ufm_can_wire_t *w, int64_t t_ns, ufm_can_wire_tx_t *out)
{
    start_next(w);
    if (w->on_wire < 0 || w->idle_at > t_ns)
        return 0;
    ufm_can_wire_node_t *n = &w->node[w->on_wire];
    out->node = w->on_wire;
    out->f = n->f[n->head];
    out->queued_ns = n->ready[n->head];
    out->start_ns = w->start_ns;
    out->end_ns = w->idle_at;
    w->busy_ns += (uint64_t)(w->idle_at - w->start_ns);
    n->head = (n->head + 1) % UFM_CAN_WIRE_QUEUE;
    n->len--;
    n->sent++;
    if (n->tec > 0)
        n->tec--;
    w->on_wire = -1;
    return 1;
}

int ufm_can_wire_on_wire(ufm_can_wire_t *w, ufm_can_wire_tx_t *out)
{
    start_next(w);
    if (w->on_wire < 0)
        return 0;
    const ufm_can_wire_node_t *n = &w->node[w->on_wire];
    out->node = w->on_wire;
    out->f = n->f[n->head];
    out->queued_ns = n->ready[n->head];
    out->start_ns = w->start_ns;
    out->end_ns = w->idle_at;
    return 1;
}

int ufm_can_wire_error(ufm_can_wire_t *w, int64_t t_ns)
{
    start_next(w);
    if (w->on_wire < 0 || t_ns < w->start_ns || t_ns >= w->idle_at)
        return 0;
    ufm_can_wire_node_t *n = &w->node[w->on_wire];
    const int64_t bit = (1000000000LL + w->bitrate - 1) / w->bitrate;
    w->busy_ns += (uint64_t)(t_ns - w->start_ns);
    w->idle_at = t_ns + UFM_CAN_WIRE_ERROR_BITS * bit; /* the error frame, then arbitration again */
    w->busy_ns += (uint64_t)(UFM_CAN_WIRE_ERROR_BITS * bit);
    w->on_wire = -1;
    n->errors++;
    n->tec += 8;
    if (n->tec > 255) {
        n->bus_off = 1;
        n->dropped += (uint64_t)n->len;
        n->len = 0;
    }
    return 1;
}
