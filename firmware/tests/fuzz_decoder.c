/* Fuzzes the receive path (decoder, link rules, cycle) under AddressSanitizer and
 * UndefinedBehaviorSanitizer.
 *
 * Built with gcc it is a structured random fuzzer: each iteration builds a hostile byte
 * stream from valid frames, bit flips, truncations, oversize runs and plain noise, feeds
 * it in random-sized chunks to a booted firmware on the fake HAL while time passes, and
 * checks the invariants (buffers bounded, counters consistent, every accepted frame a
 * known type with its exact length). `--iterations N --seed S`; files given as arguments
 * are replayed instead. Built with clang -fsanitize=fuzzer, LLVMFuzzerTestOneInput is
 * the libFuzzer entry point (the main below is then left out). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cobs.h"
#include "crc16.h"
#include "firmware.h"
#include "framing.h"
#include "hal_fake.h"

static uint64_t rng_state = 1;

static uint32_t rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (uint32_t)(rng_state >> 16);
}

static uint32_t below(uint32_t n)
{
    return n ? rnd() % n : 0;
}

static void fail(const char *what)
{
    fprintf(stderr, "fuzz-decoder: invariant broken: %s (seed state %llu)\n", what,
            (unsigned long long)rng_state);
    abort();
}

static firmware_t fw;
static frame_decoder_t pc;

static uint32_t counted(const frame_counters_t *c)
{
    return c->rx_ok + c->oversize + c->framing + c->crc + c->length + c->unknown + c->duplicate;
}

/* Runs one input through a freshly booted firmware; the stream is cut into chunks whose
 * sizes and the time steps between them come from the input's own bytes. */
static void run_input(const uint8_t *data, size_t n)
{
    fake_reset();
    fake.tx_room = FAKE_TX_CAP;
    fw_config_t config = fw_default_config();
    fw_boot(&fw, &config);
    frame_decoder_init(&pc);
    size_t pos = 0;
    uint32_t segments_before = 0;
    while (pos < n) {
        size_t chunk = 1 + (data[pos] % 97u);
        if (chunk > n - pos)
            chunk = n - pos;
        fake.rx = data + pos;
        fake.rx_len = chunk;
        fake.rx_pos = 0;
        while (fake.rx_pos < fake.rx_len)
            fw_poll(&fw);
        fake.now_ms += data[pos] & 0x0Fu; /* time passes: cycles, watchdog, link loss */
        fw_poll(&fw);
        pos += chunk;
        const frame_counters_t *c = &fw.rx.counters;
        if (fw.rx.segment_len > FRAME_MAX_SEGMENT)
            fail("segment buffer over its bound");
        if (counted(c) < segments_before)
            fail("a counter went backwards");
        segments_before = counted(c);
        if (fw.link.motor_left > 100 || fw.link.motor_left < -100 || fw.link.motor_right > 100
            || fw.link.motor_right < -100)
            fail("motors beyond +-100");
        if ((fw.link.motor_left || fw.link.motor_right) && (!fw.link.armed || fw.link.estopped))
            fail("motors turning while disarmed or e-stopped");
        if (fake.tx_len > FAKE_TX_CAP - 2 * FRAME_MAX_WIRE)
            fake.tx_len = 0; /* the PC read it all */
    }
    /* Everything the firmware sent must decode cleanly on the PC's side. */
    for (size_t i = 0; i < fake.tx_len; i++) {
        msg_t m;
        (void)frame_decoder_byte(&pc, fake.tx[i], &m, NULL);
    }
    if (pc.counters.crc || pc.counters.framing || pc.counters.length || pc.counters.unknown)
        fail("the firmware sent a frame its own decoder rejects");
}

