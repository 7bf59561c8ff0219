/*
 * bootproto.h - the CAN programming protocol of the bootloader (firmware/bootloader.dbc),
 * portable: flash through boot_hal.h, CAN and EEPROM through hal.h.
 *
 *   surface                         module (programming mode)
 *                                   BL_STATUS READY (on entry, then every second while idle)
 *   BL_START size, crc32      ->    BL_STATUS OK, value = pages   (stored image invalidated)
 *   BL_DATA x up to 32        ->    (buffered, no answer)
 *   BL_COMMIT page, crc32     ->    BL_STATUS OK, value = page    (erase, write, read back)
 *   ... every page ...
 *   BL_VERIFY                 ->    BL_STATUS OK, value = crc32   (EEPROM record, reset to app)
 */
#ifndef ROVNAV_BOOTPROTO_H
#define ROVNAV_BOOTPROTO_H

#include <stdbool.h>
#include <stdint.h>

#include "bootflow.h"

enum bl_status {
    BL_OK = 0,
    BL_READY = 1,
    BL_TOO_LARGE = 2,
    BL_BAD_STATE = 3,
    BL_BAD_LENGTH = 4,
    BL_PAGE_CRC = 5,
    BL_BAD_PAGE = 6,
    BL_OVERFLOW = 7,
    BL_PROGRAM_FAILED = 8,
    BL_VERIFY_FAILED = 9,
    BL_NO_APP = 10,
};

#define BL_READY_COMMAND 15u
#define BL_READY_PERIOD_MS 1000u
#define BL_IDLE_TIMEOUT_MS 3000u   /* no BL_START for this long: back to a valid application */
#define BL_STALL_TIMEOUT_MS 10000u /* silence in the middle of an image: start over */

enum bl_event { BL_STAY = 0, BL_RUN_APP = 1 };

struct bl {
    uint8_t receiving;   /* a BL_START was accepted */
    bool app_valid;      /* stored image valid (checked on entry, cleared by BL_START) */
    bool overflow;       /* more than a page of BL_DATA since the last commit */
    uint16_t fill;       /* bytes in page[] */
    uint16_t next_page;
    uint32_t image_size;
    uint32_t image_crc;
    uint16_t idle_ms;
    uint16_t ready_ms;
    uint8_t page[BOOT_PAGE_BYTES];
};

/* Enter programming mode: reset the state and announce READY. */
void bl_init(struct bl *b);
/* One received frame; BL_RUN_APP when the caller must reset into the application. */
enum bl_event bl_on_frame(struct bl *b, uint16_t id, const uint8_t *data, uint8_t len);
/* Time passing without frames; BL_RUN_APP on the idle timeout with a valid application. */
enum bl_event bl_elapsed_ms(struct bl *b, uint16_t ms);

/* Is the stored application image valid (EEPROM record and flash CRC)? */
bool bl_app_valid(void);

#endif
