/* The hardware the firmware needs, and nothing more. Two implementations: hal_mr32.c
 * (the robot, over the course's mr32 library) and hal_host.c (this machine: a pty and
 * stand-in hardware, or Pathfinder's simulated world over a socket). Everything above
 * this interface is the same code on both. */
#ifndef PF_HAL_H
#define PF_HAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* One sample of every sensor, taken once per cycle. */
typedef struct {
    uint16_t ir[3];            /* raw ADC 0..1023: left, front, right */
    uint8_t ground;            /* bits 0..4: line sensors left to right, 1 = black */
    int32_t ticks_left, ticks_right; /* encoder ticks since boot */
    int32_t x_mm, y_mm;        /* the board's odometry, robot frame at boot / last reset */
    int16_t theta_mrad;        /* counter-clockwise, -3142..3142 */
    bool start_button, stop_button;
    uint8_t battery_dv;        /* decivolts */
} hal_sensors_t;

/* Milliseconds since power-up; wraps after 49 days (the firmware uses differences). */
uint32_t hal_millis(void);

/* A number that differs at every boot (HELLO_ACK.boot_id); never 0. */
uint32_t hal_random32(void);

/* Reads every sensor once (an ADC sweep, the line sensors, encoders, odometry). */
void hal_read_sensors(hal_sensors_t *out);

/* Wheel speeds -100..100 (already clamped), applied until the next call. */
void hal_set_motors(int8_t left, int8_t right);

/* Zeroes x, y and theta of the odometry; the encoder tick counters keep counting. */
void hal_reset_odometry(void);

/* Up to cap received bytes, without waiting; returns how many (0: none pending). */
size_t hal_serial_read(uint8_t *buf, size_t cap);

/* Queues all n bytes for sending without waiting, or none of them and returns false
 * (nobody reads the port, or the line is slower than the output): output is dropped
 * rather than the cycle blocked. */
bool hal_serial_write(const uint8_t *buf, size_t n);

#endif
