/* hal_avr.h - set-up of the AVR HAL, called once by main_avr.c. */
#ifndef ROVNAV_HAL_AVR_H
#define ROVNAV_HAL_AVR_H

#include <stdint.h>

/* Bootloader -> application hand-over of the reset cause: the bootloader clears MCUSR (it must,
 * to stop the watchdog) and leaves the cause in GPIOR0 with this marker in GPIOR1. */
#define AVR_CAUSE_MARKER 0xB7u

/* Configure SPI, UARTs, ADC, CAN, Timer0 and sleep mode. Interrupts stay off. */
void hal_avr_init(uint8_t reset_cause);

#endif
