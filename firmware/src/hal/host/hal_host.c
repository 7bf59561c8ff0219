/* hal_host.c - hal.h and boot_hal.h on the host (see hal_host.h). */
#include "hal_host.h"

#include <stdio.h>
#include <string.h>

#include "../../boot/boot_hal.h"
#include "../hal.h"

static struct host_hal *current;

void host_hal_init(struct host_hal *h)
{
    memset(h, 0, sizeof *h);
    memset(h->eeprom, 0xFF, sizeof h->eeprom);
    memset(h->flash, 0xFF, sizeof h->flash);
    h->compass_room = 32;
    h->reset_cause = HAL_RESET_POWER_ON;
    h->app_compiled_in = true;
}

void host_hal_select(struct host_hal *h) { current = h; }
struct host_hal *host_hal_current(void) { return current; }

hal_irq_state_t hal_irq_save(void)
{
    current->irq_depth++;
    current->irq_entries++;
    return 0;
}

void hal_irq_restore(hal_irq_state_t state)
{
    (void)state;
    current->irq_depth--;
}

void hal_sleep_until_interrupt(void) {}

uint16_t hal_spi_transfer16(uint16_t out)
{
    return current->spi ? current->spi(current->user, out) : 0;
}

void hal_adc_start(uint8_t channel)
{
    current->adc_channel = channel;
    current->adc_started = true;
}

uint16_t hal_adc_wait(void)
{
    if (!current->adc_started) return 0; /* as the AVR: no conversion, stale register */
    current->adc_started = false;
    uint16_t v = current->adc ? current->adc(current->user, current->adc_channel) : 0;
    return v & 0x03FFu;
}

bool hal_can_send(uint16_t id, const uint8_t *data, uint8_t len)
{
    if (current->can_full || len > 8) return false;
    if (current->can_send) current->can_send(current->user, id, data, len);
    return true;
}

bool hal_compass_write(const uint8_t *data, uint8_t len)
{
    if (len > current->compass_room) return false;
    if (current->compass_tx) current->compass_tx(current->user, data, len);
    return true;
}

void hal_debug_write(const char *text) { (void)text; }
void hal_led_set(uint8_t index, bool on) { (void)index; (void)on; }
uint8_t hal_reset_cause(void) { return current->reset_cause; }
void hal_watchdog_reset(void) { current->reset_requested = true; }

uint8_t hal_eeprom_read(uint16_t addr)
{
    return addr < HOST_EEPROM_BYTES ? current->eeprom[addr] : 0xFF;
}

void hal_eeprom_update(uint16_t addr, uint8_t value)
{
    if (addr < HOST_EEPROM_BYTES && current->eeprom[addr] != value) {
        current->eeprom[addr] = value;
        current->eeprom_dirty = true;
    }
}

void bhal_flash_write_page(uint32_t addr, const uint8_t *page)
{
    if (addr % BOOT_PAGE_BYTES != 0 || addr + BOOT_PAGE_BYTES > HOST_FLASH_BYTES) return;
    memcpy(&current->flash[addr], page, BOOT_PAGE_BYTES);
    current->flash_dirty = true;
}

uint8_t bhal_flash_read(uint32_t addr)
{
    return addr < HOST_FLASH_BYTES ? current->flash[addr] : 0xFF;
}

bool bhal_app_present(void) { return current->app_compiled_in; }
