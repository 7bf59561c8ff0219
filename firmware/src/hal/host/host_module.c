/*
 * host_module.c - one simulated navigation module for software in the loop: the bootloader
 * and the application of the real firmware, on the host HAL. Built as libnavmodule.so and
 * driven by rovnav_sim.firmware_module.FirmwareNavModule through ctypes.
 *
 * A reset (MSG_RESET's watchdog, a finished programming run) re-runs the boot flow of thesis
 * 5.2: bootloader programming mode or application, as on the AT90CAN32. The "flash" is the
 * bootloader's simulated application section; programming it does not change the code that
 * runs (that is the compiled-in application), but size, CRC and bytes are kept and, with
 * nmh_attach_storage(), survive in a file.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../../app/nav_app.h"
#include "../../boot/bootproto.h"
#include "../hal.h"
#include "hal_host.h"

enum { MODE_OFF = 0, MODE_APP = 1, MODE_BOOT = 2 };

struct nm_host {
    struct host_hal hal;
    struct nav_app app;
    struct bl boot;
    int mode;
    char *storage_path;
};

static void save_storage(struct nm_host *h)
{
    if (!h->storage_path || !(h->hal.flash_dirty || h->hal.eeprom_dirty)) return;
    FILE *f = fopen(h->storage_path, "wb");
    if (!f) return;
    /* layout: the application section, then the EEPROM */
    fwrite(h->hal.flash, 1, sizeof h->hal.flash, f);
    fwrite(h->hal.eeprom, 1, sizeof h->hal.eeprom, f);
    fclose(f);
    h->hal.flash_dirty = h->hal.eeprom_dirty = false;
}

static void start(struct nm_host *h, uint8_t cause)
{
    h->hal.reset_cause = cause;
    h->hal.reset_requested = false;
    bool valid = bl_app_valid();
    enum boot_action action = boot_decide(cause, hal_eeprom_read(BOOT_EE_FLAG), valid);
    if (action == BOOT_RUN_APP) {
        h->mode = MODE_APP;
        nav_app_init(&h->app, cause);
    } else {
        h->mode = MODE_BOOT;
        bl_init(&h->boot);
    }
}

/* Handle a reset requested during the last call (watchdog), as many times as it happens. */
static void settle(struct nm_host *h)
{
    for (int guard = 0; guard < 4 && h->hal.reset_requested; guard++) {
        start(h, HAL_RESET_WATCHDOG);
    }
    save_storage(h);
}

/* Entry points select their module's HAL and put the previous one back, so a callback that
 * calls into another module (or this one) does not leave the wrong HAL selected. */
#define ENTER(h) struct host_hal *prev_hal_ = host_hal_current(); host_hal_select(&(h)->hal)
#define LEAVE() host_hal_select(prev_hal_)

struct nm_host *nmh_create(host_spi_fn spi, host_adc_fn adc, host_can_fn can_send,
                           host_uart_fn compass_tx, void *user)
{
    struct nm_host *h = calloc(1, sizeof *h);
    if (!h) return NULL;
    host_hal_init(&h->hal);
    h->hal.spi = spi;
    h->hal.adc = adc;
    h->hal.can_send = can_send;
    h->hal.compass_tx = compass_tx;
    h->hal.user = user;
    h->mode = MODE_OFF;
    return h;
}

void nmh_destroy(struct nm_host *h)
{
    if (!h) return;
    if (host_hal_current() == &h->hal) host_hal_select(NULL);
    save_storage(h);
    free(h->storage_path);
    free(h);
}

/* Back flash and EEPROM with `path` (loaded if it exists). 0 on success, -1 on error. */
int nmh_attach_storage(struct nm_host *h, const char *path)
{
    free(h->storage_path);
    size_t len = strlen(path) + 1;
    h->storage_path = malloc(len);
    if (!h->storage_path) return -1;
    memcpy(h->storage_path, path, len);
    FILE *f = fopen(path, "rb");
    if (!f) {
        h->hal.flash_dirty = h->hal.eeprom_dirty = true;
        save_storage(h);
        return h->hal.flash_dirty ? -1 : 0;
    }
    size_t n = fread(h->hal.flash, 1, sizeof h->hal.flash, f);
    n += fread(h->hal.eeprom, 1, sizeof h->hal.eeprom, f);
    fclose(f);
    return n == sizeof h->hal.flash + sizeof h->hal.eeprom ? 0 : -1;
}

