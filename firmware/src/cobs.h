/* Consistent Overhead Byte Stuffing: a frame's body without any 0x00, so 0x00 can end it. */
#ifndef PF_COBS_H
#define PF_COBS_H

#include <stddef.h>
#include <stdint.h>

/* Encodes n bytes into out (room for n + n/254 + 1 bytes); returns the encoded length.
 * No delimiter is appended. */
size_t cobs_encode(const uint8_t *in, size_t n, uint8_t *out);

/* Decodes n bytes into out (room for n bytes). Returns the decoded length, or -1 when
 * the input is not valid COBS (a zero byte, or a code byte pointing past the end). */
int cobs_decode(const uint8_t *in, size_t n, uint8_t *out);

#endif
