/* The host build's serial line: the master of a new pseudo-terminal (clients open its
 * slave as if it were the robot's USB serial port), or an existing device.
 *
 * Like pathfinder/link/endpoints.py, the pty's slave is kept open here too, so a client
 * may close and reopen the path (a reconnect) without the master seeing a hang-up; the
 * slave is raw so the line discipline never rewrites a byte. Output is bounded like a
 * UART's FIFO: what nobody reads piles up only to the tx limit, then frames drop. */
#define _XOPEN_SOURCE 700
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

#include "host.h"

#define TX_CAPACITY 4096u

static int master_fd = -1, slave_fd = -1;
static uint8_t tx[TX_CAPACITY];
static size_t tx_len, tx_limit = 512;

void serial_set_tx_limit(size_t bytes)
{
    tx_limit = bytes < TX_CAPACITY ? bytes : TX_CAPACITY;
}

static int make_raw(int fd, long baud)
{
    struct termios t;
    if (tcgetattr(fd, &t) != 0)
        return -1;
    cfmakeraw(&t);
    if (baud > 0) {
        speed_t speed;
        switch (baud) {
        case 9600: speed = B9600; break;
        case 19200: speed = B19200; break;
        case 38400: speed = B38400; break;
        case 57600: speed = B57600; break;
        case 115200: speed = B115200; break;
        case 230400: speed = B230400; break;
        case 460800: speed = B460800; break;
        case 921600: speed = B921600; break;
        default: errno = EINVAL; return -1;
        }
        cfsetispeed(&t, speed);
        cfsetospeed(&t, speed);
    }
    return tcsetattr(fd, TCSANOW, &t);
}

int serial_open_pty(char *path, size_t cap)
{
    serial_close();
    int m = posix_openpt(O_RDWR | O_NOCTTY);
    if (m < 0 || grantpt(m) != 0 || unlockpt(m) != 0) {
        if (m >= 0)
            close(m);
        return -1;
    }
    const char *name = ptsname(m);
    int s = name ? open(name, O_RDWR | O_NOCTTY) : -1;
    if (s < 0 || make_raw(s, 0) != 0) {
        close(m);
        if (s >= 0)
            close(s);
        return -1;
    }
    snprintf(path, cap, "%s", name);
    fcntl(m, F_SETFL, fcntl(m, F_GETFL) | O_NONBLOCK);
    master_fd = m;
    slave_fd = s;
    return 0;
}

int serial_open_device(const char *path, long baud)
{
    serial_close();
    int fd = open(path, O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (fd < 0)
        return -1;
    if (make_raw(fd, baud) != 0) {
        int e = errno;
        close(fd);
        errno = e;
        return -1;
    }
    master_fd = fd;
    return 0;
}

void serial_close(void)
{
    if (master_fd >= 0)
        close(master_fd);
    if (slave_fd >= 0)
        close(slave_fd);
    master_fd = slave_fd = -1;
    tx_len = 0;
}

int serial_fd(void)
{
    return master_fd;
}

bool serial_tx_pending(void)
{
    return tx_len > 0;
}

void serial_flush(void)
{
    if (master_fd < 0 || tx_len == 0)
        return;
    ssize_t n = write(master_fd, tx, tx_len);
    if (n < 0) {
        if (errno == EAGAIN || errno == EINTR)
            return;
        n = (ssize_t)tx_len; /* nobody will ever read it */
    }
    memmove(tx, tx + n, tx_len - (size_t)n);
    tx_len -= (size_t)n;
}

size_t hal_serial_read(uint8_t *buf, size_t cap)
{
    if (master_fd < 0)
        return 0;
    ssize_t n = read(master_fd, buf, cap);
    return n > 0 ? (size_t)n : 0;
}

void (*serial_tap)(const uint8_t *frame, size_t n);

bool hal_serial_write(const uint8_t *buf, size_t n)
{
    if (serial_tap != NULL)
        serial_tap(buf, n);
    if (master_fd < 0)
        return false; /* the cable is out: the bytes go nowhere */
    if (tx_len + n > tx_limit)
        return false;
    memcpy(tx + tx_len, buf, n);
    tx_len += n;
    serial_flush();
    return true;
}

bool serial_write_raw(const uint8_t *buf, size_t n)
{
    if (master_fd < 0 || tx_len + n > tx_limit)
        return false;
    memcpy(tx + tx_len, buf, n);
    tx_len += n;
    serial_flush();
    return true;
}

void serial_delimiter(void)
{
    static const uint8_t zero = 0;
    (void)serial_write_raw(&zero, 1);
}
