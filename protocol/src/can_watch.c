#include "ufm/can_watch.h"

#include <string.h>

void ufm_can_watch_init(ufm_can_watch_t *w, int64_t min_interval_ns)
{
    memset(w, 0, sizeof *w);
    w->min_interval_ns = min_interval_ns;
}

int ufm_can_watch_poll(ufm_can_watch_t *w, const ufm_can_mailbox_t *mb, const ufm_can_bus_stats_t *bus,
                       int64_t now_ns, ufm_can_report_t out[UFM_WATCH_COUNT])
{
    const ufm_can_bus_stats_t none = {0};
    if (!bus)
        bus = &none;
    const uint64_t now[UFM_WATCH_COUNT] = {
        [UFM_WATCH_LOST] = ufm_can_mailbox_lost(mb),
        [UFM_WATCH_LATE] = ufm_can_mailbox_late(mb),
        [UFM_WATCH_REPEATED] = ufm_can_mailbox_repeated(mb),
        [UFM_WATCH_BAD_CRC] = mb->bad_crc,
        [UFM_WATCH_BAD_DLC] = mb->bad_dlc,
        [UFM_WATCH_BAD_RANGE] = mb->bad_range,
        [UFM_WATCH_UNKNOWN_ID] = mb->unknown_id,
        [UFM_WATCH_MALFORMED] = bus->rx_malformed,
        [UFM_WATCH_ERROR_FRAMES] = bus->rx_error_frames,
        [UFM_WATCH_RX_DROPPED] = bus->rx_dropped,
        [UFM_WATCH_TX_FAILED] = bus->tx_failed - bus->tx_down,
        [UFM_WATCH_DOWN] = bus->rx_down + bus->tx_down,
    };
    int n = 0;
    for (int k = 0; k < UFM_WATCH_COUNT; ++k) {
        /* lost can shrink (a frame counted lost arrives late): report growth only, and keep
         * the mark where it is until the count passes it again */
        if (now[k] <= w->reported[k])
            continue;
        if (w->have[k] && now_ns - w->last_ns[k] < w->min_interval_ns)
            continue;
        out[n++] = (ufm_can_report_t){(ufm_can_watch_kind_t)k, now[k], now[k] - w->reported[k]};
        w->reported[k] = now[k];
        w->last_ns[k] = now_ns;
        w->have[k] = 1;
    }
    return n;
}

const char *ufm_can_watch_what(ufm_can_watch_kind_t kind)
{
    switch (kind) {
    case UFM_WATCH_LOST: return "frames lost (rolling-counter gaps)";
    case UFM_WATCH_LATE: return "late frames refused (older than the newest)";
    case UFM_WATCH_REPEATED: return "repeated frames (same counter)";
    case UFM_WATCH_BAD_CRC: return "frames with a bad CRC";
    case UFM_WATCH_BAD_DLC: return "frames with a wrong length";
    case UFM_WATCH_BAD_RANGE: return "frames with out-of-range raw values";
    case UFM_WATCH_UNKNOWN_ID: return "frames with unexpected ids";
    case UFM_WATCH_MALFORMED: return "malformed frames";
    case UFM_WATCH_ERROR_FRAMES: return "CAN error frames";
    case UFM_WATCH_RX_DROPPED: return "frames dropped by the kernel";
    case UFM_WATCH_TX_FAILED: return "frames the transport refused to send";
    case UFM_WATCH_DOWN: return "interface-down reports (sends refused, transitions seen)";
    case UFM_WATCH_COUNT: break;
    }
    return "?";
}
