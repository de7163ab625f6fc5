/* The robot side's rules of link v1 ("What the robot must do"): arming, the e-stop
 * latch, the MOTORS watchdog, command de-duplication and the link-loss rule. */
#ifndef PF_LINK_H
#define PF_LINK_H

#include <stdbool.h>
#include <stdint.h>

#include "messages.h"

#define LINK_TTL_MIN_MS 1u
#define LINK_TTL_MAX_MS 1000u
#define LINK_SPEED_MAX 100

enum link_rx { LINK_RX_HELLO, LINK_RX_MOTORS, LINK_RX_COMMAND, LINK_RX_OTHER, LINK_RX_KINDS };

typedef struct {
    bool armed, estopped, watchdog_tripped;
    bool watchdog_running;     /* a MOTORS arrived and its ttl has not run out yet */
    uint32_t watchdog_deadline_ms;
    uint32_t watchdog_trips;
    int8_t motor_left, motor_right;
    bool have_last_command;    /* the last (cmd_id, command) and its result, for resends */
    uint8_t last_cmd_id, last_command, last_result;
    bool link_up;
    uint32_t last_rx_ms;
    uint32_t link_losses;
    uint32_t received[LINK_RX_KINDS]; /* valid frames by kind (the host build reports them) */
} link_state_t;

/* Boot: disarmed, motors at 0, nothing heard yet. */
void link_init(link_state_t *s, uint32_t now_ms);

/* A valid frame arrived at now_ms. Returns true when *reply must be sent back. */
bool link_on_message(link_state_t *s, const msg_t *m, uint32_t now_ms, const msg_hello_ack_t *identity,
                     msg_t *reply);

/* The watchdog, checked as often as the main loop runs: a MOTORS older than its ttl
 * stops the motors (status bit 2 until the next MOTORS). */
void link_check_watchdog(link_state_t *s, uint32_t now_ms);

/* No valid frame for loss_ms: disarm and forget the last command. True on the cycle
 * the link is declared lost (the caller also resets the decoder's seq). */
bool link_check_loss(link_state_t *s, uint32_t now_ms, uint32_t loss_ms);

/* Status bits 0..2 (armed, e-stop latched, watchdog tripped). */
uint8_t link_status_bits(const link_state_t *s);

#endif
