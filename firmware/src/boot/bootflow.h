/*
 * bootflow.h - the start-up decision shared by the bootloader and the application (thesis
 * 5.2, figure 5.12), and the EEPROM layout they share.
 *
 * The MCU always starts in the bootloader (BOOTRST programmed). It runs the application after
 * a power-on reset, or when the EEPROM flag says the bootloader itself just finished; any
 * other reset (the watchdog reset of MSG_RESET, the reset button, brown-out) with the flag
 * "application ran" enters programming mode. An application image that fails its CRC check
 * never runs. The application rewrites the flag to "application ran" when it starts.
 */
#ifndef ROVNAV_BOOTFLOW_H
#define ROVNAV_BOOTFLOW_H

#include <stdbool.h>
#include <stdint.h>

/* EEPROM layout (bytes) */
#define BOOT_EE_FLAG 0x000u       /* one byte, values below */
#define BOOT_EE_APP_SIZE 0x001u   /* uint32 LE: bytes of the programmed image; 0 = invalidated,
                                     0xFFFFFFFF = no record (image put in by JTAG) */
#define BOOT_EE_APP_CRC 0x005u    /* uint32 LE: CRC-32 (IEEE) of those bytes */

#define BOOT_FLAG_APP_RAN 0xA1u
#define BOOT_FLAG_FROM_BOOTLOADER 0xB1u

#define BOOT_APP_MAX_BYTES 28672u /* 28 KiB application section; the 4 KiB boot section follows */
#define BOOT_PAGE_BYTES 256u      /* AT90CAN32 SPM page: 128 words */

enum boot_action { BOOT_RUN_APP = 0, BOOT_PROGRAM = 1 };

/* The start-up decision: reset cause (HAL_RESET_* bits), the EEPROM flag, image validity. */
enum boot_action boot_decide(uint8_t reset_cause, uint8_t flag, bool app_valid);

/* CRC-32 (IEEE 802.3, as zlib.crc32): start with crc32_init(), feed, then crc32_final(). */
uint32_t crc32_init(void);
uint32_t crc32_update(uint32_t crc, const uint8_t *data, uint16_t len);
uint32_t crc32_update_byte(uint32_t crc, uint8_t byte);
uint32_t crc32_final(uint32_t crc);

uint32_t boot_read_u32(const uint8_t *p);
void boot_write_u32(uint8_t *p, uint32_t value);

#endif
