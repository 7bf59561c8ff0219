/*
 * hal_avr.c - hal.h on the AT90CAN32 at 16 MHz.
 *
 * Pins: SPI on PB0 (IMU chip select), PB1 SCK, PB2 MOSI, PB3 MISO; compass on UART1 (PD2 RXD1,
 * PD3 TXD1); debug on UART0 (PE0/PE1); pressure on ADC0 (PF0); LEDs on PA0 and PA1.
 */
#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <avr/wdt.h>
#include <util/delay.h>

#include "../hal.h"
#include "avr_can.h"
#include "hal_avr.h"

#define UART_BAUD 19200ul
#define UBRR_19200 ((F_CPU / (16ul * UART_BAUD)) - 1ul) /* 51: 0.2 % error at 16 MHz */
#define COMPASS_TX_SIZE 32u /* power of two */

/* ADIS16354 stall time between transfers (datasheet t_STALL, 9 us in the fast sample mode) */
#define IMU_STALL_US 9

static volatile uint8_t compass_tx[COMPASS_TX_SIZE];
static volatile uint8_t compass_tx_head, compass_tx_tail;
static uint8_t reset_cause;

void hal_avr_init(uint8_t cause)
{
    reset_cause = cause;

    /* SPI master, mode 3 (CPOL 1, CPHA 1), MSB first, F_CPU/16 = 1 MHz (the IMU allows 2.5 MHz
     * only with the fast sample period; 1 MHz is safe for every SMPL_PRD) */
    DDRB |= (1 << PB0) | (1 << PB1) | (1 << PB2);
    PORTB |= (1 << PB0);
    SPCR = (1 << SPE) | (1 << MSTR) | (1 << CPOL) | (1 << CPHA) | (1 << SPR0);

    /* UART1: compass, 19200 8N1, receive interrupt; UART0: debug, 19200 8N1, transmit only */
    UBRR1H = (uint8_t)(UBRR_19200 >> 8);
    UBRR1L = (uint8_t)UBRR_19200;
    UCSR1C = (1 << UCSZ11) | (1 << UCSZ10);
    UCSR1B = (1 << RXEN1) | (1 << TXEN1) | (1 << RXCIE1);
    UBRR0H = (uint8_t)(UBRR_19200 >> 8);
    UBRR0L = (uint8_t)UBRR_19200;
    UCSR0C = (1 << UCSZ01) | (1 << UCSZ00);
    UCSR0B = (1 << TXEN0);

    /* ADC: internal 2.56 V reference, prescaler 128 -> 125 kHz (50..200 kHz for 10 bits) */
    ADMUX = (1 << REFS1) | (1 << REFS0);
    ADCSRA = (1 << ADEN) | (1 << ADPS2) | (1 << ADPS1) | (1 << ADPS0);

    DDRA |= (1 << PA0) | (1 << PA1);

    avr_can_init(true);

    /* Timer0: CTC, prescaler 8, OCR0A 249 -> 16 MHz / 8 / 250 = 8 kHz = HAL_TICK_HZ */
    OCR0A = (uint8_t)(F_CPU / 8ul / HAL_TICK_HZ - 1ul);
    TCCR0A = (1 << WGM01) | (1 << CS01);
    TIMSK0 = (1 << OCIE0A);

    set_sleep_mode(SLEEP_MODE_IDLE); /* idle keeps the timer, UART, SPI and CAN running */
}

hal_irq_state_t hal_irq_save(void)
{
    hal_irq_state_t s = SREG;
    cli();
    return s;
}

void hal_irq_restore(hal_irq_state_t state)
{
    SREG = state;
}

void hal_sleep_until_interrupt(void)
{
    sleep_enable();
    sei(); /* the instruction after SEI always runs, so no interrupt slips in before SLEEP */
    sleep_cpu();
    sleep_disable();
}

