/* A classic CAN bus's wire time (ISO 11898-1, base frame format, data frames): the bits one frame
 * occupies - start of frame, 11-bit identifier, RTR, IDE, r0, DLC, the data, CRC-15, with the stuff
 * bit the transmitter inserts after five equal bits from the start of frame to the end of the
 * CRC, then the CRC delimiter, the ACK slot and delimiter, seven bits of end of frame and the
 * three of intermission - and their time at a bit rate. 8 data bytes take 111 to 135 bits. */
#ifndef UFM_CAN_WIRE_H
#define UFM_CAN_WIRE_H

#include <stdint.h>

#include "ufm/can_protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Bits of the fixed part after the CRC: delimiter, ACK slot, ACK delimiter, EOF, intermission. */
#define UFM_CAN_WIRE_TAIL_BITS (1 + 1 + 1 + 7 + 3)

/** CRC-15 of CAN (x^15 + x^14 + x^10 + x^8 + x^7 + x^4 + x^3 + 1, zero start) over the @p n bits
 *  of @p bits (one bit per byte, first on the wire first). */
uint16_t ufm_can_crc15(const uint8_t *bits, int n);

/** The bits frame @p f occupies on the wire, stuff bits and intermission included (the data
 *  bytes counted are min(dlc, 8); an id above 0x7FF is taken modulo 2^11). */
int ufm_can_frame_bits(const ufm_can_frame_t *f);

/** ... of which stuff bits. */
int ufm_can_frame_stuff_bits(const ufm_can_frame_t *f);

/** The time those bits take at @p bitrate bits per second [ns], rounded up; -1 if bitrate <= 0. */
int64_t ufm_can_frame_ns(const ufm_can_frame_t *f, long bitrate);

#ifdef __cplusplus
}
#endif
#endif
