/* test_app.c - the application: HELLO, triplets, compass flags, every command and its ACK. */
#include <string.h>

#include "../../src/app/adis.h"
#include "../../src/app/nav_app.h"
#include "../../src/gen/navmodule.h"
#include "../../src/hal/hal.h"
#include "../../src/boot/bootflow.h"
#include "fake_world.h"
#include "tinytest.h"

static struct host_hal hal;
static struct fake_world w;
static struct nav_app app;

static void boot(void)
{
    fake_install(&hal, &w);
    nav_app_init(&app, HAL_RESET_POWER_ON);
}

static void command(uint16_t id, const uint8_t *data, uint8_t len)
{
    nav_app_on_can_frame(&app, id, data, len);
    nav_app_poll_commands(&app);
}

/* the last MSG_ACK, unpacked */
static struct navmodule_msg_ack_t last_ack(void)
{
    struct navmodule_msg_ack_t a;
    memset(&a, 0xEE, sizeof a);
    const struct fake_frame *f = fake_last(&w, NAVMODULE_MSG_ACK_FRAME_ID);
    if (f) (void)navmodule_msg_ack_unpack(&a, f->data, f->len);
    return a;
}

static void hello_on_start(void)
{
    boot();
    const struct fake_frame *f = fake_last(&w, NAVMODULE_MSG_HELLO_FRAME_ID);
    TT_TRUE(f != 0);
    struct navmodule_msg_hello_t h;
    TT_EQ(navmodule_msg_hello_unpack(&h, f->data, f->len), 0);
    TT_EQ(h.fw_major, NAV_FW_MAJOR);
    TT_EQ(h.reset_cause, HAL_RESET_POWER_ON);
    TT_EQ(h.rate_hz_div4, NAV_RATE_DEFAULT_HZ / 4);
    TT_EQ(hal.eeprom[BOOT_EE_FLAG], BOOT_FLAG_APP_RAN);
    TT_EQ(w.regs[ADIS_SENS_AVG / 2u], 0x0400); /* +-300 deg/s */
}

static void triplet_frames(void)
{
    boot();
    w.regs[ADIS_XACCL_OUT / 2u] = ADIS_ND_BIT | 0x3FFF; /* -1 */
    w.regs[ADIS_YACCL_OUT / 2u] = ADIS_ND_BIT | 7;
    w.regs[ADIS_ZACCL_OUT / 2u] = ADIS_ND_BIT | 0x2000; /* -8192 */
    w.regs[ADIS_XGYRO_OUT / 2u] = ADIS_ND_BIT | ADIS_EA_BIT | 0x1FFF;
    w.regs[ADIS_YGYRO_OUT / 2u] = ADIS_ND_BIT | 0;
    w.regs[ADIS_ZGYRO_OUT / 2u] = 0x0010; /* no new data */
    w.adc_value = 0xFFFF;                 /* the HAL keeps 10 bits */
    w.frame_count = 0;
    nav_app_master(&app);
    TT_EQ(w.frame_count, 3);
    TT_EQ(w.frames[0].id, NAVMODULE_NAV_ACCEL_FRAME_ID); /* thesis order: accel, gyro, aux */
    TT_EQ(w.frames[1].id, NAVMODULE_NAV_GYRO_FRAME_ID);
    TT_EQ(w.frames[2].id, NAVMODULE_NAV_AUX_FRAME_ID);
    TT_EQ(w.frames[0].len, 6);
    struct navmodule_nav_accel_t a;
    struct navmodule_nav_gyro_t g;
    struct navmodule_nav_aux_t x;
    TT_EQ(navmodule_nav_accel_unpack(&a, w.frames[0].data, 6), 0);
    TT_EQ(navmodule_nav_gyro_unpack(&g, w.frames[1].data, 6), 0);
    TT_EQ(navmodule_nav_aux_unpack(&x, w.frames[2].data, 6), 0);
    TT_EQ(a.accel_xs, -1);
    TT_EQ(a.accel_ys, 7);
    TT_EQ(a.accel_zs, -8192);
    TT_EQ(a.imu_nd, 1);
    TT_EQ(a.imu_ea, 0);
    TT_EQ(g.gyro_xs, 8191);
    TT_EQ(g.gyro_zs, 16);
    TT_EQ(g.imu_nd, 0);
    TT_EQ(g.imu_ea, 1);
    TT_EQ(x.pressure_adc, 1023);
    TT_EQ(w.adc_channel, NAV_PRESSURE_ADC_CHANNEL);
    TT_EQ(x.compass_valid, 0);
    TT_EQ(a.seq, 0);
    TT_EQ(g.seq, 0);
    TT_EQ(x.seq, 0);
    for (uint8_t i = 0; i < 16; i++) nav_app_master(&app);
    TT_EQ(navmodule_nav_aux_unpack(&x, fake_last(&w, NAVMODULE_NAV_AUX_FRAME_ID)->data, 6), 0);
    TT_EQ(x.seq, 0); /* 17 runs: 0..15 then wrapped to 0 */
}

