/* CRC-16/CCITT-FALSE, the checksum of every link v1 frame (docs/robot-link-v1.md). */
#ifndef PF_CRC16_H
#define PF_CRC16_H

#include <stddef.h>
#include <stdint.h>

/* Polynomial 0x1021, initial 0xFFFF, no reflection, no final XOR: "123456789" -> 0x29B1. */
uint16_t crc16(const uint8_t *data, size_t n);

#endif
