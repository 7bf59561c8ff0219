/*
 * hal_host.h - the host HAL: hal.h and boot_hal.h implemented with callbacks, for the C unit
 * tests and for the simulator (libnavmodule.so, wrapped by rovnav_sim.firmware_module).
 *
 * The hal_* functions act on the instance chosen with host_hal_select(); the entry points of
 * host_module.c select their module's HAL before calling into the application. Not thread
 * safe: callers serialise (the Python wrapper holds one lock for every module).
 */
#ifndef ROVNAV_HAL_HOST_H
#define ROVNAV_HAL_HOST_H

#include <stdbool.h>
#include <stdint.h>

#include "../../boot/bootflow.h"

typedef uint16_t (*host_spi_fn)(void *user, uint16_t out);
typedef uint16_t (*host_adc_fn)(void *user, uint8_t channel);
typedef void (*host_can_fn)(void *user, uint16_t id, const uint8_t *data, uint8_t len);
typedef void (*host_uart_fn)(void *user, const uint8_t *data, uint8_t len);

#ifndef HOST_EEPROM_BYTES
#define HOST_EEPROM_BYTES 1024u
#endif
#ifndef HOST_FLASH_BYTES /* smaller only for the simavr test build (4 KiB of RAM) */
#define HOST_FLASH_BYTES BOOT_APP_MAX_BYTES
#endif

struct host_hal {
    host_spi_fn spi;
    host_adc_fn adc;
    host_can_fn can_send;
    host_uart_fn compass_tx;
    void *user;

    uint8_t adc_channel;
    bool adc_started;
    uint8_t reset_cause;
    bool reset_requested;   /* hal_watchdog_reset() was called */
    bool can_full;          /* tests: every hal_can_send() fails */
    uint8_t compass_room;   /* bytes the compass transmit buffer can take (tests: 0 = busy) */
    int8_t irq_depth;       /* critical-section nesting, checked by tests */
    uint16_t irq_entries;   /* critical sections entered, checked by tests */
    uint8_t eeprom[HOST_EEPROM_BYTES];
    bool eeprom_dirty;
    uint8_t flash[HOST_FLASH_BYTES];
    bool flash_dirty;
    bool app_compiled_in;   /* bhal_app_present(): the simulated application is built in */
};

/* Reset to power-on defaults: erased EEPROM and flash, no callbacks. */
void host_hal_init(struct host_hal *h);
void host_hal_select(struct host_hal *h);
struct host_hal *host_hal_current(void);

#endif
