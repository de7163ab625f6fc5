/* Frames on the wire: COBS(type . seq . payload . crc16 LE) . 0x00, and the streaming
 * decoder that turns received bytes into messages, counting every byte it drops. */
#ifndef PF_FRAMING_H
#define PF_FRAMING_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "messages.h"

#define FRAME_MAX_SEGMENT 64u /* longest encoded segment accepted; never buffer more */
#define FRAME_MAX_BODY (2u + MAX_PAYLOAD + 2u)
#define FRAME_MAX_WIRE (FRAME_MAX_BODY + FRAME_MAX_BODY / 254u + 2u) /* COBS + delimiter */

/* The decoder's counters, as named in docs/robot-link-v1.md ("Receiving"). They count
 * without bound here; LINK_STATS sends the low 16 bits. */
typedef struct {
    uint32_t rx_ok, oversize, framing, crc, length, unknown, lost, duplicate;
} frame_counters_t;

typedef struct {
    uint8_t segment[FRAME_MAX_SEGMENT];
    uint8_t segment_len;
    bool discarding;          /* inside an oversize run: drop until the next 0x00 */
    bool have_last;           /* a frame was accepted since boot / reset_sequence */
    uint8_t last_seq;
    uint8_t last_body[FRAME_MAX_SEGMENT];
    uint8_t last_body_len;
    frame_counters_t counters;
} frame_decoder_t;

void frame_decoder_init(frame_decoder_t *d);

/* Forgets the last seq: the next frame starts a new session and counts no gap. */
void frame_decoder_reset_sequence(frame_decoder_t *d);

/* Feeds one received byte. Returns true when it completed a valid frame, stored in *out
 * (with its seq in *seq when seq is not NULL). */
bool frame_decoder_byte(frame_decoder_t *d, uint8_t byte, msg_t *out, uint8_t *seq);

/* Encodes m with this seq into wire (FRAME_MAX_WIRE bytes of room), delimiter
 * included; returns the number of bytes to send. */
size_t frame_encode(const msg_t *m, uint8_t seq, uint8_t *wire);

#endif
