/* Pathfinder's simulated world as the host build's hardware, over a stream socket
 * (pathfinder/link/firmware_bridge.py holds the other end).
 *
 * The world owns time: it sends STEP records with its clock, one per physics step,
 * and the firmware runs one poll at that instant, then reports its motors and state.
 * Between steps, bytes from the pty are handled at the last step's time. Sensors are
 * read only when the firmware reads them (a READ request answered by VALUES), so the
 * simulator's noise is drawn exactly as often as with the Python robot side.
 *
 * Records: type (1 byte) . length (1 byte) . payload, integers little-endian.
 *   world -> firmware: 'B' boot (t_ms u32, random u32), 'S' step (ack u32, t_ms u32),
 *     'V' values (27 bytes, see read_values), 'P' plug (baud u32, device path or
 *     nothing for a new pty), 'U' unplug, 'W' write these bytes on the line as they are
 *     (a test's way to put half a frame on the wire).
 *   firmware -> world: 'O' report (see world_report), 'R' read sensors, 'Z' zero the
 *     odometry, 'T' a frame sent on the line (its bytes), 'P' plugged (ok u8, path or
 *     error text). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "host.h"

#define RECORD_MAX 257u

static int fd = -1;
static uint8_t rbuf[4 * RECORD_MAX];
static size_t rlen;
static uint32_t now_ms, random_value;
static uint8_t last_report[80];
static size_t last_report_len;

void world_init(int world_fd)
{
    fd = world_fd;
}

uint32_t world_millis(void)
{
    return now_ms;
}

uint32_t world_random(void)
{
    return random_value;
}

static void die(const char *what)
{
    fprintf(stderr, "pathfinder-fw-host: world channel: %s\n", what);
    exit(3);
}

static void send_record(uint8_t type, const uint8_t *payload, size_t n)
{
    uint8_t buf[RECORD_MAX + 1];
    if (n > 255)
        die("record too long");
    buf[0] = type;
    buf[1] = (uint8_t)n;
    if (n)
        memcpy(buf + 2, payload, n);
    size_t off = 0, total = n + 2;
    while (off < total) {
        ssize_t w = write(fd, buf + off, total - off);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            if (errno == EPIPE || errno == ECONNRESET)
                exit(0); /* the world went away: so does its robot */
            die(strerror(errno));
        }
        off += (size_t)w;
    }
}

/* Reads more bytes (blocking); false on EOF. */
static bool fill(void)
{
    if (rlen == sizeof rbuf)
        die("receive buffer full");
    for (;;) {
        ssize_t n = read(fd, rbuf + rlen, sizeof rbuf - rlen);
        if (n > 0) {
            rlen += (size_t)n;
            return true;
        }
        if (n == 0)
            return false;
        if (errno != EINTR)
            die(strerror(errno));
    }
}

/* A complete record at the front of the buffer: its type and payload (NULL if none yet). */
static const uint8_t *peek(uint8_t *type, size_t *n)
{
    if (rlen < 2 || rlen < 2u + rbuf[1])
        return NULL;
    *type = rbuf[0];
    *n = rbuf[1];
    return rbuf + 2;
}

static void consume(void)
{
    size_t used = 2u + rbuf[1];
    memmove(rbuf, rbuf + used, rlen - used);
    rlen -= used;
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static uint8_t *put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        *p++ = (uint8_t)(v >> (8 * i));
    return p;
}

void world_read(hal_sensors_t *out)
{
    send_record('R', NULL, 0);
    uint8_t type;
    size_t n;
    const uint8_t *p;
    while ((p = peek(&type, &n)) == NULL)
        if (!fill())
            die("closed while the firmware read its sensors");
    if (type != 'V' || n != 27)
        die("expected VALUES after READ");
    memset(out, 0, sizeof *out);
    for (int i = 0; i < 3; i++)
        out->ir[i] = (uint16_t)(p[2 * i] | p[2 * i + 1] << 8);
    out->ground = p[6];
    out->x_mm = (int32_t)get32(p + 7);
    out->y_mm = (int32_t)get32(p + 11);
    out->theta_mrad = (int16_t)(p[15] | p[16] << 8);
    out->ticks_left = (int32_t)get32(p + 17);
    out->ticks_right = (int32_t)get32(p + 21);
    out->start_button = (p[25] & 1u) != 0;
    out->stop_button = (p[25] & 2u) != 0;
    out->battery_dv = p[26];
    consume();
}

