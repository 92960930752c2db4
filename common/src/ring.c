#include "ufm/ring.h"

#include <string.h>

size_t ufm_ring_buffer_size(size_t slot_size, size_t n_slots) { return slot_size * n_slots; }

int ufm_ring_init(ufm_ring_t *r, void *buf, size_t slot_size, size_t n_slots)
{
    if (!r || !buf || slot_size == 0 || n_slots < 2 || (n_slots & (n_slots - 1)) != 0)
        return -1;
    r->buf = buf;
    r->slot_size = slot_size;
    r->n_slots = n_slots;
    atomic_init(&r->head, 0);
    atomic_init(&r->tail, 0);
    atomic_init(&r->dropped, 0);
    return 0;
}

int ufm_ring_push(ufm_ring_t *r, const void *rec, size_t len)
{
    size_t head = atomic_load_explicit(&r->head, memory_order_relaxed);
    size_t tail = atomic_load_explicit(&r->tail, memory_order_acquire);
    if (head - tail >= r->n_slots || len > r->slot_size) {
        atomic_fetch_add_explicit(&r->dropped, 1, memory_order_relaxed);
        return 0;
    }
    memcpy(r->buf + (head & (r->n_slots - 1)) * r->slot_size, rec, len);
    /* Release: the consumer that sees the new head also sees the record's bytes. */
    atomic_store_explicit(&r->head, head + 1, memory_order_release);
    return 1;
}

int ufm_ring_full(const ufm_ring_t *r)
{
    ufm_ring_t *m = (ufm_ring_t *)r;
    return atomic_load_explicit(&m->head, memory_order_relaxed) -
               atomic_load_explicit(&m->tail, memory_order_acquire) >= r->n_slots;
}

int ufm_ring_pop(ufm_ring_t *r, void *out)
{
    size_t tail = atomic_load_explicit(&r->tail, memory_order_relaxed);
    size_t head = atomic_load_explicit(&r->head, memory_order_acquire);
    if (tail == head)
        return 0;
    memcpy(out, r->buf + (tail & (r->n_slots - 1)) * r->slot_size, r->slot_size);
    atomic_store_explicit(&r->tail, tail + 1, memory_order_release);
    return 1;
}

uint64_t ufm_ring_dropped(const ufm_ring_t *r)
{
    return atomic_load_explicit(&((ufm_ring_t *)r)->dropped, memory_order_relaxed);
}

size_t ufm_ring_count(const ufm_ring_t *r)
{
    ufm_ring_t *m = (ufm_ring_t *)r;
    const size_t tail = atomic_load_explicit(&m->tail, memory_order_acquire);
    return atomic_load_explicit(&m->head, memory_order_acquire) - tail;
}
