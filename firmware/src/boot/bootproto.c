/* bootproto.c - CAN programming protocol and page programming (see bootproto.h). */
#include "bootproto.h"

#include "../gen/bootloader.h"
#include "../hal/hal.h"
#include "boot_hal.h"

#define ID_BASE BOOTLOADER_BL_START_FRAME_ID

static void status(uint8_t code, uint8_t command, uint32_t value)
{
    struct bootloader_bl_status_t msg = {.status = code, .command = command, .value = value};
    uint8_t buf[BOOTLOADER_BL_STATUS_LENGTH];
    if (bootloader_bl_status_pack(buf, &msg, sizeof buf) > 0) {
        (void)hal_can_send(BOOTLOADER_BL_STATUS_FRAME_ID, buf, sizeof buf);
    }
}

static uint32_t eeprom_u32(uint16_t addr)
{
    uint8_t raw[4];
    for (uint8_t i = 0; i < 4; i++) raw[i] = hal_eeprom_read((uint16_t)(addr + i));
    return boot_read_u32(raw);
}

static void eeprom_put_u32(uint16_t addr, uint32_t value)
{
    uint8_t raw[4];
    boot_write_u32(raw, value);
    for (uint8_t i = 0; i < 4; i++) hal_eeprom_update((uint16_t)(addr + i), raw[i]);
}

static uint32_t flash_crc(uint32_t size)
{
    uint32_t crc = crc32_init();
    for (uint32_t a = 0; a < size; a++) crc = crc32_update_byte(crc, bhal_flash_read(a));
    return crc32_final(crc);
}

bool bl_app_valid(void)
{
    uint32_t size = eeprom_u32(BOOT_EE_APP_SIZE);
    if (size == 0xFFFFFFFFul) {
        return bhal_app_present();
    }
    if (size == 0 || size > BOOT_APP_MAX_BYTES) {
        return false;
    }
    return flash_crc(size) == eeprom_u32(BOOT_EE_APP_CRC);
}

void bl_init(struct bl *b)
{
    b->receiving = 0;
    b->overflow = false;
    b->fill = 0;
    b->next_page = 0;
    b->idle_ms = 0;
    b->ready_ms = 0;
    b->app_valid = bl_app_valid(); /* once: a CRC over 28 KiB takes ~0.15 s on the AVR */
    status(BL_READY, BL_READY_COMMAND, BOOT_APP_MAX_BYTES);
}

static uint16_t page_bytes_expected(const struct bl *b)
{
    uint32_t start = (uint32_t)b->next_page * BOOT_PAGE_BYTES;
    uint32_t left = b->image_size > start ? b->image_size - start : 0;
    return (uint16_t)(left < BOOT_PAGE_BYTES ? left : BOOT_PAGE_BYTES);
}

static void on_start(struct bl *b, const uint8_t *data, uint8_t len)
{
    struct bootloader_bl_start_t m;
    if (len != BOOTLOADER_BL_START_LENGTH || bootloader_bl_start_unpack(&m, data, len) != 0) {
        status(BL_BAD_LENGTH, 0, len);
        return;
    }
    if (m.image_size == 0 || m.image_size > BOOT_APP_MAX_BYTES) {
        status(BL_TOO_LARGE, 0, BOOT_APP_MAX_BYTES);
        return;
    }
    /* from here until BL_VERIFY succeeds the flash holds a partial image: never run it */
    eeprom_put_u32(BOOT_EE_APP_SIZE, 0);
    b->app_valid = false;
    b->receiving = 1;
    b->image_size = m.image_size;
    b->image_crc = m.image_crc;
    b->next_page = 0;
    b->fill = 0;
    b->overflow = false;
    status(BL_OK, 0, (m.image_size + BOOT_PAGE_BYTES - 1u) / BOOT_PAGE_BYTES);
}

static void on_data(struct bl *b, const uint8_t *data, uint8_t len)
{
    if (!b->receiving) return; /* answered by the next commit's BAD_STATE */
    if (len > 8u || (uint16_t)(b->fill + len) > BOOT_PAGE_BYTES) {
        b->overflow = true;
        return;
    }
    for (uint8_t i = 0; i < len; i++) b->page[b->fill + i] = data[i];
    b->fill = (uint16_t)(b->fill + len);
}

