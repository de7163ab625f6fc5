/* The HAL on the DETI MR32 board (PIC32MX795F512H), over the course's mr32 library,
 * and the robot's main(). Built with the course toolchain, not on this machine:
 *
 *   pcompile hal_mr32.c crc16.c cobs.c messages.c framing.c link.c cycle.c
 *   ldpic32 -w hal_mr32.hex          (docs/firmware.md: the steps, and what to check)
 *
 * Kept thin on purpose: everything that can be tested on a PC lives above hal.h, and
 * only the calls that need the board are here. Library calls are the ones the course
 * uses (initPIC32, closedLoopControl, setVel2, enableObstSens, readAnalogSensors,
 * obstacleSensor, readLineSensors, getRobotPos / setRobotPos, the encoder reader,
 * startButton / stopButton, batteryVoltage, readCoreTimer); the UART is driven through
 * the PIC32's own registers because the library's character I/O treats 0x00 as "no
 * key", and 0x00 is link v1's frame delimiter.
 *
 * Two names differ between versions of mr32.h; check yours (grep mr32.h) and set them
 * below (or with -D) if needed. */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#include "mr32.h"

#ifndef MR32_READ_ENCODERS
#define MR32_READ_ENCODERS(left, right) readEncoders((left), (right))
#endif
#ifndef MR32_BATTERY_DV
#define MR32_BATTERY_DV() batteryVoltage() /* decivolts, after readAnalogSensors() */
#endif
/* link v1 wants bit 0 = the leftmost line sensor. Put the robot's left sensor alone on
 * black and read SENSORS.ground: 0x10 instead of 0x01 means set this to 1. */
#ifndef MR32_LINE_REVERSED
#define MR32_LINE_REVERSED 0
#endif
#ifndef MR32_ISR /* the PIC32 toolchain's interrupt-handler attributes */
#define MR32_ISR(vec) __attribute__((vector(vec), interrupt(IPL5SOFT)))
#endif

#include "firmware.h"
#include "hal.h"

/* The core timer counts at half the 40 MHz system clock. */
#define CORE_TICKS_PER_MS 20000u
#define RX_RING 128u /* a power of two; 11 ms of input at 115200 baud */
#define TX_RING 256u /* a power of two; 22 ms of output, over half a cycle */

static volatile uint8_t rx_ring[RX_RING];
static volatile uint8_t rx_head; /* written by the interrupt */
static uint8_t rx_tail;
static uint8_t tx_ring[TX_RING];
static uint16_t tx_head, tx_tail;
static uint32_t clock_ms, clock_mark;

/* -- clock ------------------------------------------------------------------------ */

uint32_t hal_millis(void)
{
    /* The core timer wraps every 214 s; the main loop calls this far more often. */
    uint32_t now = readCoreTimer();
    uint32_t whole = (now - clock_mark) / CORE_TICKS_PER_MS;
    clock_ms += whole;
    clock_mark += whole * CORE_TICKS_PER_MS;
    return clock_ms;
}

uint32_t hal_random32(void)
{
    /* The low bits of the IR ADC readings are noise; so is the exact core timer count
     * after the ADC conversions. Mixed, they differ from one boot to the next. */
    uint32_t h = 2166136261u;
    for (int i = 0; i < 32; i++) {
        readAnalogSensors();
        uint32_t v = (uint32_t)obstacleSensor(OBST_SENSOR_LEFT) ^ (uint32_t)obstacleSensor(OBST_SENSOR_FRONT) << 10
                     ^ (uint32_t)obstacleSensor(OBST_SENSOR_RIGHT) << 20 ^ readCoreTimer();
        h = (h ^ v) * 16777619u;
    }
    return h ? h : 1u;
}

/* -- sensors and motors ------------------------------------------------------------- */

static void pump_uart(void);

