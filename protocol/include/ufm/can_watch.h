/* Turns a node's receive and transport counters into fault reports: each period the node calls
 * ufm_can_watch_poll with its mailbox and bus counters, and gets one report per kind of fault
 * that grew since the last report of that kind, at most one per kind every min_interval_ns (a
 * flood of 16 000 bad frames a second is a few reports with counts, not 16 000 events). Every
 * faulty frame is in some report's count: nothing is summarised away, only batched. Pure: no
 * clock (the caller passes the time), no I/O, no allocation. */
#ifndef UFM_CAN_WATCH_H
#define UFM_CAN_WATCH_H

#include <stdint.h>

#include "ufm/can_bus.h"
#include "ufm/can_mailbox.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    UFM_WATCH_LOST = 0,     /**< rolling-counter gaps: frames never seen */
    UFM_WATCH_LATE,         /**< frames older than the newest: refused */
    UFM_WATCH_REPEATED,     /**< the newest counter again: duplicates, re-sends */
    UFM_WATCH_BAD_CRC,      /**< CRC-8 mismatch */
    UFM_WATCH_BAD_DLC,      /**< wrong length for the id */
    UFM_WATCH_BAD_RANGE,    /**< raw value no encoder produces */
    UFM_WATCH_UNKNOWN_ID,   /**< an id this node does not expect */
    UFM_WATCH_MALFORMED,    /**< not a valid CAN frame at all */
    UFM_WATCH_ERROR_FRAMES, /**< CAN error frames */
    UFM_WATCH_RX_DROPPED,   /**< frames the kernel dropped for this node */
    UFM_WATCH_TX_FAILED,    /**< frames the transport refused to send */
    UFM_WATCH_DOWN,         /**< the interface went down (transitions a receive saw, plus sends
                                 refused while down) */
    UFM_WATCH_COUNT
} ufm_can_watch_kind_t;

typedef struct {
    int64_t min_interval_ns;              /**< between two reports of one kind */
    uint64_t reported[UFM_WATCH_COUNT];   /**< total at the last report */
    int64_t last_ns[UFM_WATCH_COUNT];     /**< time of the last report */
    int have[UFM_WATCH_COUNT];            /**< 1 after the first report */
} ufm_can_watch_t;

typedef struct {
    ufm_can_watch_kind_t kind;
    uint64_t total; /**< of this kind since the node started */
    uint64_t since; /**< since the last report of this kind */
} ufm_can_report_t;

void ufm_can_watch_init(ufm_can_watch_t *w, int64_t min_interval_ns);

/**
 * Compare the counters with what was reported; fill @p out (room for UFM_WATCH_COUNT) with the
 * kinds due for a report at time @p now_ns and return how many. @p bus may be NULL (no
 * transport counters).
 */
int ufm_can_watch_poll(ufm_can_watch_t *w, const ufm_can_mailbox_t *mb, const ufm_can_bus_stats_t *bus,
                       int64_t now_ns, ufm_can_report_t out[UFM_WATCH_COUNT]);

/** Plural noun phrase for a kind, for report texts ("frames lost"). */
const char *ufm_can_watch_what(ufm_can_watch_kind_t kind);

#ifdef __cplusplus
}
#endif
#endif
