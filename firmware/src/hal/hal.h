/*
 * hal.h - the only door from the portable application (src/app) to hardware.
 *
 * Implementations: src/hal/avr (the AT90CAN32 on the navigation module), src/hal/host (tests
 * and the simulator, driven by callbacks) and src/hal/simavr (cycle-accurate stand-ins for the
 * peripherals, used to time the master routine on an AVR core under simavr).
 *
 * Units: rates in Hz, addresses in bytes, ADC values in counts (10 bit).
 */
#ifndef ROVNAV_HAL_H
#define ROVNAV_HAL_H

#include <stdbool.h>
#include <stdint.h>

/* The HAL calls nav_app_on_tick() at this rate; the application divides it down to the
 * configured sampling rate (Timer0 on the AVR: CTC, prescaler 8, OCR0A 249 at 16 MHz). */
#define HAL_TICK_HZ 8000u

/* Reset causes, as the AT90CAN32 MCUSR bits (also MSG_HELLO RESET_CAUSE). */
#define HAL_RESET_POWER_ON 0x01u
#define HAL_RESET_EXTERNAL 0x02u
#define HAL_RESET_BROWN_OUT 0x04u
#define HAL_RESET_WATCHDOG 0x08u
#define HAL_RESET_JTAG 0x10u

/* Critical sections: the previous interrupt state is returned and restored, so they nest. */
typedef uint8_t hal_irq_state_t;
hal_irq_state_t hal_irq_save(void);
void hal_irq_restore(hal_irq_state_t state);

/* Sleep until the next interrupt. Call with interrupts disabled (inside hal_irq_save()) after
 * checking there is no work: the implementation enables interrupts and sleeps atomically, so a
 * wake-up between the check and the sleep is not lost. Returns with interrupts enabled. */
void hal_sleep_until_interrupt(void);

/* One 16-bit SPI transfer to the IMU, mode 3 (CPOL 1, CPHA 1), MSB first, chip select held
 * low for both bytes. Returns the word shifted in. Includes the IMU's stall time. */
uint16_t hal_spi_transfer16(uint16_t out);

/* ADC: single conversion on `channel`, internal 2.56 V reference, clock F_CPU/128. */
void hal_adc_start(uint8_t channel);
/* Wait for the conversion started by hal_adc_start() and return it (0..1023). */
uint16_t hal_adc_wait(void);

/* Queue one CAN 2.0A data frame (id 0..0x7FF, len 0..8). False when no transmit buffer is
 * free; the frame is then dropped by the caller (counted), never waited for. */
bool hal_can_send(uint16_t id, const uint8_t *data, uint8_t len);

/* Queue bytes for the compass UART (UART1, 19200 8N1). All or nothing: false, and nothing is
 * queued, when the transmit buffer cannot take `len` bytes. */
bool hal_compass_write(const uint8_t *data, uint8_t len);

/* Debug text on UART0 (may drop when busy). */
void hal_debug_write(const char *text);

/* Set the status LED `index` (0 or 1). */
void hal_led_set(uint8_t index, bool on);

/* The reset cause (HAL_RESET_* bits) of the current run. */
uint8_t hal_reset_cause(void);

/* Reset the MCU through the watchdog after frames already queued have left. On the AVR it
 * does not return; on the host it records the request and returns, and the caller returns. */
void hal_watchdog_reset(void);

/* EEPROM (1 KiB on the AT90CAN32). update writes only when the byte differs (wear). */
uint8_t hal_eeprom_read(uint16_t addr);
void hal_eeprom_update(uint16_t addr, uint8_t value);

#endif