void world_motors(int8_t left, int8_t right)
{
    (void)left; /* reported with the firmware's state after each poll */
    (void)right;
}

void world_reset_odometry(void)
{
    send_record('Z', NULL, 0);
}

void world_tap(const uint8_t *frame, size_t n)
{
    send_record('T', frame, n);
}

void world_report(const firmware_t *fw, uint32_t ack)
{
    uint8_t buf[80], *p = buf + 4;
    const link_state_t *l = &fw->link;
    const frame_counters_t *c = &fw->rx.counters;
    *p++ = (uint8_t)l->motor_left;
    *p++ = (uint8_t)l->motor_right;
    *p++ = link_status_bits(l);
    for (int i = 0; i < LINK_RX_KINDS; i++)
        p = put32(p, l->received[i]);
    p = put32(p, l->link_losses);
    p = put32(p, l->watchdog_trips);
    const uint32_t counters[] = {c->rx_ok, c->oversize, c->framing, c->crc,
                                 c->length, c->unknown, c->lost, c->duplicate};
    for (size_t i = 0; i < sizeof counters / sizeof counters[0]; i++)
        p = put32(p, counters[i]);
    p = put32(p, fw->stats.tx_dropped);
    size_t n = (size_t)(p - buf);
    if (ack == 0 && n == last_report_len && memcmp(buf + 4, last_report + 4, n - 4) == 0)
        return; /* nothing new to tell */
    put32(buf, ack);
    memcpy(last_report, buf, n);
    last_report_len = n;
    send_record('O', buf, n);
}

static void plug(const uint8_t *p, size_t n)
{
    uint8_t reply[200];
    char path[160];
    int rc;
    if (n < 4)
        die("short PLUG");
    long baud = (long)get32(p);
    if (n > 4) {
        size_t len = n - 4 < sizeof path - 1 ? n - 4 : sizeof path - 1;
        memcpy(path, p + 4, len);
        path[len] = '\0';
        rc = serial_open_device(path, baud);
    } else {
        rc = serial_open_pty(path, sizeof path);
    }
    const char *text = rc == 0 ? path : strerror(errno);
    size_t len = strlen(text) < sizeof reply - 1 ? strlen(text) : sizeof reply - 1;
    reply[0] = rc == 0;
    memcpy(reply + 1, text, len);
    send_record('P', reply, len + 1);
    if (rc == 0)
        serial_delimiter();
}

bool world_service(firmware_t *fw, const fw_config_t *config)
{
    if (!fill())
        return false;
    uint8_t type;
    size_t n;
    const uint8_t *p;
    while ((p = peek(&type, &n)) != NULL) {
        switch (type) {
        case 'B':
            if (n != 8)
                die("bad BOOT");
            now_ms = get32(p);
            random_value = get32(p + 4);
            consume();
            fw_boot(fw, config);
            serial_delimiter(); /* a rebooted sender starts its stream with a delimiter */
            world_report(fw, 0);
            break;
        case 'S': {
            if (n != 8)
                die("bad STEP");
            uint32_t ack = get32(p);
            now_ms = get32(p + 4);
            consume();
            fw_poll(fw);
            world_report(fw, ack);
            break;
        }
        case 'P':
            plug(p, n);
            consume();
            break;
        case 'W':
            (void)serial_write_raw(p, n);
            consume();
            break;
        case 'U':
            consume();
            serial_close();
            break;
        default:
            die("unknown record");
        }
    }
    return true;
}
