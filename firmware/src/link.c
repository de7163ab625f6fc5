/* Behaves as pathfinder/link/firmware.py over pathfinder/sim/robot.py, rule for rule:
 * the Python emulator is the reference a PC-side program was tested against. */
#include "link.h"

#include "hal.h"

static bool reached(uint32_t now, uint32_t deadline)
{
    return (int32_t)(now - deadline) >= 0; /* wrap-safe */
}

static int8_t clamp_speed(int8_t v)
{
    return v > LINK_SPEED_MAX ? LINK_SPEED_MAX : v < -LINK_SPEED_MAX ? -LINK_SPEED_MAX : v;
}

static void set_motors(link_state_t *s, int8_t left, int8_t right)
{
    s->motor_left = left;
    s->motor_right = right;
    hal_set_motors(left, right);
}

static void disarm(link_state_t *s)
{
    s->armed = false;
    set_motors(s, 0, 0);
}

void link_init(link_state_t *s, uint32_t now_ms)
{
    *s = (link_state_t){0};
    s->last_rx_ms = now_ms;
    set_motors(s, 0, 0);
}

static uint8_t apply_command(link_state_t *s, uint8_t command)
{
    switch (command) {
    case CMD_ARM:
        if (s->estopped)
            return RESULT_REFUSED;
        s->armed = true;
        return RESULT_DONE;
    case CMD_DISARM:
        disarm(s);
        return RESULT_DONE;
    case CMD_ESTOP:
        /* Also disarms, so clearing the latch never lets motion resume by itself. */
        s->estopped = true;
        disarm(s);
        return RESULT_DONE;
    case CMD_CLEAR_ESTOP:
        s->estopped = false;
        return RESULT_DONE;
    case CMD_RESET_ODOMETRY:
        hal_reset_odometry();
        return RESULT_DONE;
    default:
        return RESULT_UNKNOWN;
    }
}

static void on_motors(link_state_t *s, const msg_motors_t *m, uint32_t now_ms)
{
    uint16_t ttl = m->ttl_ms;
    ttl = ttl < LINK_TTL_MIN_MS ? LINK_TTL_MIN_MS : ttl > LINK_TTL_MAX_MS ? LINK_TTL_MAX_MS : ttl;
    s->watchdog_deadline_ms = now_ms + ttl;
    s->watchdog_running = true;
    s->watchdog_tripped = false;
    if (s->armed && !s->estopped)
        set_motors(s, clamp_speed(m->left), clamp_speed(m->right));
}

bool link_on_message(link_state_t *s, const msg_t *m, uint32_t now_ms, const msg_hello_ack_t *identity,
                     msg_t *reply)
{
    s->last_rx_ms = now_ms;
    s->link_up = true;
    switch (m->type) {
    case MSG_HELLO:
        s->received[LINK_RX_HELLO]++;
        s->have_last_command = false; /* a new PC session may reuse cmd_ids */
        /* Answered whatever the version: the PC decides what a mismatch means. */
        reply->type = MSG_HELLO_ACK;
        reply->u.hello_ack = *identity;
        return true;
    case MSG_MOTORS:
        s->received[LINK_RX_MOTORS]++;
        on_motors(s, &m->u.motors, now_ms);
        return false;
    case MSG_COMMAND: {
        s->received[LINK_RX_COMMAND]++;
        const msg_command_t *c = &m->u.command;
        uint8_t result;
        if (s->have_last_command && s->last_cmd_id == c->cmd_id && s->last_command == c->command) {
            result = s->last_result; /* a resend: acknowledge again, apply once */
        } else {
            result = apply_command(s, c->command);
            s->have_last_command = true;
            s->last_cmd_id = c->cmd_id;
            s->last_command = c->command;
            s->last_result = result;
        }
        reply->type = MSG_COMMAND_ACK;
        reply->u.command_ack.cmd_id = c->cmd_id;
        reply->u.command_ack.result = result;
        return true;
    }
    default:
        /* Robot-to-PC types are valid frames (they keep the link alive) but carry
         * nothing for the robot. */
        s->received[LINK_RX_OTHER]++;
        return false;
    }
}

void link_check_watchdog(link_state_t *s, uint32_t now_ms)
{
    if (!s->watchdog_running || !reached(now_ms, s->watchdog_deadline_ms))
        return;
    s->watchdog_running = false;
    s->watchdog_tripped = true;
    s->watchdog_trips++;
    set_motors(s, 0, 0);
}

bool link_check_loss(link_state_t *s, uint32_t now_ms, uint32_t loss_ms)
{
    if (!s->link_up || !reached(now_ms, s->last_rx_ms + loss_ms))
        return false;
    s->link_up = false;
    s->link_losses++;
    disarm(s);
    s->have_last_command = false;
    return true;
}

uint8_t link_status_bits(const link_state_t *s)
{
    uint8_t bits = 0;
    if (s->armed)
        bits |= STATUS_ARMED;
    if (s->estopped)
        bits |= STATUS_ESTOP;
    if (s->watchdog_tripped)
        bits |= STATUS_WATCHDOG;
    return bits;
}
