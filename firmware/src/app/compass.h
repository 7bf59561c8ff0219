/*
 * compass.h - byte-fed parser for the OS4000-T "$C" sentence on UART1.
 *
 *   $C<heading>[P<pitch>][R<roll>][T<temperature>]*hh<CR><LF>
 *
 * hh is the XOR of every byte strictly between '$' and '*', as two hex digits. Values are kept
 * as integer tenths (the decimal point is dropped, thesis 5.2.2), so no floating point is
 * needed. The parser is fed from the UART receive interrupt; the master routine takes a
 * consistent snapshot with compass_snapshot(), which guards the multi-byte shared values.
 */
#ifndef ROVNAV_COMPASS_H
#define ROVNAV_COMPASS_H

#include <stdbool.h>
#include <stdint.h>

#define COMPASS_MAX_SENTENCE 64u /* bytes after '$', as the surface parser (os4000.py) */
#define COMPASS_HEADING_MAX_TENTHS 3599

/* What the master routine reads: last good heading and temperature, in 0.1 deg / 0.1 degC. */
struct compass_reading {
    int16_t heading_tenths;
    int16_t temperature_tenths;
    bool fresh; /* a good sentence arrived since the previous snapshot */
};

struct compass {
    /* parser state, owned by the receive interrupt */
    uint8_t state;
    uint8_t length;
    uint8_t xor_sum;
    uint8_t checksum_rx;
    uint8_t field;    /* letter of the field being read, 0 when none */
    uint8_t seen;     /* bit mask of fields already read in this sentence */
    bool negative;
    uint8_t digits;   /* digits of the current field (overflow guard) */
    int8_t decimals;  /* -1 before '.', then digits after it */
    int16_t value;
    int16_t heading_work;
    int16_t temperature_work;

    /* shared with the master routine: written under a critical section */
    volatile int16_t heading_tenths;
    volatile int16_t temperature_tenths;
    volatile bool fresh;

    /* counters (8/16-bit, wrap) */
    uint16_t good;
    uint16_t bad_checksum;
    uint16_t malformed; /* garbage, overlong, bad field */
};

void compass_init(struct compass *c);

/* Feed one received byte. Returns true when it completed a good sentence. */
bool compass_feed(struct compass *c, uint8_t byte);

/* Copy the last good values and clear `fresh`, atomically with respect to compass_feed(). */
void compass_snapshot(struct compass *c, struct compass_reading *out);

#endif
