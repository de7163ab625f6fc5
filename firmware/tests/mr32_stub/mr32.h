/* Declarations only: the parts of the course's mr32.h (and the PIC32 registers) that
 * hal_mr32.c uses, as the course documents them, so `make mr32-check` can compile that
 * file on a PC. Nothing here runs; the real header and library come with pcompile. */
#ifndef MR32_STUB_H
#define MR32_STUB_H

#include <stdbool.h>

#define OBST_SENSOR_RIGHT 0
#define OBST_SENSOR_FRONT 1
#define OBST_SENSOR_LEFT 2

void initPIC32(void);
void closedLoopControl(bool enable);
void setVel2(int velLeft, int velRight);
void enableObstSens(void);
void readAnalogSensors(void);
int obstacleSensor(int sensor);
int readLineSensors(int gain);
void readEncoders(int *encLeft, int *encRight);
void getRobotPos(double *xPos, double *yPos, double *heading);
void setRobotPos(double xPos, double yPos, double heading);
int startButton(void);
int stopButton(void);
int batteryVoltage(void);
unsigned int readCoreTimer(void);

/* PIC32MX UART1 and interrupt-controller registers, as the device header names them. */
extern volatile struct { unsigned URXDA : 1, OERR : 1, UTXBF : 1, URXISEL : 2; } U1STAbits;
extern volatile unsigned int U1RXREG, U1TXREG;
extern volatile struct { unsigned U1RXIF : 1; } IFS0bits;
extern volatile struct { unsigned U1RXIE : 1; } IEC0bits;
extern volatile struct { unsigned U1IP : 3; } IPC6bits;
#define _UART_1_VECTOR 24
#define MR32_ISR(vector) /* the PIC32 attributes mean nothing to a PC compiler */
#define __builtin_enable_interrupts() ((void)0)

#endif
