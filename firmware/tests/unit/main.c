/* main.c - runs every unit-test group; prints "DONE <failures>" last. */
#include <stdio.h>

#include "tinytest.h"

uint16_t tt_failures;
uint16_t tt_checks;
const char *tt_current;

static void put_number(int32_t v)
{
    char buf[12];
    uint8_t n = 0;
    uint32_t u = (uint32_t)(v < 0 ? -v : v);
    do {
        buf[n++] = (char)('0' + u % 10u);
        u /= 10u;
    } while (u);
    if (v < 0) buf[n++] = '-';
    char out[13];
    for (uint8_t i = 0; i < n; i++) out[i] = buf[n - 1 - i];
    out[n] = 0;
    tt_out(out);
}

void tt_fail_line(const char *test, uint16_t line, int32_t got, int32_t want)
{
    tt_failures++;
    tt_out("FAIL ");
    tt_out(test);
    tt_out(" line ");
    put_number(line);
    tt_out(" got ");
    put_number(got);
    tt_out(" want ");
    put_number(want);
    tt_out("\n");
}

void tt_run(const char *name, void (*fn)(void))
{
    uint16_t before = tt_failures;
    tt_current = name;
    fn();
    if (tt_failures == before) {
        tt_out("PASS ");
        tt_out(name);
        tt_out("\n");
    }
}

void test_adis_all(void);
void test_compass_all(void);
void test_ratediv_all(void);
void test_app_all(void);
#ifdef TT_HOST_ONLY_TESTS
void test_boot_all(void);
#endif

#ifndef TT_AVR
void tt_out(const char *text) { fputs(text, stdout); }
#endif

int main(void)
{
    test_adis_all();
    test_compass_all();
    test_ratediv_all();
    test_app_all();
#ifdef TT_HOST_ONLY_TESTS
    test_boot_all();
#endif
    tt_out("DONE ");
    put_number(tt_failures);
    tt_out(" checks ");
    put_number(tt_checks);
    tt_out("\n");
#ifdef TT_AVR
    for (;;) {
        __asm__ volatile("cli\n\tsleep"); /* simavr ends the run: sleeping with interrupts off */
    }
#endif
    return tt_failures ? 1 : 0;
}
