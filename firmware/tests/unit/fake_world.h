/*
 * fake_world.h - the devices around the module for the unit tests: an ADIS16354 register
 * model behind the pipelined SPI, a CAN bus that records frames, a compass UART that records
 * bytes and an ADC with a settable value. Installed into a host_hal.
 */
#ifndef FAKE_WORLD_H
#define FAKE_WORLD_H

#include <stdint.h>

#include "../../src/hal/host/hal_host.h"

#define FAKE_FRAMES 24u
#define FAKE_LOG 16u

struct fake_frame {
    uint16_t id;
    uint8_t len;
    uint8_t data[8];
};

struct fake_world {
    uint16_t regs[32];        /* by word address / 2 */
    uint8_t pending;          /* address of the previous read request, 0xFF none */
    uint16_t spi_log[FAKE_LOG];
    uint8_t spi_count;
    struct fake_frame frames[FAKE_FRAMES];
    uint16_t frame_count;
    uint8_t compass_out[32];
    uint8_t compass_count;
    uint16_t adc_value;
    uint8_t adc_channel;
};

/* Reset `hal` to power-on, clear `w`, wire them together and select `hal`. */
void fake_install(struct host_hal *hal, struct fake_world *w);
/* The last frame with `id`, or 0 when none was sent. */
const struct fake_frame *fake_last(const struct fake_world *w, uint16_t id);

#endif
