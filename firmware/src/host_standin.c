/* Stand-in hardware for the host build: the wheels turn as commanded, the encoders and
 * the odometry follow them (integrated every 10 ms with the MR32's geometry, as the
 * board does), and the IR and ground readings are fixed or follow a script. It is
 * enough to watch the protocol's rules act on motion; the simulated world
 * (host_world.c) is the one with walls. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "host.h"

#define STEP_MS 10u
#define TOP_SPEED_MM_PER_MS 0.63 /* speed 100 */
#define WHEEL_DIAMETER_MM 80.6
#define WHEEL_BASE_MM 165.0
#define TICKS_PER_TURN 1000.0
#define SCRIPT_ROWS 256
#define PI 3.14159265358979323846

typedef struct {
    uint32_t t_ms;
    uint16_t ir[3];
    uint8_t ground;
} script_row_t;

static standin_options_t opts;
static script_row_t script[SCRIPT_ROWS];
static size_t script_rows;
static struct timespec start;
static uint32_t simulated_ms;
static int8_t motor_left, motor_right;
static double wheel_left, wheel_right; /* ticks, fractional */
static int32_t ticks_left, ticks_right;
static double x_mm, y_mm, theta;

uint32_t standin_millis(void)
{
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (uint32_t)((now.tv_sec - start.tv_sec) * 1000 + (now.tv_nsec - start.tv_nsec) / 1000000);
}

static int load_script(const char *path)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        perror(path);
        return -1;
    }
    char line[256];
    unsigned lineno = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        lineno++;
        char *hash = strchr(line, '#');
        if (hash != NULL)
            *hash = '\0';
        unsigned long t;
        unsigned l, fr, r, g;
        char extra;
        int got = sscanf(line, "%lu %u %u %u %u %c", &t, &l, &fr, &r, &g, &extra);
        if (got <= 0)
            continue; /* blank or comment */
        if (got != 5 || l > 1023 || fr > 1023 || r > 1023 || g > 31
            || (script_rows > 0 && t < script[script_rows - 1].t_ms)) {
            fprintf(stderr, "%s:%u: expected \"t_ms ir_left ir_front ir_right ground\" "
                            "(IR 0..1023, ground 0..31, t_ms not decreasing)\n", path, lineno);
            fclose(f);
            return -1;
        }
        if (script_rows == SCRIPT_ROWS) {
            fprintf(stderr, "%s:%u: more than %d rows\n", path, lineno, SCRIPT_ROWS);
            fclose(f);
            return -1;
        }
        script[script_rows++] = (script_row_t){(uint32_t)t, {(uint16_t)l, (uint16_t)fr, (uint16_t)r}, (uint8_t)g};
    }
    fclose(f);
    return 0;
}

int standin_init(const standin_options_t *options)
{
    opts = *options;
    clock_gettime(CLOCK_MONOTONIC, &start);
    return opts.script != NULL ? load_script(opts.script) : 0;
}

static void step(void)
{
    const double ticks_per_mm = TICKS_PER_TURN / (PI * WHEEL_DIAMETER_MM);
    double mm_l = motor_left / 100.0 * TOP_SPEED_MM_PER_MS * STEP_MS;
    double mm_r = motor_right / 100.0 * TOP_SPEED_MM_PER_MS * STEP_MS;
    wheel_left += mm_l * ticks_per_mm;
    wheel_right += mm_r * ticks_per_mm;
    int32_t nl = (int32_t)floor(wheel_left), nr = (int32_t)floor(wheel_right);
    double el = (nl - ticks_left) / ticks_per_mm, er = (nr - ticks_right) / ticks_per_mm;
    ticks_left = nl;
    ticks_right = nr;
    double dth = (er - el) / WHEEL_BASE_MM, mid = theta + dth / 2;
    x_mm += (el + er) / 2 * cos(mid);
    y_mm += (el + er) / 2 * sin(mid);
    theta = remainder(theta + dth, 2 * PI);
}

void standin_update(void)
{
    uint32_t now = standin_millis();
    while ((int32_t)(now - simulated_ms) >= (int32_t)STEP_MS) {
        step();
        simulated_ms += STEP_MS;
    }
}

void standin_read(hal_sensors_t *out)
{
    standin_update();
    memset(out, 0, sizeof *out);
    memcpy(out->ir, opts.ir, sizeof out->ir);
    out->ground = opts.ground;
    uint32_t now = simulated_ms;
    for (size_t i = 0; i < script_rows && script[i].t_ms <= now; i++) {
        memcpy(out->ir, script[i].ir, sizeof out->ir);
        out->ground = script[i].ground;
    }
    out->ticks_left = ticks_left;
    out->ticks_right = ticks_right;
    out->x_mm = (int32_t)lround(x_mm);
    out->y_mm = (int32_t)lround(y_mm);
    out->theta_mrad = (int16_t)lround(theta * 1000.0);
    out->battery_dv = opts.battery_dv;
}

void standin_motors(int8_t left, int8_t right)
{
    standin_update(); /* the old speeds up to now, the new ones from here */
    motor_left = left;
    motor_right = right;
}

void standin_reset_odometry(void)
{
    x_mm = y_mm = theta = 0;
}
