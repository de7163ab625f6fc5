#include "hal_fake.h"

#include <string.h>

hal_fake_t fake;

void fake_reset(void)
{
    memset(&fake, 0, sizeof fake);
    fake.random = 0x12345678u;
    fake.tx_room = FAKE_TX_CAP;
    fake.sensors.battery_dv = 112;
}

uint32_t hal_millis(void) { return fake.now_ms; }
uint32_t hal_random32(void) { return fake.random; }
void hal_read_sensors(hal_sensors_t *out) { *out = fake.sensors; }
void hal_reset_odometry(void) { fake.odometry_resets++; }

void hal_set_motors(int8_t left, int8_t right)
{
    fake.motor_left = left;
    fake.motor_right = right;
}

size_t hal_serial_read(uint8_t *buf, size_t cap)
{
    size_t n = fake.rx_len - fake.rx_pos;
    if (n > cap)
        n = cap;
    if (n)
        memcpy(buf, fake.rx + fake.rx_pos, n);
    fake.rx_pos += n;
    return n;
}

bool hal_serial_write(const uint8_t *buf, size_t n)
{
    if (fake.tx_len + n > fake.tx_room)
        return false;
    memcpy(fake.tx + fake.tx_len, buf, n);
    fake.tx_len += n;
    return true;
}
