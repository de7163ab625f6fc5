/* The main loop's one turn. Order matters and matches the Python emulator: bytes that
 * arrived are handled first, then the watchdog, then the cycle (link loss, SENSORS,
 * LINK_STATS), so a frame and a deadline falling on the same millisecond resolve the
 * same way on both robot sides. */
#include "firmware.h"

#include "hal.h"

static bool reached(uint32_t now, uint32_t deadline)
{
    return (int32_t)(now - deadline) >= 0;
}

fw_config_t fw_default_config(void)
{
    return (fw_config_t){
        .firmware_version = FW_VERSION,
        .cycle_ms = FW_CYCLE_MS,
        .link_loss_ms = FW_LINK_LOSS_MS,
        .link_stats_ms = FW_LINK_STATS_MS,
    };
}

uint32_t fw_now(const firmware_t *fw)
{
    return hal_millis() - fw->boot_ms;
}

static void send(firmware_t *fw, const msg_t *m)
{
    uint8_t wire[FRAME_MAX_WIRE];
    size_t n = frame_encode(m, fw->tx_seq, wire);
    fw->tx_seq = (uint8_t)(fw->tx_seq + 1u); /* a dropped frame still used its seq: the PC counts it lost */
    if (hal_serial_write(wire, n))
        fw->stats.tx_frames++;
    else
        fw->stats.tx_dropped++;
}

void fw_boot(firmware_t *fw, const fw_config_t *config)
{
    *fw = (firmware_t){0};
    fw->config = *config;
    fw->boot_ms = hal_millis();
    uint32_t id = hal_random32();
    fw->identity = (msg_hello_ack_t){
        .version = PROTOCOL_VERSION,
        .firmware = config->firmware_version,
        .boot_id = id ? id : 1u,
        .cycle_ms = config->cycle_ms,
    };
    frame_decoder_init(&fw->rx);
    link_init(&fw->link, 0);
    fw->next_cycle_ms = config->cycle_ms;
    fw->next_stats_ms = config->link_stats_ms;
}

static void receive(firmware_t *fw, uint32_t now)
{
    uint8_t buf[64];
    size_t budget = FW_RX_BUDGET;
    while (budget > 0) {
        size_t n = hal_serial_read(buf, budget < sizeof buf ? budget : sizeof buf);
        if (n == 0)
            return;
        budget -= n;
        for (size_t i = 0; i < n; i++) {
            msg_t msg, reply;
            if (frame_decoder_byte(&fw->rx, buf[i], &msg, NULL)
                && link_on_message(&fw->link, &msg, now, &fw->identity, &reply))
                send(fw, &reply);
        }
    }
}

static int16_t clamp_theta(int16_t t)
{
    return t > 3142 ? 3142 : t < -3142 ? -3142 : t;
}

static void send_sensors(firmware_t *fw, uint32_t now)
{
    hal_sensors_t hw;
    hal_read_sensors(&hw);
    msg_t m = {.type = MSG_SENSORS};
    msg_sensors_t *s = &m.u.sensors;
    s->t_ms = now;
    s->ir_left = hw.ir[0] > 1023 ? 1023 : hw.ir[0];
    s->ir_front = hw.ir[1] > 1023 ? 1023 : hw.ir[1];
    s->ir_right = hw.ir[2] > 1023 ? 1023 : hw.ir[2];
    s->ground = hw.ground & 0x1Fu;
    s->x_mm = hw.x_mm;
    s->y_mm = hw.y_mm;
    s->theta_mrad = clamp_theta(hw.theta_mrad);
    s->ticks_left = hw.ticks_left;
    s->ticks_right = hw.ticks_right;
    s->status = (uint8_t)(link_status_bits(&fw->link) | (hw.start_button ? STATUS_START_BUTTON : 0u)
                          | (hw.stop_button ? STATUS_STOP_BUTTON : 0u));
    s->battery_dv = hw.battery_dv;
    send(fw, &m);
    fw->stats.cycles++;
}

static void send_link_stats(firmware_t *fw)
{
    const frame_counters_t *c = &fw->rx.counters;
    msg_t m = {.type = MSG_LINK_STATS};
    m.u.link_stats = (msg_link_stats_t){
        .rx_ok = (uint16_t)c->rx_ok,
        .crc = (uint16_t)c->crc,
        .framing = (uint16_t)c->framing,
        .length = (uint16_t)c->length,
        .lost = (uint16_t)c->lost,
        .watchdog_trips = (uint16_t)fw->link.watchdog_trips,
    };
    send(fw, &m);
}

static void cycle(firmware_t *fw, uint32_t now)
{
    if (link_check_loss(&fw->link, now, fw->config.link_loss_ms))
        frame_decoder_reset_sequence(&fw->rx);
    send_sensors(fw, now);
    if (reached(now, fw->next_stats_ms)) {
        send_link_stats(fw);
        fw->next_stats_ms += fw->config.link_stats_ms;
        if (reached(now, fw->next_stats_ms)) /* after a stall: one report, then a fresh schedule */
            fw->next_stats_ms = now + fw->config.link_stats_ms;
    }
}

void fw_poll(firmware_t *fw)
{
    uint32_t now = fw_now(fw);
    receive(fw, now);
    link_check_watchdog(&fw->link, now);
    if (!reached(now, fw->next_cycle_ms))
        return;
    cycle(fw, now);
    fw->next_cycle_ms += fw->config.cycle_ms;
    if (reached(now, fw->next_cycle_ms)) {
        /* A whole cycle behind (a stall): skip to the next slot of the same grid rather
         * than send a burst of SENSORS with one and the same reading. */
        fw->stats.overruns++;
        fw->next_cycle_ms = now - now % fw->config.cycle_ms + fw->config.cycle_ms;
    }
}
