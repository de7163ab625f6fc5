/* A scripted HAL for the C tests: time is set by the test, output is captured. */
#ifndef PF_HAL_FAKE_H
#define PF_HAL_FAKE_H

#include <stddef.h>
#include <stdint.h>

#include "hal.h"

#define FAKE_TX_CAP 8192u

typedef struct {
    uint32_t now_ms;
    uint32_t random;
    hal_sensors_t sensors;
    int8_t motor_left, motor_right;
    unsigned odometry_resets;
    const uint8_t *rx;      /* bytes the next hal_serial_read calls hand out */
    size_t rx_len, rx_pos;
    uint8_t tx[FAKE_TX_CAP];
    size_t tx_len;
    size_t tx_room;         /* hal_serial_write refuses frames beyond this many bytes */
} hal_fake_t;

extern hal_fake_t fake;

void fake_reset(void);

#endif
