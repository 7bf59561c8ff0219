/* test_boot.c - boot flow, CRC-32 and the CAN programming protocol against a simulated flash. */
#include <string.h>

#include "../../src/boot/bootproto.h"
#include "../../src/gen/bootloader.h"
#include "../../src/hal/hal.h"
#include "fake_world.h"
#include "tinytest.h"

static struct host_hal hal;
static struct fake_world w;
static struct bl b;
static uint8_t image[1000];

static uint32_t crc_of(const uint8_t *data, uint16_t n)
{
    return crc32_final(crc32_update(crc32_init(), data, n));
}

static struct bootloader_bl_status_t last_status(void)
{
    struct bootloader_bl_status_t s;
    memset(&s, 0xEE, sizeof s);
    const struct fake_frame *f = fake_last(&w, BOOTLOADER_BL_STATUS_FRAME_ID);
    if (f) (void)bootloader_bl_status_unpack(&s, f->data, f->len);
    return s;
}

static enum bl_event send_start(uint32_t size, uint32_t crc)
{
    uint8_t d[8];
    boot_write_u32(d, size);
    boot_write_u32(d + 4, crc);
    return bl_on_frame(&b, BOOTLOADER_BL_START_FRAME_ID, d, 8);
}

static void send_page_data(uint16_t page, uint16_t n)
{
    for (uint16_t off = 0; off < n; off += 8) {
        uint8_t len = (uint8_t)(n - off < 8 ? n - off : 8);
        (void)bl_on_frame(&b, BOOTLOADER_BL_DATA_FRAME_ID, &image[page * 256u + off], len);
    }
}

static enum bl_event send_commit(uint16_t page, uint32_t crc)
{
    uint8_t d[6] = {(uint8_t)page, (uint8_t)(page >> 8)};
    boot_write_u32(d + 2, crc);
    return bl_on_frame(&b, BOOTLOADER_BL_COMMIT_FRAME_ID, d, 6);
}

static uint16_t page_len(uint16_t page)
{
    uint16_t left = (uint16_t)(sizeof image - page * 256u);
    return left < 256 ? left : 256;
}

static void setup(void)
{
    fake_install(&hal, &w);
    hal.app_compiled_in = false;
    for (uint16_t i = 0; i < sizeof image; i++) image[i] = (uint8_t)(i * 7u + 3u);
    bl_init(&b);
}

static void decisions(void)
{
    TT_EQ(boot_decide(HAL_RESET_POWER_ON, BOOT_FLAG_APP_RAN, true), BOOT_RUN_APP);
    TT_EQ(boot_decide(HAL_RESET_WATCHDOG, BOOT_FLAG_FROM_BOOTLOADER, true), BOOT_RUN_APP);
    TT_EQ(boot_decide(HAL_RESET_WATCHDOG, BOOT_FLAG_APP_RAN, true), BOOT_PROGRAM);
    TT_EQ(boot_decide(HAL_RESET_EXTERNAL, 0xFF, true), BOOT_PROGRAM);
    TT_EQ(boot_decide(HAL_RESET_POWER_ON, BOOT_FLAG_FROM_BOOTLOADER, false), BOOT_PROGRAM);
}

static void crc32_reference(void)
{
    TT_EQ(crc_of((const uint8_t *)"123456789", 9), (int32_t)0xCBF43926ul);
}

static void ready_on_entry(void)
{
    setup();
    struct bootloader_bl_status_t s = last_status();
    TT_EQ(s.status, BL_READY);
    TT_EQ(s.value, BOOT_APP_MAX_BYTES);
    TT_TRUE(!b.app_valid); /* erased flash, no record */
}

static void whole_image(void)
{
    setup();
    TT_EQ(send_start(sizeof image, crc_of(image, sizeof image)), BL_STAY);
    TT_EQ(last_status().status, BL_OK);
    TT_EQ(last_status().value, 4); /* pages */
    for (uint16_t p = 0; p < 4; p++) {
        send_page_data(p, page_len(p));
        TT_EQ(send_commit(p, crc_of(&image[p * 256u], page_len(p))), BL_STAY);
        TT_EQ(last_status().status, BL_OK);
        TT_EQ(last_status().value, p);
    }
    TT_EQ(bl_on_frame(&b, BOOTLOADER_BL_VERIFY_FRAME_ID, 0, 0), BL_RUN_APP);
    TT_EQ(last_status().status, BL_OK);
    TT_EQ(memcmp(hal.flash, image, sizeof image), 0);
    TT_EQ(hal.flash[sizeof image], 0xFF); /* the last page padded */
    TT_EQ(hal.eeprom[BOOT_EE_FLAG], BOOT_FLAG_FROM_BOOTLOADER);
    TT_TRUE(bl_app_valid());
    hal.flash[5] ^= 1; /* one flipped bit in flash: the image no longer runs */
    TT_TRUE(!bl_app_valid());
}

