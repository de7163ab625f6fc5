/* The whole firmware above the HAL: framing in and out, the link rules, and the cycle
 * that sends SENSORS every cycle_ms and LINK_STATS once a second. */
#ifndef PF_FIRMWARE_H
#define PF_FIRMWARE_H

#include <stdint.h>

#include "framing.h"
#include "link.h"

#ifndef FW_VERSION
#define FW_VERSION 1u /* HELLO_ACK.firmware */
#endif
#ifndef FW_CYCLE_MS
#define FW_CYCLE_MS 40u /* 20 or 40 */
#endif
#define FW_LINK_LOSS_MS 1000u
#define FW_LINK_STATS_MS 1000u
#define FW_RX_BUDGET 256u /* bytes handled per poll, so a flood cannot starve the cycle */

typedef struct {
    uint16_t firmware_version;
    uint8_t cycle_ms;
    uint16_t link_loss_ms;
    uint16_t link_stats_ms;
} fw_config_t;

typedef struct {
    uint32_t cycles;      /* SENSORS sent */
    uint32_t overruns;    /* cycles skipped because the main loop fell a whole cycle behind */
    uint32_t tx_frames;   /* frames queued for the line */
    uint32_t tx_dropped;  /* frames dropped because the line would not take them */
} fw_stats_t;

typedef struct {
    fw_config_t config;
    uint32_t boot_ms;     /* hal_millis() at boot: t_ms counts from here */
    msg_hello_ack_t identity;
    uint8_t tx_seq;
    frame_decoder_t rx;
    link_state_t link;
    uint32_t next_cycle_ms, next_stats_ms; /* since boot */
    fw_stats_t stats;
} firmware_t;

/* The defaults of link v1 (FW_CYCLE_MS, 1 s link loss, 1 s LINK_STATS). */
fw_config_t fw_default_config(void);

/* Boot: disarmed, motors 0, seq 0, t_ms 0, a new boot id from hal_random32(). */
void fw_boot(firmware_t *fw, const fw_config_t *config);

/* One turn of the main loop: received bytes, the watchdog, and the cycle when due.
 * Call it as often as possible; it never waits. */
void fw_poll(firmware_t *fw);

/* Milliseconds since boot, as SENSORS.t_ms reports them. */
uint32_t fw_now(const firmware_t *fw);

#endif
