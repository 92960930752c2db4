/* Wire time of a classic CAN data frame (ufm/can_wire.h). */
#include "ufm/can_wire.h"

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
