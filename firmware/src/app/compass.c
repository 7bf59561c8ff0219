/* compass.c - OS4000-T "$C" sentence parser (see compass.h). */
#include "compass.h"

#include "../hal/hal.h"

enum { ST_IDLE, ST_BODY, ST_CK_HIGH, ST_CK_LOW, ST_END };

#define FIELD_BIT(letter) ((uint8_t)(1u << ((letter) == 'C' ? 0 : (letter) == 'P' ? 1 : (letter) == 'R' ? 2 : 3)))
/* whole-number digits per field: every OS4000 field is below 1000 (heading 359.9, pitch/roll
 * +-180, temperature), and three digits keep value*10+9 inside uint16_t */
#define MAX_WHOLE_DIGITS 3u

void compass_init(struct compass *c)
{
    uint8_t *p = (uint8_t *)c;
    for (uint16_t i = 0; i < sizeof *c; i++) {
        p[i] = 0;
    }
    c->state = ST_IDLE;
}

static int8_t hex_value(uint8_t b)
{
    if (b >= '0' && b <= '9') return (int8_t)(b - '0');
    if (b >= 'A' && b <= 'F') return (int8_t)(b - 'A' + 10);
    if (b >= 'a' && b <= 'f') return (int8_t)(b - 'a' + 10);
    return -1;
}

static void reject(struct compass *c)
{
    c->malformed++;
    c->state = ST_IDLE;
}

/* Close the field being read; false when it is not "digits[.digit]" with an optional '-'. */
static bool finish_field(struct compass *c)
{
    if (c->field == 0) {
        return false; /* '*' straight after '$' */
    }
    if (c->digits == 0 || c->decimals == 0) {
        return false;
    }
    int16_t tenths = (int16_t)(c->decimals == 1 ? c->value : c->value * 10);
    if (c->negative) {
        tenths = (int16_t)-tenths;
    }
    if (c->field == 'C') {
        c->heading_work = tenths;
    } else if (c->field == 'T') {
        c->temperature_work = tenths;
    }
    c->seen |= FIELD_BIT(c->field);
    c->field = 0;
    return true;
}

static bool body_byte(struct compass *c, uint8_t b)
{
    if (b == 'C' || b == 'P' || b == 'R' || b == 'T') {
        if (c->field != 0 && !finish_field(c)) return false;
        if (c->seen == 0 && b != 'C') return false; /* the sentence must start with C */
        if (c->seen & FIELD_BIT(b)) return false;    /* a repeated field */
        c->field = b;
        c->value = 0;
        c->digits = 0;
        c->decimals = -1;
        c->negative = false;
        return true;
    }
    if (c->field == 0) return false;
    if (b == '-') {
        if (c->digits != 0 || c->negative || c->decimals >= 0) return false;
        c->negative = true;
        return true;
    }
    if (b == '.') {
        if (c->digits == 0 || c->decimals >= 0) return false;
        c->decimals = 0;
        return true;
    }
    if (b >= '0' && b <= '9') {
        if (c->decimals >= 1) return false; /* exactly one decimal */
        if (c->decimals == 0) {
            c->decimals = 1;
        } else if (++c->digits > MAX_WHOLE_DIGITS) {
            return false;
        }
        c->value = (int16_t)(c->value * 10 + (b - '0'));
        return true;
    }
    return false;
}

static bool complete(struct compass *c)
{
    c->state = ST_IDLE;
    if (c->checksum_rx != c->xor_sum) {
        c->bad_checksum++;
        return false;
    }
    if (!(c->seen & FIELD_BIT('C')) || c->heading_work < 0 ||
        c->heading_work > COMPASS_HEADING_MAX_TENTHS) {
        c->malformed++;
        return false;
    }
    /* the master routine may interrupt-free read these at any time: publish them together */
    hal_irq_state_t s = hal_irq_save();
    c->heading_tenths = c->heading_work;
    if (c->seen & FIELD_BIT('T')) {
        c->temperature_tenths = c->temperature_work;
    }
    c->fresh = true;
    hal_irq_restore(s);
    c->good++;
    return true;
}

bool compass_feed(struct compass *c, uint8_t b)
{
    if (b == '$') { /* '$' always starts over, even inside a broken sentence */
        if (c->state != ST_IDLE) c->malformed++;
        c->state = ST_BODY;
        c->length = 1;
        c->xor_sum = 0;
        c->field = 0;
        c->seen = 0;
        return false;
    }
    if (c->state == ST_IDLE) {
        return false; /* line noise between sentences */
    }
    if (b == '\r' || b == '\n') {
        if (c->state == ST_END) return complete(c);
        reject(c);
        return false;
    }
    if (++c->length > COMPASS_MAX_SENTENCE) {
        reject(c);
        return false;
    }
    switch (c->state) {
    case ST_BODY:
        if (b == '*') {
            if (!finish_field(c)) {
                reject(c);
            } else {
                c->state = ST_CK_HIGH;
            }
        } else {
            c->xor_sum ^= b;
            if (!body_byte(c, b)) reject(c);
        }
        break;
    case ST_CK_HIGH:
    case ST_CK_LOW: {
        int8_t v = hex_value(b);
        if (v < 0) {
            reject(c);
        } else if (c->state == ST_CK_HIGH) {
            c->checksum_rx = (uint8_t)(v << 4);
            c->state = ST_CK_LOW;
        } else {
            c->checksum_rx |= (uint8_t)v;
            c->state = ST_END;
        }
        break;
    }
    default: /* ST_END: anything but CR/LF after the checksum */
        reject(c);
        break;
    }
    return false;
}

void compass_snapshot(struct compass *c, struct compass_reading *out)
{
    hal_irq_state_t s = hal_irq_save();
    out->heading_tenths = c->heading_tenths;
    out->temperature_tenths = c->temperature_tenths;
    out->fresh = c->fresh;
    c->fresh = false;
    hal_irq_restore(s);
}
