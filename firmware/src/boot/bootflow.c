/* bootflow.c - start-up decision and CRC-32 (see bootflow.h). */
#include "bootflow.h"

#include "../hal/hal.h"

enum boot_action boot_decide(uint8_t reset_cause, uint8_t flag, bool app_valid)
{
    if (!app_valid) {
        return BOOT_PROGRAM;
    }
    if ((reset_cause & HAL_RESET_POWER_ON) || flag == BOOT_FLAG_FROM_BOOTLOADER) {
        return BOOT_RUN_APP;
    }
    return BOOT_PROGRAM;
}

uint32_t crc32_init(void)
{
    return 0xFFFFFFFFul;
}

uint32_t crc32_update_byte(uint32_t crc, uint8_t byte)
{
    /* bitwise: no 1 KiB table, which would not fit the 4 KiB boot section comfortably */
    crc ^= byte;
    for (uint8_t k = 0; k < 8; k++) {
        crc = (crc & 1u) ? (crc >> 1) ^ 0xEDB88320ul : crc >> 1;
    }
    return crc;
}

uint32_t crc32_update(uint32_t crc, const uint8_t *data, uint16_t len)
{
    for (uint16_t i = 0; i < len; i++) {
        crc = crc32_update_byte(crc, data[i]);
    }
    return crc;
}

uint32_t crc32_final(uint32_t crc)
{
    return crc ^ 0xFFFFFFFFul;
}

uint32_t boot_read_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

void boot_write_u32(uint8_t *p, uint32_t value)
{
    p[0] = (uint8_t)value;
    p[1] = (uint8_t)(value >> 8);
    p[2] = (uint8_t)(value >> 16);
    p[3] = (uint8_t)(value >> 24);
}
