/*
 * tinytest.h - a minimal unit-test framework that runs on the host and on an AVR core under
 * simavr (where RAM is short, so failure reports carry the line, not the expression text).
 */
#ifndef TINYTEST_H
#define TINYTEST_H

#include <stdint.h>

extern uint16_t tt_failures;
extern uint16_t tt_checks;
void tt_out(const char *text); /* host: stdout; AVR: UART0 */
void tt_fail_line(const char *test, uint16_t line, int32_t got, int32_t want);
void tt_run(const char *name, void (*fn)(void));
extern const char *tt_current;

#define TT_EQ(got, want)                                                          \
    do {                                                                          \
        int32_t tt_g_ = (int32_t)(got), tt_w_ = (int32_t)(want);                  \
        tt_checks++;                                                              \
        if (tt_g_ != tt_w_) {                                                     \
            tt_fail_line(tt_current, __LINE__, tt_g_, tt_w_);                     \
            return;                                                               \
        }                                                                         \
    } while (0)
#define TT_TRUE(cond) TT_EQ(!!(cond), 1)
#define TT_RUN(fn) tt_run(#fn, fn)

#endif