/* Reset with `cause` (HAL_RESET_* bits; 1 = power-on) and run the boot flow. */
void nmh_reset(struct nm_host *h, uint8_t cause)
{
    ENTER(h);
    start(h, cause);
    settle(h);
    LEAVE();
}

/* Set the master-routine rate as if stored by MSG_CONFIG_SAMPLING; -1 when out of 1..905. */
int nmh_set_rate(struct nm_host *h, uint16_t rate_hz)
{
    if (rate_hz < NAV_RATE_MIN_HZ || rate_hz > NAV_RATE_MAX_HZ) return -1;
    ratediv_set(&h->app.rate, rate_hz);
    return 0;
}

/* One master-routine period: the master routine in the application, time in the bootloader. */
void nmh_tick(struct nm_host *h)
{
    ENTER(h);
    if (h->mode == MODE_APP) {
        nav_app_master(&h->app);
        nav_app_poll_commands(&h->app);
    } else if (h->mode == MODE_BOOT) {
        uint16_t rate = nav_app_rate_hz(&h->app);
        uint16_t ms = (uint16_t)(1000u / (rate ? rate : NAV_RATE_DEFAULT_HZ));
        if (bl_elapsed_ms(&h->boot, ms ? ms : 1) == BL_RUN_APP) h->hal.reset_requested = true;
    }
    settle(h);
    LEAVE();
}

void nmh_elapsed_ms(struct nm_host *h, uint16_t ms)
{
    ENTER(h);
    if (h->mode == MODE_BOOT && bl_elapsed_ms(&h->boot, ms) == BL_RUN_APP) {
        h->hal.reset_requested = true;
    }
    settle(h);
    LEAVE();
}

void nmh_can_frame(struct nm_host *h, uint16_t id, const uint8_t *data, uint8_t len)
{
    ENTER(h);
    if (h->mode == MODE_APP) {
        nav_app_on_can_frame(&h->app, id, data, len);
        nav_app_poll_commands(&h->app);
    } else if (h->mode == MODE_BOOT) {
        if (bl_on_frame(&h->boot, id, data, len) == BL_RUN_APP) h->hal.reset_requested = true;
    }
    settle(h);
    LEAVE();
}

void nmh_compass_bytes(struct nm_host *h, const uint8_t *data, uint32_t len)
{
    if (h->mode != MODE_APP) return; /* the bootloader leaves UART1 off */
    ENTER(h);
    for (uint32_t i = 0; i < len; i++) nav_app_on_compass_byte(&h->app, data[i]);
    LEAVE();
}

int nmh_mode(const struct nm_host *h) { return h->mode; }
uint16_t nmh_rate_hz(const struct nm_host *h) { return nav_app_rate_hz(&h->app); }
uint8_t nmh_gyro_range(const struct nm_host *h) { return h->app.gyro_range; }

/* Counters by index: 0 triplets, 1 can_tx_dropped, 2 can_rx_overflow, 3 master_overruns,
 * 4 compass good, 5 compass bad checksum, 6 compass malformed. */
uint32_t nmh_counter(const struct nm_host *h, int index)
{
    switch (index) {
    case 0: return h->app.counters.triplets;
    case 1: return h->app.counters.can_tx_dropped;
    case 2: return h->app.counters.can_rx_overflow;
    case 3: return h->app.counters.master_overruns;
    case 4: return h->app.compass.good;
    case 5: return h->app.compass.bad_checksum;
    case 6: return h->app.compass.malformed;
    default: return 0;
    }
}

/* The simulated flash: `n` bytes from `addr` into `out`; returns the number copied. */
uint32_t nmh_read_flash(const struct nm_host *h, uint32_t addr, uint8_t *out, uint32_t n)
{
    uint32_t k = 0;
    for (; k < n && addr + k < sizeof h->hal.flash; k++) out[k] = h->hal.flash[addr + k];
    return k;
}

uint8_t nmh_read_eeprom(const struct nm_host *h, uint16_t addr)
{
    return addr < HOST_EEPROM_BYTES ? h->hal.eeprom[addr] : 0xFF;
}
