/*
 * main_avr.c - the application's entry point and interrupt vectors on the AT90CAN32: owns the
 * one nav_app instance and forwards each interrupt to it (thesis 5.2.2).
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>
#include <util/delay.h>

#include "../../app/nav_app.h"
#include "../hal.h"
#include "avr_can.h"
#include "hal_avr.h"

static struct nav_app app;

ISR(TIMER0_COMP_vect)
{
    nav_app_on_tick(&app);
}

ISR(USART1_RX_vect)
{
    uint8_t status = UCSR1A;
    uint8_t byte = UDR1;
    if (status & ((1 << FE1) | (1 << DOR1))) {
        byte = 0xFF; /* framing error or overrun: feed a byte the parser rejects */
    }
    nav_app_on_compass_byte(&app, byte);
}

ISR(CANIT_vect)
{
    uint16_t id;
    uint8_t data[8];
    uint8_t len;
    while (avr_can_receive(&id, data, &len)) {
        nav_app_on_can_frame(&app, id, data, len);
    }
}

static uint8_t take_reset_cause(void)
{
    uint8_t cause;
    if (GPIOR1 == AVR_CAUSE_MARKER) {
        cause = GPIOR0; /* started by the bootloader */
        GPIOR1 = 0;
    } else {
        cause = MCUSR; /* programmed without the bootloader (JTAG) */
    }
    MCUSR = 0;
    wdt_disable();
    return cause & 0x1Fu;
}

int main(void)
{
    uint8_t cause = take_reset_cause();
    hal_avr_init(cause);
    _delay_ms(200); /* ADIS16354 power-on start-up time before the first SPI access */
    nav_app_init(&app, cause);
    sei();
    for (;;) {
        nav_app_step(&app);
        hal_irq_state_t s = hal_irq_save();
        if (!nav_app_has_work(&app)) {
            hal_sleep_until_interrupt();
        }
        hal_irq_restore(s);
    }
}
