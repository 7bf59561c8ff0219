/*
 * ratediv.h - divide the HAL's fixed tick (HAL_TICK_HZ) down to any sampling rate in Hz.
 *
 * Timer0 is 8 bit, so it cannot time 1 Hz directly, and a prescaler/compare pair only hits a
 * few rates exactly. A phase accumulator gives every integer rate exactly on average, with a
 * jitter of one tick (125 us at 8 kHz).
 */
#ifndef ROVNAV_RATEDIV_H
#define ROVNAV_RATEDIV_H

#include <stdbool.h>
#include <stdint.h>

struct ratediv {
    uint16_t rate_hz;
    uint16_t tick_hz;
    uint16_t phase;
};

void ratediv_init(struct ratediv *r, uint16_t tick_hz, uint16_t rate_hz);
/* Change the rate (1..tick_hz); the phase restarts so the next run is a full period away. */
void ratediv_set(struct ratediv *r, uint16_t rate_hz);
/* Advance one tick; true when the routine is due. */
bool ratediv_tick(struct ratediv *r);

#endif