static size_t append_frame(uint8_t *out, size_t room)
{
    static const uint8_t types[] = {MSG_HELLO, MSG_MOTORS, MSG_COMMAND, MSG_HELLO_ACK, MSG_SENSORS,
                                    MSG_COMMAND_ACK, MSG_LINK_STATS, 0x00, 0x7F, 0xFF};
    uint8_t body[80], wire[90];
    uint8_t type = types[below(sizeof types)];
    int size = msg_payload_size(type);
    size_t len = size >= 0 ? (size_t)size : below(40);
    if (below(8) == 0)
        len = below(60); /* a wrong length */
    body[0] = type;
    body[1] = (uint8_t)rnd();
    for (size_t i = 0; i < len; i++)
        body[2 + i] = below(4) == 0 ? 0 : (uint8_t)rnd();
    uint16_t crc = crc16(body, len + 2);
    body[len + 2] = (uint8_t)crc;
    body[len + 3] = (uint8_t)(crc >> 8);
    size_t w = cobs_encode(body, len + 4, wire);
    wire[w++] = 0;
    switch (below(6)) {
    case 0: wire[below((uint32_t)w)] ^= (uint8_t)(1u << below(8)); break; /* a bit flip */
    case 1: w = below((uint32_t)w); break;                                /* a partial frame */
    default: break;
    }
    if (w > room)
        w = room;
    memcpy(out, wire, w);
    return w;
}

static size_t make_input(uint8_t *buf, size_t cap)
{
    size_t n = 0;
    while (n < cap) {
        size_t room = cap - n;
        switch (below(8)) {
        case 0: { /* noise */
            size_t k = below(80);
            for (size_t i = 0; i < k && n < cap; i++)
                buf[n++] = (uint8_t)rnd();
            break;
        }
        case 1: { /* an oversize run, no delimiter for a while */
            size_t k = 60 + below(200);
            for (size_t i = 0; i < k && n < cap; i++)
                buf[n++] = (uint8_t)(1 + below(255));
            break;
        }
        case 2:
            buf[n++] = 0;
            break;
        case 3: { /* a flood of one frame repeated (duplicates) */
            size_t w = append_frame(buf + n, room);
            for (int r = below(5); r > 0 && n + 2 * w < cap; r--) {
                memcpy(buf + n + w, buf + n, w);
                n += w;
            }
            n += w;
            break;
        }
        default:
            n += append_frame(buf + n, room);
            break;
        }
        if (below(40) == 0)
            break;
    }
    return n;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    run_input(data, size);
    return 0;
}

#ifndef PF_LIBFUZZER
static int replay(const char *path)
{
    static uint8_t buf[1 << 20];
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        perror(path);
        return 1;
    }
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    run_input(buf, n);
    return 0;
}

int main(int argc, char **argv)
{
    unsigned long iterations = 10000, seed = 1;
    int files = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--iterations") == 0 && i + 1 < argc)
            iterations = strtoul(argv[++i], NULL, 0);
        else if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc)
            seed = strtoul(argv[++i], NULL, 0);
        else if (replay(argv[i]) == 0)
            files++;
        else
            return 1;
    }
    if (files)
        return 0;
    rng_state = seed * 0x9E3779B97F4A7C15ull + 1;
    static uint8_t buf[4096];
    unsigned long bytes = 0;
    frame_counters_t total = {0};
    for (unsigned long it = 0; it < iterations; it++) {
        size_t n = make_input(buf, 1 + below(sizeof buf));
        run_input(buf, n);
        bytes += n;
        const frame_counters_t *c = &fw.rx.counters;
        total.rx_ok += c->rx_ok;
        total.oversize += c->oversize;
        total.framing += c->framing;
        total.crc += c->crc;
        total.length += c->length;
        total.unknown += c->unknown;
        total.duplicate += c->duplicate;
    }
    printf("fuzz-decoder: %lu inputs, %lu bytes, seed %lu: rx_ok %lu, oversize %lu, framing %lu, "
           "crc %lu, length %lu, unknown %lu, duplicate %lu; no invariant broken\n",
           iterations, bytes, seed, (unsigned long)total.rx_ok, (unsigned long)total.oversize,
           (unsigned long)total.framing, (unsigned long)total.crc, (unsigned long)total.length,
           (unsigned long)total.unknown, (unsigned long)total.duplicate);
    return 0;
}
#endif