static void page_errors_and_resend(void)
{
    setup();
    send_start(sizeof image, crc_of(image, sizeof image));
    send_page_data(0, 256);
    TT_EQ(send_commit(0, crc_of(image, 256) ^ 1u), BL_STAY);
    TT_EQ(last_status().status, BL_PAGE_CRC);
    send_page_data(0, 200); /* a lost frame: too short */
    send_commit(0, crc_of(image, 200));
    TT_EQ(last_status().status, BL_BAD_LENGTH);
    send_page_data(0, 256);
    (void)bl_on_frame(&b, BOOTLOADER_BL_DATA_FRAME_ID, image, 8); /* a duplicate */
    send_commit(0, crc_of(image, 256));
    TT_EQ(last_status().status, BL_OVERFLOW);
    send_page_data(1, 256);
    send_commit(1, crc_of(&image[256], 256));
    TT_EQ(last_status().status, BL_BAD_PAGE);
    TT_EQ(last_status().value, 0); /* the page expected */
    send_page_data(0, 256);
    send_commit(0, crc_of(image, 256));
    TT_EQ(last_status().status, BL_OK);
    TT_EQ(bl_on_frame(&b, BOOTLOADER_BL_VERIFY_FRAME_ID, 0, 0), BL_STAY);
    TT_EQ(last_status().status, BL_BAD_STATE); /* pages missing */
}

static void refused_images(void)
{
    setup();
    send_start(BOOT_APP_MAX_BYTES + 1u, 0);
    TT_EQ(last_status().status, BL_TOO_LARGE);
    send_start(0, 0);
    TT_EQ(last_status().status, BL_TOO_LARGE);
    uint8_t shortframe[4] = {0};
    (void)bl_on_frame(&b, BOOTLOADER_BL_START_FRAME_ID, shortframe, 4);
    TT_EQ(last_status().status, BL_BAD_LENGTH);
    send_page_data(0, 8);
    send_commit(0, 0);
    TT_EQ(last_status().status, BL_BAD_STATE); /* no start yet */
    /* whole image with a wrong overall CRC: every page fine, verify fails, never runs */
    send_start(sizeof image, crc_of(image, sizeof image) ^ 0x80000000ul);
    for (uint16_t p = 0; p < 4; p++) {
        send_page_data(p, page_len(p));
        send_commit(p, crc_of(&image[p * 256u], page_len(p)));
    }
    TT_EQ(bl_on_frame(&b, BOOTLOADER_BL_VERIFY_FRAME_ID, 0, 0), BL_STAY);
    TT_EQ(last_status().status, BL_VERIFY_FAILED);
    TT_TRUE(!bl_app_valid());
    TT_EQ(boot_decide(HAL_RESET_POWER_ON, hal.eeprom[BOOT_EE_FLAG], bl_app_valid()), BOOT_PROGRAM);
    TT_EQ(bl_on_frame(&b, BOOTLOADER_BL_EXIT_FRAME_ID, 0, 0), BL_STAY);
    TT_EQ(last_status().status, BL_NO_APP);
}

static void idle_timeout(void)
{
    setup();
    TT_EQ(bl_elapsed_ms(&b, BL_IDLE_TIMEOUT_MS), BL_STAY); /* no valid application: stay */
    hal.app_compiled_in = true;
    bl_init(&b);
    w.frame_count = 0;
    for (uint16_t t = 0; t < BL_IDLE_TIMEOUT_MS / 100u - 1u; t++) {
        TT_EQ(bl_elapsed_ms(&b, 100), BL_STAY);
    }
    TT_EQ(w.frame_count, 2); /* READY every second */
    TT_EQ(bl_elapsed_ms(&b, 100), BL_RUN_APP);
    TT_EQ(hal.eeprom[BOOT_EE_FLAG], BOOT_FLAG_FROM_BOOTLOADER);
}

void test_boot_all(void);
void test_boot_all(void)
{
    TT_RUN(decisions);
    TT_RUN(crc32_reference);
    TT_RUN(ready_on_entry);
    TT_RUN(whole_image);
    TT_RUN(page_errors_and_resend);
    TT_RUN(refused_images);
    TT_RUN(idle_timeout);
}
