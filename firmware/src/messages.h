/* The seven messages of link protocol v1 and their fixed little-endian payloads. */
#ifndef PF_MESSAGES_H
#define PF_MESSAGES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define PROTOCOL_VERSION 1u

enum msg_type {
    MSG_HELLO = 0x01,
    MSG_MOTORS = 0x02,
    MSG_COMMAND = 0x03,
    MSG_HELLO_ACK = 0x81,
    MSG_SENSORS = 0x82,
    MSG_COMMAND_ACK = 0x83,
    MSG_LINK_STATS = 0x84,
};

enum command { CMD_ARM = 1, CMD_DISARM = 2, CMD_ESTOP = 3, CMD_CLEAR_ESTOP = 4, CMD_RESET_ODOMETRY = 5 };
enum command_result { RESULT_DONE = 0, RESULT_REFUSED = 1, RESULT_UNKNOWN = 2 };

enum status_bit {
    STATUS_ARMED = 1u << 0,
    STATUS_ESTOP = 1u << 1,
    STATUS_WATCHDOG = 1u << 2,
    STATUS_START_BUTTON = 1u << 3,
    STATUS_STOP_BUTTON = 1u << 4,
};

#define SENSORS_PAYLOAD 31u
#define MAX_PAYLOAD SENSORS_PAYLOAD

typedef struct { uint8_t version; } msg_hello_t;
typedef struct { int8_t left, right; uint16_t ttl_ms; } msg_motors_t;
typedef struct { uint8_t cmd_id, command; } msg_command_t;
typedef struct { uint8_t version; uint16_t firmware; uint32_t boot_id; uint8_t cycle_ms; } msg_hello_ack_t;
typedef struct {
    uint32_t t_ms;
    uint16_t ir_left, ir_front, ir_right;
    uint8_t ground;
    int32_t x_mm, y_mm;
    int16_t theta_mrad;
    int32_t ticks_left, ticks_right;
    uint8_t status, battery_dv;
} msg_sensors_t;
typedef struct { uint8_t cmd_id, result; } msg_command_ack_t;
typedef struct { uint16_t rx_ok, crc, framing, length, lost, watchdog_trips; } msg_link_stats_t;

typedef struct {
    uint8_t type;
    union {
        msg_hello_t hello;
        msg_motors_t motors;
        msg_command_t command;
        msg_hello_ack_t hello_ack;
        msg_sensors_t sensors;
        msg_command_ack_t command_ack;
        msg_link_stats_t link_stats;
    } u;
} msg_t;

/* Payload bytes of a type, or -1 for a type the protocol does not define. */
int msg_payload_size(uint8_t type);

/* Writes m's payload to out (MAX_PAYLOAD bytes of room); returns its length. */
size_t msg_pack(const msg_t *m, uint8_t *out);

/* Reads a payload of a known type and the right length into m; false otherwise. */
bool msg_unpack(uint8_t type, const uint8_t *payload, size_t n, msg_t *m);

#endif
