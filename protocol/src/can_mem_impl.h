/* Between can_bus.c and can_mem.c only: the in-memory transport's side of the bus interface. A
 * mem handle is an ordinary ufm_can_bus_t whose calls can_bus.c forwards to these functions. */
#ifndef UFM_CAN_MEM_IMPL_H
#define UFM_CAN_MEM_IMPL_H

#include "ufm/can_bus.h"
#include "ufm/can_mem.h"

/** One handle's place on the wire (owned by the wire, not allocated per handle). */
typedef struct ufm_can_mem_port ufm_can_mem_port_t;

/** Take the port off the wire; NULL is fine. */
void ufm_can_mem_close_(ufm_can_mem_port_t *p);
const char *ufm_can_mem_name_(const ufm_can_mem_port_t *p);
ufm_bus_status_t ufm_can_mem_send_(ufm_can_mem_port_t *p, const ufm_can_frame_t *f);
ufm_bus_status_t ufm_can_mem_recv_(ufm_can_mem_port_t *p, ufm_can_frame_t *f, int64_t timeout_ns);
ufm_can_bus_stats_t ufm_can_mem_bus_stats_(const ufm_can_mem_port_t *p);

/** can_bus.c: a new bus handle that forwards every call to @p p, or NULL if out of memory. */
ufm_can_bus_t *ufm_can_bus_wrap_mem_(ufm_can_mem_port_t *p);

#endif
