/*
 * hal_bench.c - hal.h for timing the application on an AVR core under simavr (atmega128: the
 * AT90CAN32's core, without the CAN controller). Each peripheral call takes the CPU cycles it
 * takes on the AT90CAN32 at 16 MHz:
 *   SPI 16-bit transfer at F_CPU/16: 2 x 8 x 16 = 256 cycles, plus the IMU's 9 us stall (144);
 *   ADC: 13 ADC clocks x 128 = 1664 cycles from hal_adc_start() (overlaps the SPI reads);
 *   CAN: loading a MOb (id, DLC, up to 8 data bytes through CANMSG) ~ one store per byte.
 * Timer1 runs free at F_CPU as the cycle counter.
 */
#include <avr/interrupt.h>
#include <avr/io.h>

#include "../hal.h"

#define SPI_TRANSFER_CYCLES (256u + 144u)
#define ADC_CONVERSION_CYCLES 1664u

static volatile uint8_t can_mob[16];
static volatile uint8_t uart_sink;
static uint16_t adc_started_at;
static uint8_t eeprom_image[16];

hal_irq_state_t hal_irq_save(void)
{
    hal_irq_state_t s = SREG;
    cli();
    return s;
}

void hal_irq_restore(hal_irq_state_t state) { SREG = state; }
void hal_sleep_until_interrupt(void) { sei(); }

uint16_t hal_spi_transfer16(uint16_t out)
{
    __builtin_avr_delay_cycles(SPI_TRANSFER_CYCLES);
    return (uint16_t)(0x8000u | (out ^ 0x1234u)); /* ND set, value varying with the address */
}

void hal_adc_start(uint8_t channel)
{
    (void)channel;
    adc_started_at = TCNT1;
}

uint16_t hal_adc_wait(void)
{
    while ((uint16_t)(TCNT1 - adc_started_at) < ADC_CONVERSION_CYCLES) {
    }
    return 512;
}

bool hal_can_send(uint16_t id, const uint8_t *data, uint8_t len)
{
    can_mob[0] = (uint8_t)(id >> 3);
    can_mob[1] = (uint8_t)(id << 5);
    for (uint8_t i = 0; i < len; i++) can_mob[2u + i] = data[i];
    can_mob[15] = len;
    return true;
}

bool hal_compass_write(const uint8_t *data, uint8_t len)
{
    for (uint8_t i = 0; i < len; i++) uart_sink = data[i];
    return true;
}

void hal_debug_write(const char *text) { (void)text; }
void hal_led_set(uint8_t index, bool on) { (void)index; (void)on; }
uint8_t hal_reset_cause(void) { return HAL_RESET_POWER_ON; }
void hal_watchdog_reset(void) {}
uint8_t hal_eeprom_read(uint16_t addr) { return eeprom_image[addr & 15u]; }
void hal_eeprom_update(uint16_t addr, uint8_t value) { eeprom_image[addr & 15u] = value; }
