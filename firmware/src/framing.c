/* Counting follows pathfinder/link/codec.py exactly, so the PC's view of a line is the
 * same whichever robot side it talks to. */
#include "framing.h"

#include <string.h>

#include "cobs.h"
#include "crc16.h"

void frame_decoder_init(frame_decoder_t *d)
{
    memset(d, 0, sizeof *d);
}

void frame_decoder_reset_sequence(frame_decoder_t *d)
{
    d->have_last = false;
    d->last_body_len = 0;
}

static bool decode_segment(frame_decoder_t *d, msg_t *out, uint8_t *seq_out)
{
    frame_counters_t *c = &d->counters;
    uint8_t body[FRAME_MAX_SEGMENT];
    int n = cobs_decode(d->segment, d->segment_len, body);
    if (n < 0) {
        c->framing++;
        return false;
    }
    if (n < 4) {
        c->length++;
        return false;
    }
    size_t len = (size_t)n;
    uint16_t crc = (uint16_t)(body[len - 2] | (uint16_t)body[len - 1] << 8);
    if (crc16(body, len - 2) != crc) {
        c->crc++;
        return false;
    }
    int size = msg_payload_size(body[0]);
    if (size < 0) {
        c->unknown++;
        return false;
    }
    if ((size_t)size != len - 4) {
        c->length++;
        return false;
    }
    uint8_t seq = body[1];
    if (d->have_last && seq == d->last_seq && len == d->last_body_len
        && memcmp(body, d->last_body, len) == 0) {
        c->duplicate++;
        return false;
    }
    if (d->have_last && seq != d->last_seq)
        c->lost += (uint8_t)(seq - d->last_seq - 1u);
    d->have_last = true;
    d->last_seq = seq;
    memcpy(d->last_body, body, len);
    d->last_body_len = (uint8_t)len;
    c->rx_ok++;
    if (seq_out != NULL)
        *seq_out = seq;
    return msg_unpack(body[0], body + 2, len - 4, out);
}

bool frame_decoder_byte(frame_decoder_t *d, uint8_t byte, msg_t *out, uint8_t *seq)
{
    if (byte != 0) {
        if (d->discarding)
            return false;
        if (d->segment_len >= FRAME_MAX_SEGMENT) {
            d->segment_len = 0;
            d->discarding = true;
            d->counters.oversize++;
            return false;
        }
        d->segment[d->segment_len++] = byte;
        return false;
    }
    if (d->discarding) {
        d->discarding = false;
        return false;
    }
    if (d->segment_len == 0)
        return false; /* two delimiters in a row */
    bool ok = decode_segment(d, out, seq);
    d->segment_len = 0;
    return ok;
}

size_t frame_encode(const msg_t *m, uint8_t seq, uint8_t *wire)
{
    uint8_t body[FRAME_MAX_BODY];
    body[0] = m->type;
    body[1] = seq;
    size_t n = 2 + msg_pack(m, body + 2);
    uint16_t crc = crc16(body, n);
    body[n++] = (uint8_t)crc;
    body[n++] = (uint8_t)(crc >> 8);
    size_t w = cobs_encode(body, n, wire);
    wire[w++] = 0;
    return w;
}