static uint8_t commit(struct bl *b, const struct bootloader_bl_commit_t *m)
{
    if (!b->receiving) return BL_BAD_STATE;
    if (m->page != b->next_page) return BL_BAD_PAGE;
    if (b->overflow) return BL_OVERFLOW;
    if (b->fill != page_bytes_expected(b) || b->fill == 0) return BL_BAD_LENGTH;
    uint32_t crc = crc32_final(crc32_update(crc32_init(), b->page, b->fill));
    if (crc != m->page_crc) return BL_PAGE_CRC;
    for (uint16_t i = b->fill; i < BOOT_PAGE_BYTES; i++) b->page[i] = 0xFF;
    uint32_t addr = (uint32_t)m->page * BOOT_PAGE_BYTES;
    bhal_flash_write_page(addr, b->page);
    for (uint16_t i = 0; i < BOOT_PAGE_BYTES; i++) {
        if (bhal_flash_read(addr + i) != b->page[i]) return BL_PROGRAM_FAILED;
    }
    b->next_page++;
    return BL_OK;
}

static void on_commit(struct bl *b, const uint8_t *data, uint8_t len)
{
    struct bootloader_bl_commit_t m;
    uint8_t command = (uint8_t)(BOOTLOADER_BL_COMMIT_FRAME_ID - ID_BASE);
    if (len != BOOTLOADER_BL_COMMIT_LENGTH || bootloader_bl_commit_unpack(&m, data, len) != 0) {
        status(BL_BAD_LENGTH, command, len);
    } else {
        uint8_t result = commit(b, &m);
        status(result, command, result == BL_BAD_PAGE ? b->next_page : m.page);
    }
    b->fill = 0; /* after any commit, good or bad, the next page (or a resend) starts afresh */
    b->overflow = false;
}

static enum bl_event on_verify(struct bl *b)
{
    uint8_t command = (uint8_t)(BOOTLOADER_BL_VERIFY_FRAME_ID - ID_BASE);
    if (!b->receiving || (uint32_t)b->next_page * BOOT_PAGE_BYTES < b->image_size) {
        status(BL_BAD_STATE, command, b->next_page);
        return BL_STAY;
    }
    uint32_t crc = flash_crc(b->image_size);
    if (crc != b->image_crc) {
        b->receiving = 0;
        status(BL_VERIFY_FAILED, command, crc);
        return BL_STAY;
    }
    eeprom_put_u32(BOOT_EE_APP_CRC, crc);
    eeprom_put_u32(BOOT_EE_APP_SIZE, b->image_size);
    hal_eeprom_update(BOOT_EE_FLAG, BOOT_FLAG_FROM_BOOTLOADER);
    status(BL_OK, command, crc);
    return BL_RUN_APP;
}

static enum bl_event leave(struct bl *b, uint8_t command)
{
    if (!b->app_valid) {
        status(BL_NO_APP, command, 0);
        return BL_STAY;
    }
    hal_eeprom_update(BOOT_EE_FLAG, BOOT_FLAG_FROM_BOOTLOADER);
    status(BL_OK, command, 0);
    return BL_RUN_APP;
}

enum bl_event bl_on_frame(struct bl *b, uint16_t id, const uint8_t *data, uint8_t len)
{
    if (id < ID_BASE || id > ID_BASE + 0x0Fu) {
        return BL_STAY; /* not for the bootloader (the surface may still send commands) */
    }
    b->idle_ms = 0;
    switch (id) {
    case BOOTLOADER_BL_START_FRAME_ID:
        on_start(b, data, len);
        break;
    case BOOTLOADER_BL_DATA_FRAME_ID:
        on_data(b, data, len);
        break;
    case BOOTLOADER_BL_COMMIT_FRAME_ID:
        on_commit(b, data, len);
        break;
    case BOOTLOADER_BL_VERIFY_FRAME_ID:
        return on_verify(b);
    case BOOTLOADER_BL_EXIT_FRAME_ID:
        return leave(b, (uint8_t)(id - ID_BASE));
    default:
        break;
    }
    return BL_STAY;
}

enum bl_event bl_elapsed_ms(struct bl *b, uint16_t ms)
{
    b->idle_ms = (uint16_t)(b->idle_ms > 0xFFFFu - ms ? 0xFFFFu : b->idle_ms + ms);
    if (b->receiving) {
        if (b->idle_ms >= BL_STALL_TIMEOUT_MS) {
            b->receiving = 0; /* the surface went away mid-image; the image stays invalid */
            b->idle_ms = 0;
        }
        return BL_STAY;
    }
    if (b->idle_ms >= BL_IDLE_TIMEOUT_MS && b->app_valid) {
        hal_eeprom_update(BOOT_EE_FLAG, BOOT_FLAG_FROM_BOOTLOADER);
        return BL_RUN_APP;
    }
    b->ready_ms = (uint16_t)(b->ready_ms + ms);
    if (b->ready_ms >= BL_READY_PERIOD_MS) {
        b->ready_ms = 0;
        status(BL_READY, BL_READY_COMMAND, BOOT_APP_MAX_BYTES);
    }
    return BL_STAY;
}
