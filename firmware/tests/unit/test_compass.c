/* test_compass.c - the "$C" parser: values, checksum, resync, overlong, guarded hand-over. */
#include <string.h>

#include "../../src/app/compass.h"
#include "fake_world.h"
#include "tinytest.h"

static struct host_hal hal;
static struct fake_world w;
static struct compass c;

static uint8_t feed_text(const char *text)
{
    uint8_t good = 0;
    for (; *text; text++) good = (uint8_t)(good + compass_feed(&c, (uint8_t)*text));
    return good;
}

/* "$<body>*hh\r\n" with the right checksum (or a wrong one when `corrupt`) */
static uint8_t feed_sentence(const char *body, uint8_t corrupt)
{
    static const char hex[] = "0123456789ABCDEF";
    uint8_t x = 0;
    for (const char *p = body; *p; p++) x ^= (uint8_t)*p;
    x ^= corrupt;
    char tail[6] = {'*', hex[x >> 4], hex[x & 15], '\r', '\n', 0};
    uint8_t good = feed_text("$");
    good = (uint8_t)(good + feed_text(body));
    return (uint8_t)(good + feed_text(tail));
}

static void setup(void)
{
    fake_install(&hal, &w);
    compass_init(&c);
}

static void thesis_sentence(void)
{
    setup();
    TT_EQ(feed_sentence("C120.5T25.4", 0), 1);
    struct compass_reading r;
    compass_snapshot(&c, &r);
    TT_EQ(r.heading_tenths, 1205);
    TT_EQ(r.temperature_tenths, 254);
    TT_TRUE(r.fresh);
    compass_snapshot(&c, &r);
    TT_TRUE(!r.fresh); /* the snapshot consumed it */
    TT_EQ(r.heading_tenths, 1205);
}

static void reference_vector_with_pitch_and_roll(void)
{
    setup();
    TT_EQ(feed_text("$C106.3P-15.6R46.0T20.4*0A\r\n"), 1);
    struct compass_reading r;
    compass_snapshot(&c, &r);
    TT_EQ(r.heading_tenths, 1063);
    TT_EQ(r.temperature_tenths, 204);
    TT_EQ(feed_text("$C106.3P-15.6R46.0T20.4*0a\r\n"), 1); /* lower-case hex is fine */
}

static void bad_checksum_rejected(void)
{
    setup();
    TT_EQ(feed_sentence("C10.0T20.0", 0), 1);
    TT_EQ(feed_sentence("C99.9T21.0", 0x01), 0);
    TT_EQ(c.bad_checksum, 1);
    struct compass_reading r;
    compass_snapshot(&c, &r);
    TT_EQ(r.heading_tenths, 100); /* unchanged */
    TT_EQ(r.temperature_tenths, 200);
}

static void resync_after_garbage(void)
{
    setup();
    TT_EQ(feed_text("\x01\xff garbage *12\r\n"), 0);
    TT_EQ(feed_text("$C12"), 0);          /* a sentence cut short ... */
    TT_EQ(feed_sentence("C350.0T-5.5", 0), 1); /* ... and the next '$' starts over */
    TT_EQ(c.malformed, 1);
    struct compass_reading r;
    compass_snapshot(&c, &r);
    TT_EQ(r.heading_tenths, 3500);
    TT_EQ(r.temperature_tenths, -55);
}

static void overlong_sentence_dropped(void)
{
    setup();
    char body[80];
    memset(body, '1', sizeof body);
    body[0] = 'C';
    body[sizeof body - 1] = 0;
    TT_EQ(feed_sentence(body, 0), 0);
    TT_EQ(c.malformed, 1);
    TT_EQ(feed_sentence("C1.0", 0), 1);
}

static void malformed_fields(void)
{
    setup();
    TT_EQ(feed_sentence("C360.0T20.0", 0), 0); /* heading out of range */
    TT_EQ(feed_sentence("C12.34", 0), 0);      /* two decimals */
    TT_EQ(feed_sentence("C12.", 0), 0);        /* no decimal after the point */
    TT_EQ(feed_sentence("T20.0C1.0", 0), 0);   /* must start with C */
    TT_EQ(feed_sentence("C1.0C2.0", 0), 0);    /* repeated field */
    TT_EQ(feed_sentence("C1-0", 0), 0);        /* sign inside a number */
    TT_EQ(feed_sentence("C1.0X", 0), 0);       /* unknown letter */
    TT_EQ(feed_sentence("C1234.0", 0), 0);     /* too many digits */
    TT_EQ(feed_text("$C1.0*0\r\n"), 0);        /* one hex digit */
    TT_EQ(feed_text("$C1.0*3G\r\n"), 0);       /* not hex */
    TT_EQ(feed_text("$C1.0\r\n"), 0);          /* no checksum */
    TT_EQ(c.good, 0);
    TT_EQ(feed_sentence("C45", 0), 1);         /* no decimal at all: whole degrees */
    struct compass_reading r;
    compass_snapshot(&c, &r);
    TT_EQ(r.heading_tenths, 450);
}

static void temperature_kept_without_field(void)
{
    setup();
    TT_EQ(feed_sentence("C1.0T30.5", 0), 1);
    TT_EQ(feed_sentence("C2.0", 0), 1);
    struct compass_reading r;
    compass_snapshot(&c, &r);
    TT_EQ(r.heading_tenths, 20);
    TT_EQ(r.temperature_tenths, 305);
}

static void shared_values_guarded(void)
{
    setup();
    uint16_t before = hal.irq_entries;
    TT_EQ(feed_sentence("C1.0", 0), 1);
    TT_EQ(hal.irq_entries, before + 1); /* the commit of a sentence */
    struct compass_reading r;
    compass_snapshot(&c, &r);
    TT_EQ(hal.irq_entries, before + 2); /* and the snapshot */
    TT_EQ(hal.irq_depth, 0);
}

void test_compass_all(void);
void test_compass_all(void)
{
    TT_RUN(thesis_sentence);
    TT_RUN(reference_vector_with_pitch_and_roll);
    TT_RUN(bad_checksum_rejected);
    TT_RUN(resync_after_garbage);
    TT_RUN(overlong_sentence_dropped);
    TT_RUN(malformed_fields);
    TT_RUN(temperature_kept_without_field);
    TT_RUN(shared_values_guarded);
}
