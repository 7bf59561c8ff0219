/* uart_out.c - test/benchmark output on UART0 of the simulated AVR (simavr prints it). */
#include <avr/io.h>

void tt_out(const char *text);

void tt_out(const char *text)
{
    static uint8_t ready;
    if (!ready) {
        UBRR0L = 8; /* any rate: simavr does not time the UART for the console */
        UCSR0B = (1 << TXEN0);
        ready = 1;
    }
    for (; *text; text++) {
        while (!(UCSR0A & (1 << UDRE0))) {
        }
        UDR0 = (uint8_t)*text;
    }
}
