/* Between can_bus.c and can_fault.c only: the fault: transport's side of the bus interface. A
 * fault: handle is an ordinary ufm_can_bus_t whose calls can_bus.c forwards to these functions. */
#ifndef UFM_CAN_FAULT_IMPL_H
#define UFM_CAN_FAULT_IMPL_H

#include "ufm/can_bus.h"
#include "ufm/can_fault.h"
#include "ufm/clock.h"

typedef struct ufm_can_fault ufm_can_fault_t;

/** Parse "<params>:<inner spec>" (the part after "fault:"), open the inner transport. */
ufm_bus_status_t ufm_can_fault_open_(const char *args, const uint32_t *ids, size_t n_ids,
                                     ufm_can_fault_t **out, char *err, size_t err_len);
/** Around the open handle @p inner (owned from now on), on @p clock: no timer, no descriptor. */
ufm_bus_status_t ufm_can_fault_wrap_(const char *params, ufm_can_bus_t *inner, ufm_clock_t *clock,
                                     ufm_can_fault_t **out, char *err, size_t err_len);
void ufm_can_fault_close_(ufm_can_fault_t *fl);
int ufm_can_fault_fd_(const ufm_can_fault_t *fl);
const char *ufm_can_fault_name_(const ufm_can_fault_t *fl);
ufm_bus_status_t ufm_can_fault_send_(ufm_can_fault_t *fl, const ufm_can_frame_t *f);
ufm_bus_status_t ufm_can_fault_recv_(ufm_can_fault_t *fl, ufm_can_frame_t *f, int64_t timeout_ns);
ufm_can_bus_stats_t ufm_can_fault_bus_stats_(const ufm_can_fault_t *fl);

/** The fault state behind @p bus, or NULL if it is another transport (can_bus.c). */
const ufm_can_fault_t *ufm_can_bus_fault_(const ufm_can_bus_t *bus);

#endif
