/*
 * bench_main.c - cycle counts of the application on an AVR core (simavr), printed on UART0 as
 * "BENCH <name> <cycles>". Worst case of the master routine at the highest rate, 905 Hz:
 * the routine itself plus the interrupts that can land inside one period (8000/905 -> 9 timer
 * ticks, 19200 baud -> at most 3 compass bytes, 2 command frames).
 */
#include <avr/io.h>

#include "../../src/app/nav_app.h"
#include "../../src/gen/navmodule.h"

void tt_out(const char *text);

static struct nav_app app;

static void put_number(const char *name, uint32_t value)
{
    char digits[11];
    uint8_t n = 0;
    do {
        digits[n++] = (char)('0' + value % 10u);
        value /= 10u;
    } while (value);
    char out[12];
    for (uint8_t i = 0; i < n; i++) out[i] = digits[n - 1 - i];
    out[n] = 0;
    tt_out("BENCH ");
    tt_out(name);
    tt_out(" ");
    tt_out(out);
    tt_out("\n");
}

#define MEASURE(max_var, code)                         \
    do {                                               \
        uint16_t t0_ = TCNT1;                          \
        code;                                          \
        uint16_t dt_ = (uint16_t)(TCNT1 - t0_);        \
        if (dt_ > (max_var)) (max_var) = dt_;          \
    } while (0)

int main(void)
{
    TCCR1B = (1 << CS10); /* Timer1 free-running at F_CPU: the cycle counter */
    nav_app_init(&app, 1);
    const uint8_t rate[3] = {1, 0x89, 0x03}; /* 905 Hz */
    uint16_t command_max = 0;
    MEASURE(command_max, nav_app_command(&app, NAVMODULE_MSG_CONFIG_SAMPLING_FRAME_ID, rate, 3));

    static const char sentence[] = "$C106.3P-15.6R46.0T20.4*0A\r\n";
    uint16_t master_max = 0, byte_max = 0, tick_max = 0, rx_max = 0;
    for (uint8_t run = 0; run < 32; run++) {
        for (const char *p = sentence; *p; p++) {
            MEASURE(byte_max, nav_app_on_compass_byte(&app, (uint8_t)*p));
        }
        for (uint8_t t = 0; t < 9; t++) MEASURE(tick_max, nav_app_on_tick(&app));
        MEASURE(rx_max, nav_app_on_can_frame(&app, NAVMODULE_MSG_CONFIG_SAMPLING_FRAME_ID, rate, 3));
        MEASURE(master_max, nav_app_master(&app));
        nav_app_poll_commands(&app);
    }
    /* about 30 cycles of interrupt entry and exit around each handler */
    const uint16_t isr_overhead = 30;
    uint32_t with_irqs = (uint32_t)master_max + 9u * (tick_max + isr_overhead) +
                         3u * (byte_max + isr_overhead) + 2u * (rx_max + isr_overhead);
    put_number("master_routine", master_max);
    put_number("master_with_interrupts", with_irqs);
    put_number("timer_tick_isr", tick_max);
    put_number("compass_byte_isr", byte_max);
    put_number("can_rx_isr", rx_max);
    put_number("command_config_sampling", command_max);
    tt_out("DONE 0\n");
    for (;;) {
        __asm__ volatile("cli\n\tsleep");
    }
}
