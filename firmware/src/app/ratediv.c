/* ratediv.c - phase-accumulator rate divider (see ratediv.h). */
#include "ratediv.h"

void ratediv_init(struct ratediv *r, uint16_t tick_hz, uint16_t rate_hz)
{
    r->tick_hz = tick_hz;
    ratediv_set(r, rate_hz);
}

void ratediv_set(struct ratediv *r, uint16_t rate_hz)
{
    r->rate_hz = rate_hz;
    r->phase = 0;
}

bool ratediv_tick(struct ratediv *r)
{
    r->phase = (uint16_t)(r->phase + r->rate_hz);
    if (r->phase >= r->tick_hz) {
        r->phase = (uint16_t)(r->phase - r->tick_hz);
        return true;
    }
    return false;
}