void hal_read_sensors(hal_sensors_t *out)
{
    readAnalogSensors(); /* one ADC sweep: the IR sensors and the battery */
    pump_uart();
    out->ir[0] = (uint16_t)obstacleSensor(OBST_SENSOR_LEFT);
    out->ir[1] = (uint16_t)obstacleSensor(OBST_SENSOR_FRONT);
    out->ir[2] = (uint16_t)obstacleSensor(OBST_SENSOR_RIGHT);
    int line = readLineSensors(0) & 0x1F; /* five bits, 1 = black */
    uint8_t ground = (uint8_t)line;
    if (MR32_LINE_REVERSED) {
        ground = 0;
        for (int i = 0; i < 5; i++)
            if (line & (1 << i))
                ground |= (uint8_t)(1u << (4 - i));
    }
    out->ground = ground;
    int left, right;
    MR32_READ_ENCODERS(&left, &right);
    out->ticks_left = left;
    out->ticks_right = right;
    double x, y, theta;
    getRobotPos(&x, &y, &theta); /* mm, mm, rad (the library integrates every 10 ms) */
    out->x_mm = (int32_t)lround(x);
    out->y_mm = (int32_t)lround(y);
    out->theta_mrad = (int16_t)lround(theta * 1000.0);
    out->start_button = startButton() != 0;
    out->stop_button = stopButton() != 0;
    int dv = MR32_BATTERY_DV();
    out->battery_dv = (uint8_t)(dv < 0 ? 0 : dv > 255 ? 255 : dv);
    pump_uart();
}

void hal_set_motors(int8_t left, int8_t right)
{
    setVel2(left, right); /* the board's PI speed loop (closedLoopControl) follows them */
}

void hal_reset_odometry(void)
{
    setRobotPos(0.0, 0.0, 0.0);
}

/* -- serial ----------------------------------------------------------------------- */

/* UART1 is the line to the PC (the board's USB serial adapter); initPIC32 sets it to
 * 115200 8N1. Reception is by interrupt so no byte is lost while the ADC converts. */
void MR32_ISR(_UART_1_VECTOR) uart1_rx_isr(void)
{
    while (U1STAbits.URXDA) {
        uint8_t b = (uint8_t)U1RXREG;
        uint8_t next = (uint8_t)((rx_head + 1u) & (RX_RING - 1u));
        if (next != rx_tail) { /* full: drop the byte; the decoder counts the damage */
            rx_ring[rx_head] = b;
            rx_head = next;
        }
    }
    if (U1STAbits.OERR)
        U1STAbits.OERR = 0; /* an overrun stops reception until cleared */
    IFS0bits.U1RXIF = 0;
}

static void uart_init(void)
{
    U1STAbits.URXISEL = 0; /* interrupt on every received byte */
    IPC6bits.U1IP = 5;
    IFS0bits.U1RXIF = 0;
    IEC0bits.U1RXIE = 1;
    __builtin_enable_interrupts();
}

static void pump_uart(void)
{
    while (tx_tail != tx_head && !U1STAbits.UTXBF) {
        U1TXREG = tx_ring[tx_tail];
        tx_tail = (uint16_t)((tx_tail + 1u) & (TX_RING - 1u));
    }
}

size_t hal_serial_read(uint8_t *buf, size_t cap)
{
    size_t n = 0;
    while (n < cap && rx_tail != rx_head) {
        buf[n++] = rx_ring[rx_tail];
        rx_tail = (uint8_t)((rx_tail + 1u) & (RX_RING - 1u));
    }
    return n;
}

bool hal_serial_write(const uint8_t *buf, size_t n)
{
    size_t used = (size_t)((tx_head - tx_tail) & (TX_RING - 1u));
    if (used + n > TX_RING - 1u)
        return false; /* the line is slower than our output: drop this frame */
    for (size_t i = 0; i < n; i++) {
        tx_ring[tx_head] = buf[i];
        tx_head = (uint16_t)((tx_head + 1u) & (TX_RING - 1u));
    }
    pump_uart();
    return true;
}

/* -- the robot's main loop ---------------------------------------------------------- */

static firmware_t fw;

int main(void)
{
    initPIC32();
    closedLoopControl(true);
    setVel2(0, 0);
    enableObstSens();
    uart_init();
    clock_mark = readCoreTimer();
    const fw_config_t config = fw_default_config();
    fw_boot(&fw, &config);
    static const uint8_t delimiter = 0;
    (void)hal_serial_write(&delimiter, 1); /* whoever opens the line writes a 0x00 first */
    for (;;) {
        pump_uart();
        fw_poll(&fw);
    }
}