static void compass_fresh_and_valid(void)
{
    boot();
    const char *s = "$C106.3P-15.6R46.0T20.4*0A\r\n";
    for (; *s; s++) nav_app_on_compass_byte(&app, (uint8_t)*s);
    struct navmodule_nav_aux_t x;
    nav_app_master(&app);
    (void)navmodule_nav_aux_unpack(&x, fake_last(&w, NAVMODULE_NAV_AUX_FRAME_ID)->data, 6);
    TT_EQ(x.heading, 1063);
    TT_EQ(x.temperature, 204);
    TT_EQ(x.compass_fresh, 1);
    TT_EQ(x.compass_valid, 1);
    nav_app_master(&app);
    (void)navmodule_nav_aux_unpack(&x, fake_last(&w, NAVMODULE_NAV_AUX_FRAME_ID)->data, 6);
    TT_EQ(x.compass_fresh, 0);
    TT_EQ(x.compass_valid, 1);
    /* 0.5 s at 100 Hz = 50 periods: still valid at age 50 (the fresh run is age 1), not 51 */
    for (uint8_t i = 0; i < 48; i++) nav_app_master(&app);
    (void)navmodule_nav_aux_unpack(&x, fake_last(&w, NAVMODULE_NAV_AUX_FRAME_ID)->data, 6);
    TT_EQ(x.compass_valid, 1);
    nav_app_master(&app);
    (void)navmodule_nav_aux_unpack(&x, fake_last(&w, NAVMODULE_NAV_AUX_FRAME_ID)->data, 6);
    TT_EQ(x.compass_valid, 0);
}

static void sampling_rate_command(void)
{
    boot();
    const uint8_t ok[3] = {7, 0x89, 0x03}; /* 905 */
    command(NAVMODULE_MSG_CONFIG_SAMPLING_FRAME_ID, ok, 3);
    struct navmodule_msg_ack_t a = last_ack();
    TT_EQ(a.token, 7);
    TT_EQ(a.command, NAVMODULE_MSG_CONFIG_SAMPLING_FRAME_ID);
    TT_EQ(a.result, 0);
    TT_EQ(a.value, 905);
    TT_EQ(nav_app_rate_hz(&app), 905);
    const uint8_t high[3] = {8, 0x8A, 0x03}; /* 906: refused, not clamped */
    command(NAVMODULE_MSG_CONFIG_SAMPLING_FRAME_ID, high, 3);
    a = last_ack();
    TT_EQ(a.token, 8);
    TT_EQ(a.result, 1);
    TT_EQ(a.value, 905);
    TT_EQ(nav_app_rate_hz(&app), 905);
    const uint8_t zero[3] = {9, 0, 0};
    command(NAVMODULE_MSG_CONFIG_SAMPLING_FRAME_ID, zero, 3);
    TT_EQ(last_ack().result, 1);
    command(NAVMODULE_MSG_CONFIG_SAMPLING_FRAME_ID, zero, 2);
    TT_EQ(last_ack().result, 2); /* bad length */
    TT_EQ(nav_app_rate_hz(&app), 905);
}

static void reset_command(void)
{
    boot();
    const uint8_t bad[2] = {3, 0x5A};
    command(NAVMODULE_MSG_RESET_FRAME_ID, bad, 2);
    TT_EQ(last_ack().result, 5);
    TT_TRUE(!hal.reset_requested);
    const uint8_t good[2] = {4, 0xA5};
    command(NAVMODULE_MSG_RESET_FRAME_ID, good, 2);
    struct navmodule_msg_ack_t a = last_ack();
    TT_EQ(a.token, 4);
    TT_EQ(a.result, 0);
    TT_EQ(a.value, 0xA5);
    TT_TRUE(hal.reset_requested); /* after the ACK was queued */
}

static void compass_commands(void)
{
    boot();
    const uint8_t start[4] = {1, 1, 0, 0};
    command(NAVMODULE_MSG_CONFIG_COMPASS_FRAME_ID, start, 4);
    TT_EQ(last_ack().result, 0);
    TT_EQ(w.compass_count, 3);
    TT_EQ(memcmp(w.compass_out, "\x1b" "C\r", 3), 0);
    w.compass_count = 0;
    const uint8_t stop[4] = {2, 2, 0, 0};
    command(NAVMODULE_MSG_CONFIG_COMPASS_FRAME_ID, stop, 4);
    TT_EQ(memcmp(w.compass_out, "\x1b" "E\r", 3), 0);
    w.compass_count = 0;
    const uint8_t rate[4] = {3, 3, 10, 0};
    command(NAVMODULE_MSG_CONFIG_COMPASS_FRAME_ID, rate, 4);
    TT_EQ(w.compass_count, 5);
    TT_EQ(memcmp(w.compass_out, "\x1b" "R10\r", 5), 0);
    TT_EQ(last_ack().value, 10);
    w.compass_count = 0;
    const uint8_t fast[4] = {4, 3, 41, 0};
    command(NAVMODULE_MSG_CONFIG_COMPASS_FRAME_ID, fast, 4);
    TT_EQ(last_ack().result, 1);
    TT_EQ(w.compass_count, 0); /* refused: nothing sent */
    const uint8_t decl[4] = {5, 4, 0x83, 0xFF}; /* -125 */
    command(NAVMODULE_MSG_CONFIG_COMPASS_FRAME_ID, decl, 4);
    TT_EQ(last_ack().result, 0);
    TT_EQ(w.compass_count, 7);
    TT_EQ(memcmp(w.compass_out, "\x1b" "D-125\r", 7), 0);
    const uint8_t far[4] = {6, 4, 0x09, 0x07}; /* 1801 */
    command(NAVMODULE_MSG_CONFIG_COMPASS_FRAME_ID, far, 4);
    TT_EQ(last_ack().result, 1);
    const uint8_t what[4] = {7, 9, 0, 0};
    command(NAVMODULE_MSG_CONFIG_COMPASS_FRAME_ID, what, 4);
    TT_EQ(last_ack().result, 3);
    hal.compass_room = 0;
    command(NAVMODULE_MSG_CONFIG_COMPASS_FRAME_ID, start, 4);
    TT_EQ(last_ack().result, 4); /* busy */
    command(NAVMODULE_MSG_CONFIG_COMPASS_FRAME_ID, start, 3);
    TT_EQ(last_ack().result, 2);
}

