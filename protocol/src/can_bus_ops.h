/* Private to protocol/src: what a CAN transport (a provider) gives the bus interface.
 *
 * A ufm_can_bus_t is a pointer to its provider's operations plus the provider's private state,
 * allocated together at open (ufm_can_bus_new_). The public calls in can_bus.c dispatch through
 * the operations and know nothing else of a provider; a provider knows nothing of the others
 * (the fault wrapper holds an inner handle and reaches it through the public calls only). */
#ifndef UFM_CAN_BUS_OPS_H
#define UFM_CAN_BUS_OPS_H

#include <stddef.h>
#include <stdint.h>

#include "ufm/can_bus.h"

/** One provider's operations; each gets the handle's state (ufm_can_bus_state_). */
typedef struct {
    ufm_bus_status_t (*send)(void *state, const ufm_can_frame_t *f);
    ufm_bus_status_t (*recv)(void *state, ufm_can_frame_t *f, int64_t timeout_ns);
    int (*fd)(const void *state);
    const char *(*name)(const void *state);
    ufm_can_bus_stats_t (*stats)(const void *state);
    /** Release what open acquired (also on a half-opened state); the memory is can_bus.c's. */
    void (*close)(void *state);
} ufm_can_bus_ops_t;

/** A handle on @p ops with @p state_size bytes of zeroed state, or NULL if out of memory. */
ufm_can_bus_t *ufm_can_bus_new_(const ufm_can_bus_ops_t *ops, size_t state_size);

/** The state of @p bus, as its provider allocated it. */
void *ufm_can_bus_state_(ufm_can_bus_t *bus);

/** The state of @p bus if it is a handle on @p ops, else NULL. */
const void *ufm_can_bus_state_of_(const ufm_can_bus_t *bus, const ufm_can_bus_ops_t *ops);

/** Format the reason into @p err (if given) and return @p st. */
ufm_bus_status_t ufm_can_say_(char *err, size_t len, ufm_bus_status_t st, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

/** Whether @p id passes the exact-id filter @p ids / @p n_ids (n_ids = 0 passes everything). */
int ufm_can_filter_passes_(const uint32_t *ids, size_t n_ids, uint32_t id);

/* The providers that ufm_can_bus_open selects by spec prefix; @p args is the rest of the spec.
 * On success *bus is the new handle; on failure it is left NULL, with the reason in @p err. */
ufm_bus_status_t ufm_can_socketcan_open_(const char *args, const uint32_t *ids, size_t n_ids,
                                         ufm_can_bus_t **bus, char *err, size_t len);
ufm_bus_status_t ufm_can_loopback_open_(const char *args, const uint32_t *ids, size_t n_ids,
                                        ufm_can_bus_t **bus, char *err, size_t len);
ufm_bus_status_t ufm_can_wire_open_(const char *args, const uint32_t *ids, size_t n_ids,
                                    ufm_can_bus_t **bus, char *err, size_t len);
ufm_bus_status_t ufm_can_fault_open_(const char *args, const uint32_t *ids, size_t n_ids,
                                     ufm_can_bus_t **bus, char *err, size_t len);

#endif
