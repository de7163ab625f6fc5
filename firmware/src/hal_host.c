/* The HAL on this machine, and the host build's main loop.
 *
 *   pathfinder-fw-host [--pty | --port DEV [--baud B]] [hardware] [timing]
 *
 * The serial side is a new pseudo-terminal (printed as "firmware on /dev/pts/N") or an
 * existing device. The hardware is the stand-in (host_standin.c: --ir L,F,R, --ground
 * BITS, --battery DV, --script FILE) or, with --world FD, Pathfinder's simulated world
 * on a connected socket (host_world.c; `pathfinder emulate --firmware` starts it so).
 * Timing: --cycle-ms, --link-loss-ms, --link-stats-ms, --tx-buffer, --fw-version.
 * SIGINT or SIGTERM stops it, printing what it received. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "host.h"

static bool world_mode;
static volatile sig_atomic_t stop_requested;

uint32_t hal_millis(void)
{
    return world_mode ? world_millis() : standin_millis();
}

uint32_t hal_random32(void)
{
    if (world_mode)
        return world_random();
    uint32_t v = 0;
    int f = open("/dev/urandom", O_RDONLY);
    if (f >= 0) {
        if (read(f, &v, sizeof v) != (ssize_t)sizeof v)
            v = 0;
        close(f);
    }
    return v ? v : (uint32_t)getpid() * 2654435761u;
}

void hal_read_sensors(hal_sensors_t *out)
{
    if (world_mode)
        world_read(out);
    else
        standin_read(out);
}

void hal_set_motors(int8_t left, int8_t right)
{
    if (world_mode)
        world_motors(left, right);
    else
        standin_motors(left, right);
}

void hal_reset_odometry(void)
{
    if (world_mode)
        world_reset_odometry();
    else
        standin_reset_odometry();
}

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static void usage(const char *error)
{
    fprintf(stderr,
            "pathfinder-fw-host: %s\n"
            "usage: pathfinder-fw-host [--pty | --port DEV [--baud B]] [--world FD]\n"
            "         [--ir L,F,R] [--ground BITS] [--battery DV] [--script FILE]\n"
            "         [--cycle-ms 20|40] [--link-loss-ms MS] [--link-stats-ms MS]\n"
            "         [--tx-buffer BYTES] [--fw-version N]\n",
            error);
    exit(2);
}

static long number(const char *option, const char *text, long low, long high)
{
    char *end;
    errno = 0;
    long v = strtol(text, &end, 0);
    if (errno || end == text || *end || v < low || v > high) {
        char msg[160];
        snprintf(msg, sizeof msg, "%s %s: expected a whole number in %ld..%ld", option, text, low, high);
        usage(msg);
    }
    return v;
}

static void parse_ir(const char *text, uint16_t ir[3])
{
    unsigned l, f, r;
    char extra;
    if (sscanf(text, "%u,%u,%u%c", &l, &f, &r, &extra) != 3 || l > 1023 || f > 1023 || r > 1023)
        usage("--ir: expected three ADC values 0..1023 as L,F,R");
    ir[0] = (uint16_t)l;
    ir[1] = (uint16_t)f;
    ir[2] = (uint16_t)r;
}

static void print_summary(const firmware_t *fw)
{
    const link_state_t *l = &fw->link;
    const frame_counters_t *c = &fw->rx.counters;
    printf("firmware stopped; received {'Hello': %lu, 'Motors': %lu, 'CommandMsg': %lu, 'other': %lu}; "
           "{'rx_ok': %lu, 'oversize': %lu, 'framing': %lu, 'crc': %lu, 'length': %lu, "
           "'unknown': %lu, 'lost': %lu, 'duplicate': %lu}; %lu cycles, %lu overruns, "
           "%lu frames dropped, %lu watchdog trips, %lu link losses\n",
           (unsigned long)l->received[LINK_RX_HELLO], (unsigned long)l->received[LINK_RX_MOTORS],
           (unsigned long)l->received[LINK_RX_COMMAND], (unsigned long)l->received[LINK_RX_OTHER],
           (unsigned long)c->rx_ok, (unsigned long)c->oversize, (unsigned long)c->framing,
           (unsigned long)c->crc, (unsigned long)c->length, (unsigned long)c->unknown,
           (unsigned long)c->lost, (unsigned long)c->duplicate, (unsigned long)fw->stats.cycles,
           (unsigned long)fw->stats.overruns, (unsigned long)fw->stats.tx_dropped,
           (unsigned long)l->watchdog_trips, (unsigned long)l->link_losses);
    fflush(stdout);
}

static firmware_t fw;

int main(int argc, char **argv)
{
    const char *port = NULL;
    long baud = 115200;
    int world_fd = -1;
    fw_config_t config = fw_default_config();
    standin_options_t standin = {.ir = {100, 100, 100}, .ground = 0, .battery_dv = 112, .script = NULL};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        bool takes = true;
        if (strcmp(a, "--pty") == 0) {
            takes = false;
        } else if (v == NULL) {
            char msg[96];
            snprintf(msg, sizeof msg, "%s: unknown option, or missing its value", a);
            usage(msg);
        } else if (strcmp(a, "--port") == 0) {
            port = v;
        } else if (strcmp(a, "--baud") == 0) {
            baud = number(a, v, 1, 4000000);
        } else if (strcmp(a, "--world") == 0) {
            world_fd = (int)number(a, v, 0, 1 << 20);
        } else if (strcmp(a, "--ir") == 0) {
            parse_ir(v, standin.ir);
        } else if (strcmp(a, "--ground") == 0) {
            standin.ground = (uint8_t)number(a, v, 0, 31);
        } else if (strcmp(a, "--battery") == 0) {
            standin.battery_dv = (uint8_t)number(a, v, 0, 255);
        } else if (strcmp(a, "--script") == 0) {
            standin.script = v;
        } else if (strcmp(a, "--cycle-ms") == 0) {
            config.cycle_ms = (uint8_t)number(a, v, 1, 255);
        } else if (strcmp(a, "--link-loss-ms") == 0) {
            config.link_loss_ms = (uint16_t)number(a, v, 1, 65535);
        } else if (strcmp(a, "--link-stats-ms") == 0) {
            config.link_stats_ms = (uint16_t)number(a, v, 1, 65535);
        } else if (strcmp(a, "--tx-buffer") == 0) {
            serial_set_tx_limit((size_t)number(a, v, 64, 4096));
        } else if (strcmp(a, "--fw-version") == 0) {
            config.firmware_version = (uint16_t)number(a, v, 0, 65535);
        } else {
            char msg[96];
            snprintf(msg, sizeof msg, "%s: unknown option", a);
            usage(msg);
        }
        if (takes)
            i++;
    }

    struct sigaction sa = {0};
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    world_mode = world_fd >= 0;
    if (world_mode) {
        /* The world plugs the line in ('P') and boots the firmware ('B') itself. */
        world_init(world_fd);
        /* Its world decides when it ends (EOF on the socket): a Ctrl-C meant for the
         * emulator must not kill the robot under it first. */
        signal(SIGINT, SIG_IGN);
        serial_tap = world_tap;
    } else {
        if (standin_init(&standin) != 0)
            return 2;
        char path[160];
        if (port != NULL) {
            if (serial_open_device(port, baud) != 0) {
                fprintf(stderr, "pathfinder-fw-host: cannot open %s: %s\n", port, strerror(errno));
                return 2;
            }
            snprintf(path, sizeof path, "%s", port);
        } else if (serial_open_pty(path, sizeof path) != 0) {
            fprintf(stderr, "pathfinder-fw-host: cannot create a pty: %s\n", strerror(errno));
            return 2;
        }
        fw_boot(&fw, &config);
        serial_delimiter();
        printf("firmware on %s\n", path);
        printf("  stand-in hardware: IR %u/%u/%u, ground %#x, battery %u dV; boot_id %#010lx, "
               "cycle %u ms; Ctrl-C stops\n",
               standin.ir[0], standin.ir[1], standin.ir[2], standin.ground, standin.battery_dv,
               (unsigned long)fw.identity.boot_id, config.cycle_ms);
        fflush(stdout);
    }

    while (!stop_requested) {
        struct pollfd fds[2];
        nfds_t nfds = 0;
        int sfd = serial_fd();
        if (sfd >= 0)
            fds[nfds++] = (struct pollfd){.fd = sfd, .events = (short)(POLLIN | (serial_tx_pending() ? POLLOUT : 0))};
        if (world_mode)
            fds[nfds++] = (struct pollfd){.fd = world_fd, .events = POLLIN};
        /* The stand-in's clock runs by itself: wake every millisecond for the cycle. */
        int rc = poll(fds, nfds, world_mode ? -1 : 1);
        if (rc < 0) {
            if (errno == EINTR)
                continue;
            perror("poll");
            return 1;
        }
        if (sfd >= 0 && (fds[0].revents & POLLOUT))
            serial_flush();
        if (world_mode) {
            struct pollfd *w = &fds[nfds - 1];
            bool serial_in = sfd >= 0 && (fds[0].revents & POLLIN);
            if (serial_in && fw.config.cycle_ms != 0) {
                fw_poll(&fw); /* at the last step's time */
                world_report(&fw, 0);
            }
            if (w->revents & (POLLIN | POLLHUP | POLLERR)) {
                if (!world_service(&fw, &config))
                    break; /* the world went away: so does its robot */
            }
            if (sfd >= 0 && (fds[0].revents & (POLLHUP | POLLERR)) && !(fds[0].revents & POLLIN))
                serial_close(); /* the device vanished */
        } else {
            standin_update();
            fw_poll(&fw);
            if (sfd >= 0 && (fds[0].revents & (POLLHUP | POLLERR)) && !(fds[0].revents & POLLIN)
                && port != NULL) {
                fprintf(stderr, "pathfinder-fw-host: %s hung up\n", port);
                break;
            }
        }
    }
    if (world_mode)
        return 0;
    print_summary(&fw);
    return 0;
}