static void imu_command(void)
{
    boot();
    /* range 75 (2), 2^3 taps, bias null, SMPL_PRD 1: bits 8-9 range, 10-12 taps, 13 null */
    const uint8_t cfg[3] = {1, (uint8_t)(2u | (3u << 2) | (1u << 5)), 1};
    w.spi_count = 0;
    command(NAVMODULE_MSG_CONFIG_IMU_FRAME_ID, cfg, 3);
    struct navmodule_msg_ack_t a = last_ack();
    TT_EQ(a.result, 0);
    TT_EQ(a.value, 75); /* the range in force, deg/s */
    TT_EQ(w.spi_count, 6);
    TT_EQ(w.spi_log[0], 0x8000u | (ADIS_GLOB_CMD << 8) | 0x01); /* bias null first */
    TT_EQ(w.regs[ADIS_SENS_AVG / 2u], 0x0103);
    TT_EQ(w.regs[ADIS_SMPL_PRD / 2u], 1);
    nav_app_master(&app);
    struct navmodule_nav_aux_t x;
    (void)navmodule_nav_aux_unpack(&x, fake_last(&w, NAVMODULE_NAV_AUX_FRAME_ID)->data, 6);
    TT_EQ(x.gyro_range, 2);
    w.spi_count = 0;
    const uint8_t range3[3] = {2, 3, 1};
    command(NAVMODULE_MSG_CONFIG_IMU_FRAME_ID, range3, 3);
    TT_EQ(last_ack().result, 1);
    const uint8_t taps5[3] = {3, (uint8_t)(5u << 2), 1};
    command(NAVMODULE_MSG_CONFIG_IMU_FRAME_ID, taps5, 3);
    TT_EQ(last_ack().result, 1);
    const uint8_t smpl0[3] = {4, 0, 0};
    command(NAVMODULE_MSG_CONFIG_IMU_FRAME_ID, smpl0, 3);
    TT_EQ(last_ack().result, 1);
    TT_EQ(w.spi_count, 0); /* refused commands touch nothing */
    TT_EQ(app.gyro_range, 2);
}

static void tick_queue_and_drops(void)
{
    boot();
    for (uint16_t t = 0; t < HAL_TICK_HZ / NAV_RATE_DEFAULT_HZ; t++) nav_app_on_tick(&app);
    TT_TRUE(nav_app_has_work(&app));
    uint16_t frames = w.frame_count;
    nav_app_step(&app);
    TT_EQ(w.frame_count, frames + 3);
    TT_TRUE(!nav_app_has_work(&app));
    for (uint16_t t = 0; t < 2u * HAL_TICK_HZ / NAV_RATE_DEFAULT_HZ; t++) nav_app_on_tick(&app);
    TT_EQ(app.counters.master_overruns, 1);
    const uint8_t f[3] = {1, 10, 0};
    for (uint8_t i = 0; i < NAV_RX_QUEUE; i++) nav_app_on_can_frame(&app, 0x13, f, 3);
    TT_EQ(app.counters.can_rx_overflow, 1);
    nav_app_on_can_frame(&app, 0x101, f, 3); /* not a command: ignored, not queued */
    TT_EQ(app.counters.can_rx_overflow, 1);
    hal.can_full = true;
    nav_app_master(&app);
    TT_EQ(app.counters.can_tx_dropped, 3);
    TT_EQ(hal.irq_depth, 0);
}

void test_app_all(void);
void test_app_all(void)
{
    TT_RUN(hello_on_start);
    TT_RUN(triplet_frames);
    TT_RUN(compass_fresh_and_valid);
    TT_RUN(sampling_rate_command);
    TT_RUN(reset_command);
    TT_RUN(compass_commands);
    TT_RUN(imu_command);
    TT_RUN(tick_queue_and_drops);
}
