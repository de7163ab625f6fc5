/* Times the firmware's own work per cycle on this machine (fake HAL: no ADC, no UART):
 * a cycle = one MOTORS frame decoded and applied + the SENSORS frame built, CRC'd,
 * COBS-encoded and queued (+ LINK_STATS every 25th cycle); and an idle poll. The
 * PIC32's share of the cycle budget is estimated from these in docs/firmware.md. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "firmware.h"
#include "framing.h"
#include "hal_fake.h"

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

int main(int argc, char **argv)
{
    long cycles = argc > 1 ? strtol(argv[1], NULL, 0) : 2000000;
    static firmware_t fw;
    fake_reset();
    fw_config_t config = fw_default_config();
    fw_boot(&fw, &config);
    msg_t arm = {.type = MSG_COMMAND, .u.command = {1, CMD_ARM}};
    uint8_t wire[FRAME_MAX_WIRE * 2];
    size_t n = frame_encode(&arm, 0, wire);
    fake.rx = wire;
    fake.rx_len = n;
    fw_poll(&fw);
    uint8_t frames[256][FRAME_MAX_WIRE];
    size_t lengths[256];
    for (int i = 0; i < 256; i++) {
        msg_t motors = {.type = MSG_MOTORS, .u.motors = {(int8_t)(i % 100), 50, 200}};
        lengths[i] = frame_encode(&motors, (uint8_t)(i + 1), frames[i]);
    }
    double t0 = seconds();
    for (long c = 0; c < cycles; c++) {
        fake.rx = frames[c & 255];
        fake.rx_len = lengths[c & 255];
        fake.rx_pos = 0;
        fake.tx_len = 0;
        fake.now_ms += config.cycle_ms;
        fw_poll(&fw);
    }
    double busy = (seconds() - t0) / (double)cycles;
    fake.rx_len = fake.rx_pos = 0;
    t0 = seconds();
    for (long c = 0; c < cycles; c++)
        fw_poll(&fw); /* nothing received, no cycle due */
    double idle = (seconds() - t0) / (double)cycles;
    printf("firmware work per cycle (MOTORS in, SENSORS out): %.0f ns; idle poll: %.1f ns; "
           "%lu SENSORS, %lu MOTORS over %ld cycles\n",
           busy * 1e9, idle * 1e9, (unsigned long)fw.stats.cycles,
           (unsigned long)fw.link.received[LINK_RX_MOTORS], cycles);
    return fw.link.received[LINK_RX_MOTORS] == (uint32_t)cycles ? 0 : 1;
}
