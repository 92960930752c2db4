/* A bounded single-producer single-consumer ring of fixed-size records, lock-free (C11 atomics),
 * over a buffer the caller allocates at set-up: the real-time loop pushes telemetry without
 * blocking or allocating, a non-real-time thread pops and publishes. When the ring is full the
 * push fails and is counted: the producer never waits for the consumer. */
#ifndef UFM_RING_H
#define UFM_RING_H

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    unsigned char *buf;
    size_t slot_size;   /**< bytes per record */
    size_t n_slots;     /**< a power of two */
    _Atomic size_t head;     /**< next slot to write (producer) */
    _Atomic size_t tail;     /**< next slot to read (consumer) */
    _Atomic uint64_t dropped; /**< pushes refused because the ring was full */
} ufm_ring_t;

/** Bytes of buffer a ring of @p n_slots records of @p slot_size needs. */
size_t ufm_ring_buffer_size(size_t slot_size, size_t n_slots);

/** Set up over @p buf; @p n_slots must be a power of two >= 2. Returns 0, or -1 if not. */
int ufm_ring_init(ufm_ring_t *r, void *buf, size_t slot_size, size_t n_slots);

/** Producer: copy @p len <= slot_size bytes in. Returns 1, or 0 if full (counted in dropped). */
int ufm_ring_push(ufm_ring_t *r, const void *rec, size_t len);

/** Producer: 1 if a push now would be refused. */
int ufm_ring_full(const ufm_ring_t *r);

/** Consumer: copy the oldest record out into @p out (slot_size bytes). Returns 1, or 0 if empty. */
int ufm_ring_pop(ufm_ring_t *r, void *out);

/** Pushes refused so far. */
uint64_t ufm_ring_dropped(const ufm_ring_t *r);

/** Records in the ring now (from either side: a snapshot). */
size_t ufm_ring_count(const ufm_ring_t *r);

#ifdef __cplusplus
}
#endif
#endif
