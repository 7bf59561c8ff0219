/*
 * nav_app.h - the navigation-module application (thesis 5.2.2), portable: hardware only
 * through hal.h, state in one caller-owned struct.
 *
 * Contexts on the AVR:
 *   timer interrupt   -> nav_app_on_tick()        (HAL_TICK_HZ; marks the master routine due)
 *   UART1 rx interrupt-> nav_app_on_compass_byte()
 *   CAN rx interrupt  -> nav_app_on_can_frame()   (queues command frames)
 *   main loop         -> nav_app_step()           (runs the master routine when due, executes
 *                                                  queued commands, then the caller sleeps)
 * The master routine runs in the main loop, not inside the timer interrupt, so the compass
 * receive interrupt (a byte every 0.52 ms at 19200 baud, two bytes of UART buffer) is never
 * held off for a whole master routine.
 */
#ifndef ROVNAV_NAV_APP_H
#define ROVNAV_NAV_APP_H

#include <stdbool.h>
#include <stdint.h>

#include "compass.h"
#include "config.h"
#include "ratediv.h"

struct can_rx_frame {
    uint16_t id;
    uint8_t len;
    uint8_t data[8];
};

struct nav_counters {
    uint16_t can_tx_dropped;   /* frames refused by a full transmit buffer */
    uint16_t can_rx_overflow;  /* command frames lost to a full queue */
    uint16_t master_overruns;  /* master routine due again before it had run */
    uint16_t triplets;         /* master routine runs */
};

struct nav_app {
    struct compass compass;
    struct ratediv rate;
    uint8_t seq;                  /* 4-bit triplet counter */
    uint8_t gyro_range;           /* range code in force */
    uint16_t compass_age_runs;    /* master runs since the last good sentence (saturates) */
    bool compass_ever;
    uint8_t reset_cause;
    volatile uint8_t master_due;  /* set by the tick, cleared by the main loop */
    volatile uint8_t rx_head;     /* written by the CAN interrupt */
    volatile uint8_t rx_tail;     /* written by the main loop */
    struct can_rx_frame rx[NAV_RX_QUEUE];
    struct nav_counters counters;
};

/* Initialise subsystems, configure the IMU for the default range, set the EEPROM flag that
 * tells the bootloader the application ran, and send MSG_HELLO. */
void nav_app_init(struct nav_app *app, uint8_t reset_cause);

void nav_app_on_tick(struct nav_app *app);
void nav_app_on_compass_byte(struct nav_app *app, uint8_t byte);
void nav_app_on_can_frame(struct nav_app *app, uint16_t id, const uint8_t *data, uint8_t len);

/* One master-routine run: IMU, ADC, compass snapshot, three frames. */
void nav_app_master(struct nav_app *app);

/* Execute every queued command frame (each answered by MSG_ACK). */
void nav_app_poll_commands(struct nav_app *app);

/* Main-loop body: master routine if due, then commands. */
void nav_app_step(struct nav_app *app);

/* True when the main loop has something to do (called with interrupts disabled). */
bool nav_app_has_work(const struct nav_app *app);

uint16_t nav_app_rate_hz(const struct nav_app *app);

/* Execute one command frame (id 0x10..0x13) and send its MSG_ACK. */
void nav_app_command(struct nav_app *app, uint16_t id, const uint8_t *data, uint8_t len);

#endif
