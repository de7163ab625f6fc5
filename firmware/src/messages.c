/* Byte by byte rather than memcpy of structs: the PIC32 and the host agree on
 * endianness, but struct padding and alignment are not the wire's business. */
#include "messages.h"

static uint8_t *put8(uint8_t *p, uint32_t v) { *p++ = (uint8_t)v; return p; }
static uint8_t *put16(uint8_t *p, uint32_t v) { p = put8(p, v); return put8(p, v >> 8); }
static uint8_t *put32(uint8_t *p, uint32_t v) { p = put16(p, v); return put16(p, v >> 16); }
static uint16_t get16(const uint8_t *p) { return (uint16_t)(p[0] | (uint16_t)p[1] << 8); }
static uint32_t get32(const uint8_t *p) { return (uint32_t)get16(p) | (uint32_t)get16(p + 2) << 16; }
static int8_t as_i8(uint8_t v) { return (int8_t)(v < 0x80 ? (int)v : (int)v - 0x100); }
static uint16_t lo16(int32_t v) { return (uint16_t)((uint32_t)v & 0xFFFFu); }

int msg_payload_size(uint8_t type)
{
    switch (type) {
    case MSG_HELLO: return 1;
    case MSG_MOTORS: return 4;
    case MSG_COMMAND: return 2;
    case MSG_HELLO_ACK: return 8;
    case MSG_SENSORS: return (int)SENSORS_PAYLOAD;
    case MSG_COMMAND_ACK: return 2;
    case MSG_LINK_STATS: return 12;
    default: return -1;
    }
}

size_t msg_pack(const msg_t *m, uint8_t *out)
{
    uint8_t *p = out;
    switch (m->type) {
    case MSG_HELLO:
        p = put8(p, m->u.hello.version);
        break;
    case MSG_MOTORS:
        p = put8(p, (uint8_t)m->u.motors.left);
        p = put8(p, (uint8_t)m->u.motors.right);
        p = put16(p, m->u.motors.ttl_ms);
        break;
    case MSG_COMMAND:
        p = put8(p, m->u.command.cmd_id);
        p = put8(p, m->u.command.command);
        break;
    case MSG_HELLO_ACK:
        p = put8(p, m->u.hello_ack.version);
        p = put16(p, m->u.hello_ack.firmware);
        p = put32(p, m->u.hello_ack.boot_id);
        p = put8(p, m->u.hello_ack.cycle_ms);
        break;
    case MSG_SENSORS: {
        const msg_sensors_t *s = &m->u.sensors;
        p = put32(p, s->t_ms);
        p = put16(p, s->ir_left);
        p = put16(p, s->ir_front);
        p = put16(p, s->ir_right);
        p = put8(p, s->ground);
        p = put32(p, (uint32_t)s->x_mm);
        p = put32(p, (uint32_t)s->y_mm);
        p = put16(p, lo16(s->theta_mrad));
        p = put32(p, (uint32_t)s->ticks_left);
        p = put32(p, (uint32_t)s->ticks_right);
        p = put8(p, s->status);
        p = put8(p, s->battery_dv);
        break;
    }
    case MSG_COMMAND_ACK:
        p = put8(p, m->u.command_ack.cmd_id);
        p = put8(p, m->u.command_ack.result);
        break;
    case MSG_LINK_STATS: {
        const msg_link_stats_t *l = &m->u.link_stats;
        p = put16(p, l->rx_ok);
        p = put16(p, l->crc);
        p = put16(p, l->framing);
        p = put16(p, l->length);
        p = put16(p, l->lost);
        p = put16(p, l->watchdog_trips);
        break;
    }
    default:
        break;
    }
    return (size_t)(p - out);
}

bool msg_unpack(uint8_t type, const uint8_t *p, size_t n, msg_t *m)
{
    int size = msg_payload_size(type);
    if (size < 0 || (size_t)size != n)
        return false;
    m->type = type;
    switch (type) {
    case MSG_HELLO:
        m->u.hello.version = p[0];
        break;
    case MSG_MOTORS:
        m->u.motors.left = as_i8(p[0]);
        m->u.motors.right = as_i8(p[1]);
        m->u.motors.ttl_ms = get16(p + 2);
        break;
    case MSG_COMMAND:
        m->u.command.cmd_id = p[0];
        m->u.command.command = p[1];
        break;
    case MSG_HELLO_ACK:
        m->u.hello_ack.version = p[0];
        m->u.hello_ack.firmware = get16(p + 1);
        m->u.hello_ack.boot_id = get32(p + 3);
        m->u.hello_ack.cycle_ms = p[7];
        break;
    case MSG_SENSORS: {
        msg_sensors_t *s = &m->u.sensors;
        s->t_ms = get32(p);
        s->ir_left = get16(p + 4);
        s->ir_front = get16(p + 6);
        s->ir_right = get16(p + 8);
        s->ground = p[10];
        s->x_mm = (int32_t)get32(p + 11);
        s->y_mm = (int32_t)get32(p + 15);
        s->theta_mrad = (int16_t)get16(p + 19);
        s->ticks_left = (int32_t)get32(p + 21);
        s->ticks_right = (int32_t)get32(p + 25);
        s->status = p[29];
        s->battery_dv = p[30];
        break;
    }
    case MSG_COMMAND_ACK:
        m->u.command_ack.cmd_id = p[0];
        m->u.command_ack.result = p[1];
        break;
    case MSG_LINK_STATS: {
        msg_link_stats_t *l = &m->u.link_stats;
        l->rx_ok = get16(p);
        l->crc = get16(p + 2);
        l->framing = get16(p + 4);
        l->length = get16(p + 6);
        l->lost = get16(p + 8);
        l->watchdog_trips = get16(p + 10);
        break;
    }
    default:
        return false;
    }
    return true;
}
