/* fake_world.c - see fake_world.h. */
#include "fake_world.h"

#include <string.h>

static uint16_t spi(void *user, uint16_t out)
{
    struct fake_world *w = user;
    if (w->spi_count < FAKE_LOG) w->spi_log[w->spi_count] = out;
    w->spi_count++;
    uint16_t answer = w->pending < 64 ? w->regs[w->pending / 2u] : 0;
    uint8_t addr = (uint8_t)((out >> 8) & 0x3Fu);
    if (out & 0x8000u) {
        uint16_t *r = &w->regs[addr / 2u];
        if (addr & 1u) {
            *r = (uint16_t)((*r & 0x00FFu) | ((out & 0xFFu) << 8));
        } else {
            *r = (uint16_t)((*r & 0xFF00u) | (out & 0xFFu));
        }
        w->pending = 0xFF;
    } else {
        w->pending = addr;
    }
    return answer;
}

static uint16_t adc(void *user, uint8_t channel)
{
    struct fake_world *w = user;
    w->adc_channel = channel;
    return w->adc_value;
}

static void can_send(void *user, uint16_t id, const uint8_t *data, uint8_t len)
{
    struct fake_world *w = user;
    struct fake_frame *f = &w->frames[w->frame_count % FAKE_FRAMES];
    f->id = id;
    f->len = len;
    memcpy(f->data, data, len);
    w->frame_count++;
}

static void compass_tx(void *user, const uint8_t *data, uint8_t len)
{
    struct fake_world *w = user;
    for (uint8_t i = 0; i < len && w->compass_count < sizeof w->compass_out; i++) {
        w->compass_out[w->compass_count++] = data[i];
    }
}

void fake_install(struct host_hal *hal, struct fake_world *w)
{
    memset(w, 0, sizeof *w);
    w->pending = 0xFF;
    host_hal_init(hal);
    hal->spi = spi;
    hal->adc = adc;
    hal->can_send = can_send;
    hal->compass_tx = compass_tx;
    hal->user = w;
    host_hal_select(hal);
}

const struct fake_frame *fake_last(const struct fake_world *w, uint16_t id)
{
    uint16_t n = w->frame_count < FAKE_FRAMES ? w->frame_count : FAKE_FRAMES;
    for (uint16_t k = 0; k < n; k++) {
        const struct fake_frame *f = &w->frames[(uint16_t)(w->frame_count - 1u - k) % FAKE_FRAMES];
        if (f->id == id) return f;
    }
    return 0;
}
