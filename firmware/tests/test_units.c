/* C unit tests of the firmware above the HAL: the vectors of docs/robot-link-v1.md, the
 * message lengths, the decoder's counters, and the robot-side rules on a fake HAL.
 * Built with AddressSanitizer and UndefinedBehaviorSanitizer; exits non-zero on failure. */
#include <stdio.h>
#include <string.h>

#include "cobs.h"
#include "crc16.h"
#include "firmware.h"
#include "framing.h"
#include "hal_fake.h"
#include "messages.h"

static int failures, checks;

#define CHECK(cond)                                                                      \
    do {                                                                                 \
        checks++;                                                                        \
        if (!(cond)) {                                                                   \
            failures++;                                                                  \
            fprintf(stderr, "%s:%d: %s: check failed: %s\n", __FILE__, __LINE__, __func__, #cond); \
        }                                                                                \
    } while (0)

static size_t hex(const char *text, uint8_t *out)
{
    size_t n = 0;
    unsigned v;
    int used;
    while (sscanf(text, " %2x%n", &v, &used) == 1) {
        out[n++] = (uint8_t)v;
        text += used;
    }
    return n;
}

/* -- framing ---------------------------------------------------------------------- */

static void test_crc_check_value(void)
{
    CHECK(crc16((const uint8_t *)"123456789", 9) == 0x29B1);
    CHECK(crc16(NULL, 0) == 0xFFFF);
}

static void check_vector(msg_t m, uint8_t seq, const char *body_hex, const char *wire_hex)
{
    uint8_t body[80], wire[80], got[FRAME_MAX_WIRE], decoded[80];
    size_t nb = hex(body_hex, body), nw = hex(wire_hex, wire);
    size_t n = frame_encode(&m, seq, got);
    CHECK(n == nw && memcmp(got, wire, nw) == 0);
    CHECK(cobs_decode(wire, nw - 1, decoded) == (int)nb && memcmp(decoded, body, nb) == 0);
    frame_decoder_t d;
    frame_decoder_init(&d);
    msg_t back;
    uint8_t back_seq = 0;
    bool ok = false;
    for (size_t i = 0; i < nw; i++)
        ok = frame_decoder_byte(&d, wire[i], &back, &back_seq) || ok;
    CHECK(ok && back_seq == seq && back.type == m.type && d.counters.rx_ok == 1);
    uint8_t p1[MAX_PAYLOAD], p2[MAX_PAYLOAD];
    size_t n1 = msg_pack(&m, p1), n2 = msg_pack(&back, p2);
    CHECK(n1 == n2 && memcmp(p1, p2, n1) == 0);
}

static void test_the_protocol_documents_example_frames(void)
{
    msg_t motors = {.type = MSG_MOTORS, .u.motors = {50, -50, 200}};
    check_vector(motors, 7, "02 07 32 ce c8 00 0e 81", "06 02 07 32 ce c8 03 0e 81 00");
    msg_t hello = {.type = MSG_HELLO, .u.hello = {1}};
    check_vector(hello, 0, "01 00 01 8d eb", "02 01 04 01 8d eb 00");
    msg_t ack = {.type = MSG_HELLO_ACK, .u.hello_ack = {1, 1, 0x12345678u, 40}};
    check_vector(ack, 0, "81 00 01 01 00 78 56 34 12 28 ed 01", "02 81 03 01 01 08 78 56 34 12 28 ed 01 00");
    msg_t sensors = {.type = MSG_SENSORS,
                     .u.sensors = {1000, 700, 120, 95, 0x04, 450, -3, 16, 1354, 1361, 1, 112}};
    check_vector(sensors, 2,
                 "82 02 e8 03 00 00 bc 02 78 00 5f 00 04 c2 01 00 00 fd ff ff ff 10 00"
                 " 4a 05 00 00 51 05 00 00 01 70 30 0a",
                 "05 82 02 e8 03 01 04 bc 02 78 02 5f 04 04 c2 01 01 06 fd ff ff ff 10 03"
                 " 4a 05 01 03 51 05 01 05 01 70 30 0a 00");
}

static void test_cobs_edge_cases(void)
{
    uint8_t in[300], out[310], back[310];
    /* The usual vectors: zeros only, and a zero inside. */
    const uint8_t zero[1] = {0}, two[2] = {0, 0}, mid[3] = {0x11, 0x00, 0x22};
    CHECK(cobs_encode(zero, 1, out) == 2 && out[0] == 1 && out[1] == 1);
    CHECK(cobs_encode(two, 2, out) == 3 && out[0] == 1 && out[1] == 1 && out[2] == 1);
    CHECK(cobs_encode(mid, 3, out) == 4 && out[0] == 2 && out[1] == 0x11 && out[2] == 2 && out[3] == 0x22);
    /* 254 non-zero bytes: code 0xFF and no implied zero. */
    for (int i = 0; i < 254; i++)
        in[i] = (uint8_t)(i % 255 + 1);
    size_t n = cobs_encode(in, 254, out);
    CHECK(n == 256 && out[0] == 0xFF && out[255] == 1);
    CHECK(cobs_decode(out, n, back) == 254 && memcmp(back, in, 254) == 0);
    /* Invalid: a code byte pointing past the end, a zero inside. */
    const uint8_t past[2] = {0x05, 0x11}, has_zero[3] = {0x03, 0x00, 0x11};
    CHECK(cobs_decode(past, 2, back) == -1);
    CHECK(cobs_decode(has_zero, 3, back) == -1);
}

static void test_every_messages_length(void)
{
    const struct { uint8_t type; int size; } table[] = {
        {MSG_HELLO, 1}, {MSG_MOTORS, 4}, {MSG_COMMAND, 2}, {MSG_HELLO_ACK, 8},
        {MSG_SENSORS, 31}, {MSG_COMMAND_ACK, 2}, {MSG_LINK_STATS, 12},
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++) {
        msg_t m;
        memset(&m, 0, sizeof m);
        m.type = table[i].type;
        uint8_t payload[MAX_PAYLOAD], wire[FRAME_MAX_WIRE];
        CHECK(msg_payload_size(table[i].type) == table[i].size);
        CHECK(msg_pack(&m, payload) == (size_t)table[i].size);
        CHECK(!msg_unpack(table[i].type, payload, (size_t)table[i].size + 1, &m));
        CHECK(frame_encode(&m, 0, wire) <= FRAME_MAX_WIRE);
    }
    CHECK(msg_payload_size(0x00) == -1 && msg_payload_size(0x04) == -1 && msg_payload_size(0xFF) == -1);
    CHECK(FRAME_MAX_WIRE >= 37); /* the longest frame: SENSORS, 35-byte body */
}

/* Feeds a frame with any type/payload and a correct CRC (what a buggy PC may send). */
static void feed_raw(frame_decoder_t *d, uint8_t type, uint8_t seq, const uint8_t *payload, size_t n,
                     unsigned *accepted)
{
    uint8_t body[80], wire[90];
    body[0] = type;
    body[1] = seq;
    memcpy(body + 2, payload, n);
    uint16_t crc = crc16(body, n + 2);
    body[n + 2] = (uint8_t)crc;
    body[n + 3] = (uint8_t)(crc >> 8);
    size_t w = cobs_encode(body, n + 4, wire);
    wire[w++] = 0;
    msg_t m;
    for (size_t i = 0; i < w; i++)
        if (frame_decoder_byte(d, wire[i], &m, NULL))
            (*accepted)++;
}

static void feed(frame_decoder_t *d, const uint8_t *bytes, size_t n, unsigned *accepted)
{
    msg_t m;
    for (size_t i = 0; i < n; i++)
        if (frame_decoder_byte(d, bytes[i], &m, NULL))
            (*accepted)++;
}

static void test_the_decoder_counts_every_kind_of_drop(void)
{
    frame_decoder_t d;
    frame_decoder_init(&d);
    unsigned ok = 0;
    const uint8_t hello[1] = {1}, motors[4] = {10, 10, 200, 0};
    feed_raw(&d, MSG_HELLO, 0, hello, 1, &ok);
    CHECK(ok == 1 && d.counters.rx_ok == 1);
    feed_raw(&d, MSG_HELLO, 0, hello, 1, &ok); /* byte-identical: a duplicate */
    CHECK(ok == 1 && d.counters.duplicate == 1 && d.counters.lost == 0);
    feed_raw(&d, MSG_MOTORS, 0, motors, 4, &ok); /* same seq, another body: accepted, no gap */
    CHECK(ok == 2 && d.counters.lost == 0);
    feed_raw(&d, MSG_HELLO, 4, hello, 1, &ok); /* 1, 2, 3 skipped */
    CHECK(ok == 3 && d.counters.lost == 3);
    feed_raw(&d, MSG_HELLO, 255, hello, 1, &ok);
    feed_raw(&d, MSG_HELLO, 0, hello, 1, &ok); /* 255 -> 0 is no gap */
    CHECK(ok == 5 && d.counters.lost == 3 + 250);
    feed_raw(&d, 0x42, 1, hello, 1, &ok);
    CHECK(d.counters.unknown == 1);
    feed_raw(&d, MSG_MOTORS, 1, motors, 3, &ok);
    CHECK(d.counters.length == 1);
    const uint8_t short_body[] = {0x03, 0x01, 0x02, 0x00}; /* decodes to 2 bytes */
    feed(&d, short_body, sizeof short_body, &ok);
    CHECK(d.counters.length == 2);
    const uint8_t bad_crc[] = {0x02, 0x01, 0x04, 0x01, 0x8d, 0xec, 0x00};
    feed(&d, bad_crc, sizeof bad_crc, &ok);
    CHECK(d.counters.crc == 1);
    const uint8_t bad_cobs[] = {0x09, 0x01, 0x02, 0x00};
    feed(&d, bad_cobs, sizeof bad_cobs, &ok);
    CHECK(d.counters.framing == 1);
    const uint8_t empty[] = {0x00, 0x00, 0x00};
    feed(&d, empty, sizeof empty, &ok);
    uint8_t noise[200];
    memset(noise, 0x55, sizeof noise);
    feed(&d, noise, sizeof noise, &ok); /* one oversize run, however long */
    CHECK(d.counters.oversize == 1 && d.segment_len <= FRAME_MAX_SEGMENT);
    feed_raw(&d, MSG_HELLO, 1, hello, 1, &ok); /* the oversize run ended at its 0x00... */
    CHECK(d.counters.oversize == 1 && d.counters.crc == 1 && ok == 5); /* ...so this tail was eaten */
    feed_raw(&d, MSG_HELLO, 2, hello, 1, &ok);
    CHECK(ok == 6);
    frame_decoder_reset_sequence(&d);
    unsigned lost = d.counters.lost;
    feed_raw(&d, MSG_HELLO, 200, hello, 1, &ok);
    CHECK(ok == 7 && d.counters.lost == lost);
}

/* -- the robot's rules, on the fake HAL -------------------------------------------- */

static firmware_t fw;
static frame_decoder_t pc; /* the PC's decoder of what the firmware sent */
static size_t pc_read;
static uint8_t pc_seq;
static msg_t out[512];
static size_t out_n;
static uint8_t rx_buf[4096];

static void boot(void)
{
    fake_reset();
    frame_decoder_init(&pc);
    pc_read = 0;
    pc_seq = 0;
    out_n = 0;
    fw_config_t c = fw_default_config();
    fw_boot(&fw, &c);
}

static void collect(void)
{
    for (; pc_read < fake.tx_len; pc_read++) {
        msg_t m;
        if (frame_decoder_byte(&pc, fake.tx[pc_read], &m, NULL) && out_n < 512)
            out[out_n++] = m;
    }
}

static void send_pc(msg_t m)
{
    size_t n = frame_encode(&m, pc_seq++, rx_buf);
    fake.rx = rx_buf;
    fake.rx_len = n;
    fake.rx_pos = 0;
    fw_poll(&fw);
    collect();
}

static void command(uint8_t id, uint8_t cmd)
{
    send_pc((msg_t){.type = MSG_COMMAND, .u.command = {id, cmd}});
}

static void run_ms(uint32_t ms)
{
    for (uint32_t i = 0; i < ms; i++) {
        fake.now_ms++;
        fw_poll(&fw);
    }
    collect();
}

static size_t count(uint8_t type)
{
    size_t n = 0;
    for (size_t i = 0; i < out_n; i++)
        n += out[i].type == type;
    return n;
}

static const msg_t *last(uint8_t type)
{
    for (size_t i = out_n; i-- > 0;)
        if (out[i].type == type)
            return &out[i];
    return NULL;
}

static void test_sensors_every_cycle_and_link_stats_once_a_second(void)
{
    boot();
    fake.sensors.ir[1] = 321;
    run_ms(2000);
    CHECK(count(MSG_SENSORS) == 50 && count(MSG_LINK_STATS) == 2);
    CHECK(out[0].type == MSG_SENSORS && out[0].u.sensors.t_ms == 40);
    CHECK(last(MSG_SENSORS)->u.sensors.t_ms == 2000 && last(MSG_SENSORS)->u.sensors.ir_front == 321);
    CHECK((last(MSG_SENSORS)->u.sensors.status & STATUS_ARMED) == 0);
    CHECK(fw.stats.cycles == 50);
}

static void test_hello_is_answered_whatever_its_version(void)
{
    boot();
    send_pc((msg_t){.type = MSG_HELLO, .u.hello = {9}});
    const msg_t *a = last(MSG_HELLO_ACK);
    CHECK(a != NULL && a->u.hello_ack.version == 1 && a->u.hello_ack.boot_id == 0x12345678u
          && a->u.hello_ack.cycle_ms == 40 && a->u.hello_ack.firmware == FW_VERSION);
}

static void test_commands_are_acknowledged_and_a_resend_applied_once(void)
{
    boot();
    command(5, CMD_RESET_ODOMETRY);
    command(5, CMD_RESET_ODOMETRY);
    CHECK(fake.odometry_resets == 1 && count(MSG_COMMAND_ACK) == 2);
    command(6, CMD_ARM);
    command(5, CMD_RESET_ODOMETRY); /* not right after any more: a new command */
    CHECK(fake.odometry_resets == 2);
    command(7, 42);
    CHECK(last(MSG_COMMAND_ACK)->u.command_ack.cmd_id == 7
          && last(MSG_COMMAND_ACK)->u.command_ack.result == RESULT_UNKNOWN);
    send_pc((msg_t){.type = MSG_HELLO, .u.hello = {1}}); /* a HELLO forgets the last command */
    command(7, 42);
    CHECK(count(MSG_COMMAND_ACK) == 6);
}

static void test_estop_latches_and_refuses_arm_until_cleared(void)
{
    boot();
    command(1, CMD_ARM);
    CHECK(fw.link.armed);
    command(2, CMD_ESTOP);
    CHECK(!fw.link.armed && fw.link.estopped);
    command(3, CMD_ARM);
    CHECK(last(MSG_COMMAND_ACK)->u.command_ack.result == RESULT_REFUSED && !fw.link.armed);
    send_pc((msg_t){.type = MSG_MOTORS, .u.motors = {50, 50, 200}});
    CHECK(fake.motor_left == 0 && fake.motor_right == 0);
    run_ms(40);
    CHECK(last(MSG_SENSORS)->u.sensors.status == STATUS_ESTOP);
    command(4, CMD_CLEAR_ESTOP);
    CHECK(!fw.link.estopped && !fw.link.armed); /* cleared, still disarmed */
    command(5, CMD_ARM);
    CHECK(fw.link.armed);
}

static void test_motors_clamped_only_while_armed_and_the_watchdog(void)
{
    boot();
    send_pc((msg_t){.type = MSG_MOTORS, .u.motors = {50, 50, 200}});
    CHECK(fake.motor_left == 0); /* disarmed */
    command(1, CMD_ARM);
    send_pc((msg_t){.type = MSG_MOTORS, .u.motors = {120, -128, 200}});
    CHECK(fake.motor_left == 100 && fake.motor_right == -100);
    run_ms(199);
    CHECK(fake.motor_left == 100 && !fw.link.watchdog_tripped);
    run_ms(1);
    CHECK(fake.motor_left == 0 && fw.link.watchdog_tripped && fw.link.armed && fw.link.watchdog_trips == 1);
    run_ms(40);
    CHECK(last(MSG_SENSORS)->u.sensors.status == (STATUS_ARMED | STATUS_WATCHDOG));
    send_pc((msg_t){.type = MSG_MOTORS, .u.motors = {30, 30, 5000}}); /* ttl capped at 1 s */
    CHECK(!fw.link.watchdog_tripped && fake.motor_left == 30);
    for (int i = 0; i < 5; i++) { /* keep the link (not the motors) alive with HELLOs */
        run_ms(240);
        send_pc((msg_t){.type = MSG_HELLO, .u.hello = {1}});
    }
    CHECK(fake.motor_left == 0 && fw.link.watchdog_tripped && fw.link.armed);
    send_pc((msg_t){.type = MSG_MOTORS, .u.motors = {10, 10, 0}}); /* ttl 0 counts as 1 ms */
    CHECK(fake.motor_left == 10);
    run_ms(1);
    CHECK(fake.motor_left == 0);
}

static void test_link_loss_disarms_after_a_silent_second(void)
{
    boot();
    command(1, CMD_ARM);
    run_ms(999);
    CHECK(fw.link.armed);
    run_ms(41); /* the rule is checked on the cycle: 1000 ms is not a cycle, 1040 is */
    CHECK(!fw.link.armed && fw.link.link_losses == 1 && fake.motor_left == 0);
    command(1, CMD_ARM); /* the last command was forgotten: applied again */
    CHECK(fw.link.armed);
}

static void test_output_is_dropped_not_blocked_and_keeps_its_seq(void)
{
    boot();
    fake.tx_room = 0;
    run_ms(200);
    CHECK(fw.stats.tx_dropped == 5 && fw.stats.cycles == 5 && fake.tx_len == 0);
    fake.tx_room = FAKE_TX_CAP;
    run_ms(40);
    CHECK(count(MSG_SENSORS) == 1 && fw.tx_seq == 6);
}

static void test_a_stall_skips_cycles_instead_of_bursting(void)
{
    boot();
    fake.now_ms = 1000; /* the loop stalled for a second */
    fw_poll(&fw);
    collect();
    CHECK(count(MSG_SENSORS) == 1 && fw.stats.overruns == 1);
    run_ms(40);
    CHECK(count(MSG_SENSORS) == 2 && last(MSG_SENSORS)->u.sensors.t_ms == 1040);
}

int main(void)
{
    test_crc_check_value();
    test_the_protocol_documents_example_frames();
    test_cobs_edge_cases();
    test_every_messages_length();
    test_the_decoder_counts_every_kind_of_drop();
    test_sensors_every_cycle_and_link_stats_once_a_second();
    test_hello_is_answered_whatever_its_version();
    test_commands_are_acknowledged_and_a_resend_applied_once();
    test_estop_latches_and_refuses_arm_until_cleared();
    test_motors_clamped_only_while_armed_and_the_watchdog();
    test_link_loss_disarms_after_a_silent_second();
    test_output_is_dropped_not_blocked_and_keeps_its_seq();
    test_a_stall_skips_cycles_instead_of_bursting();
    printf("unit tests: %d checks, %d failed\n", checks, failures);
    return failures ? 1 : 0;
}