uint16_t hal_spi_transfer16(uint16_t out)
{
    PORTB &= (uint8_t)~(1 << PB0);
    SPDR = (uint8_t)(out >> 8); /* the IMU is big-endian: high byte first (thesis 5.2.2) */
    while (!(SPSR & (1 << SPIF))) {
    }
    uint8_t high = SPDR;
    SPDR = (uint8_t)out;
    while (!(SPSR & (1 << SPIF))) {
    }
    uint8_t low = SPDR;
    PORTB |= (1 << PB0);
    _delay_us(IMU_STALL_US);
    return (uint16_t)(((uint16_t)high << 8) | low);
}

void hal_adc_start(uint8_t channel)
{
    ADMUX = (uint8_t)((1 << REFS1) | (1 << REFS0) | (channel & 0x07u));
    ADCSRA |= (1 << ADSC);
}

uint16_t hal_adc_wait(void)
{
    while (ADCSRA & (1 << ADSC)) {
    }
    /* AT90CAN32 datasheet, "ADC Data Register": ADCL must be read first. Reading ADCL locks
     * the data registers (a finished conversion cannot overwrite them) and reading ADCH
     * unlocks them, so low-then-high gives both bytes of one conversion. (Thesis 5.2.2 says
     * high byte first; that order would read ADCH unlocked and could mix two conversions.) */
    uint8_t low = ADCL;
    uint8_t high = ADCH;
    return (uint16_t)(((uint16_t)high << 8) | low);
}

bool hal_can_send(uint16_t id, const uint8_t *data, uint8_t len)
{
    return avr_can_send(id, data, len);
}

bool hal_compass_write(const uint8_t *data, uint8_t len)
{
    uint8_t sreg = SREG;
    cli();
    uint8_t used = (uint8_t)((compass_tx_head - compass_tx_tail) & (COMPASS_TX_SIZE - 1u));
    bool fits = (uint8_t)(COMPASS_TX_SIZE - 1u - used) >= len;
    if (fits) {
        for (uint8_t i = 0; i < len; i++) {
            compass_tx[compass_tx_head] = data[i];
            compass_tx_head = (uint8_t)((compass_tx_head + 1u) & (COMPASS_TX_SIZE - 1u));
        }
        UCSR1B |= (1 << UDRIE1);
    }
    SREG = sreg;
    return fits;
}

ISR(USART1_UDRE_vect)
{
    if (compass_tx_tail == compass_tx_head) {
        UCSR1B &= (uint8_t)~(1 << UDRIE1);
        return;
    }
    UDR1 = compass_tx[compass_tx_tail];
    compass_tx_tail = (uint8_t)((compass_tx_tail + 1u) & (COMPASS_TX_SIZE - 1u));
}

void hal_debug_write(const char *text)
{
    /* polled and bounded: debug text must not hold up the master routine for long */
    for (uint8_t n = 0; *text && n < 64; n++, text++) {
        while (!(UCSR0A & (1 << UDRE0))) {
        }
        UDR0 = (uint8_t)*text;
    }
}

void hal_led_set(uint8_t index, bool on)
{
    uint8_t bit = (uint8_t)(1u << (index ? PA1 : PA0));
    if (on) {
        PORTA |= bit;
    } else {
        PORTA &= (uint8_t)~bit;
    }
}

uint8_t hal_reset_cause(void)
{
    return reset_cause;
}

void hal_watchdog_reset(void)
{
    /* let the MSG_ACK leave first: 3 frames take ~1.2 ms at 250 kbit/s; give up after 20 ms
     * (no bus, no acknowledgement) */
    for (uint8_t i = 0; i < 200 && avr_can_tx_pending(); i++) {
        _delay_us(100);
    }
    cli();
    wdt_enable(WDTO_15MS);
    for (;;) {
    }
}

uint8_t hal_eeprom_read(uint16_t addr)
{
    return eeprom_read_byte((const uint8_t *)(uintptr_t)addr);
}

void hal_eeprom_update(uint16_t addr, uint8_t value)
{
    eeprom_update_byte((uint8_t *)(uintptr_t)addr, value);
}
