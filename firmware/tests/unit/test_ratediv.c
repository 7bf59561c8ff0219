/* test_ratediv.c - every rate exact on average, with at most one tick of jitter. */
#include "../../src/app/ratediv.h"
#include "../../src/hal/hal.h"
#include "tinytest.h"

static uint16_t runs_in_one_second(uint16_t rate, uint16_t *max_gap)
{
    struct ratediv r;
    ratediv_init(&r, HAL_TICK_HZ, rate);
    uint16_t runs = 0, last = 0, gap = 0;
    for (uint16_t t = 1; t <= HAL_TICK_HZ; t++) {
        if (ratediv_tick(&r)) {
            if (runs > 0 && t - last > gap) gap = (uint16_t)(t - last);
            last = t;
            runs++;
        }
    }
    *max_gap = gap;
    return runs;
}

static void exact_rates(void)
{
    uint16_t gap;
    TT_EQ(runs_in_one_second(1, &gap), 1);
    TT_EQ(runs_in_one_second(100, &gap), 100);
    TT_EQ(gap, 80);
    TT_EQ(runs_in_one_second(905, &gap), 905);
    TT_TRUE(gap <= 9); /* 8000/905 = 8.84 ticks */
    TT_EQ(runs_in_one_second(333, &gap), 333);
}

static void change_restarts_phase(void)
{
    struct ratediv r;
    ratediv_init(&r, HAL_TICK_HZ, 905);
    for (uint8_t i = 0; i < 5; i++) (void)ratediv_tick(&r);
    ratediv_set(&r, 1);
    uint16_t first = 0;
    for (uint16_t t = 1; t <= HAL_TICK_HZ && !first; t++) {
        if (ratediv_tick(&r)) first = t;
    }
    TT_EQ(first, HAL_TICK_HZ); /* a whole period after the change */
}

void test_ratediv_all(void);
void test_ratediv_all(void)
{
    TT_RUN(exact_rates);
    TT_RUN(change_restarts_phase);
}
