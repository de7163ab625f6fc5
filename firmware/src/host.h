/* Internals of the host build (hal_host.c and its two kinds of hardware). */
#ifndef PF_HOST_H
#define PF_HOST_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware.h"
#include "hal.h"

/* The stand-in hardware: wheels turn as commanded, IR and ground fixed or scripted. */
typedef struct {
    uint16_t ir[3];
    uint8_t ground;
    uint8_t battery_dv;
    const char *script; /* file of "t_ms ir_left ir_front ir_right ground" lines, or NULL */
} standin_options_t;

int standin_init(const standin_options_t *options); /* 0, or -1 with a message on stderr */
uint32_t standin_millis(void);
void standin_update(void); /* wheels and odometry up to now */
void standin_read(hal_sensors_t *out);
void standin_motors(int8_t left, int8_t right);
void standin_reset_odometry(void);

/* Pathfinder's simulated world as hardware, over a socket (see host_world.c). */
void world_init(int fd);
uint32_t world_millis(void);
uint32_t world_random(void);
void world_read(hal_sensors_t *out);
void world_motors(int8_t left, int8_t right);
void world_reset_odometry(void);
void world_tap(const uint8_t *frame, size_t n);
/* Handles what the world sent; false when the world has gone (EOF). */
bool world_service(firmware_t *fw, const fw_config_t *config);
/* Reports the firmware's state to the world if it changed since the last report. */
void world_report(const firmware_t *fw, uint32_t ack);

/* The serial side (a pty or a device), shared by both kinds of hardware. */
int serial_open_pty(char *path, size_t cap); /* 0, or -1 */
int serial_open_device(const char *path, long baud);
void serial_close(void);
int serial_fd(void);
bool serial_tx_pending(void);
void serial_flush(void);
void serial_set_tx_limit(size_t bytes);
bool serial_write_raw(const uint8_t *buf, size_t n); /* bytes that are no frame of ours */
void serial_delimiter(void); /* one 0x00, as whoever opens a line writes first */
extern void (*serial_tap)(const uint8_t *frame, size_t n); /* sees every frame sent */

#endif
