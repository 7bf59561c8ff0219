/*
 * boot_hal.h - the flash access the portable bootloader needs, besides hal.h (CAN send,
 * EEPROM, watchdog). AVR: SPM from the boot section (src/hal/avr/boot_flash_avr.c); host: a
 * byte array, optionally backed by a file (src/hal/host/hal_host.c).
 */
#ifndef ROVNAV_BOOT_HAL_H
#define ROVNAV_BOOT_HAL_H

#include <stdbool.h>
#include <stdint.h>

/* Erase and write one BOOT_PAGE_BYTES page at byte address `addr` (a multiple of the page). */
void bhal_flash_write_page(uint32_t addr, const uint8_t *page);
uint8_t bhal_flash_read(uint32_t addr);
/* True when an application is in flash although no EEPROM record says so (put in by JTAG, or
 * compiled into the simulator). */
bool bhal_app_present(void);

#endif
