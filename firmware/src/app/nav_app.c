/* nav_app.c - master routine, interrupt entry points and main-loop step (see nav_app.h). */
#include "nav_app.h"

#include "../boot/bootflow.h"
#include "../gen/navmodule.h"
#include "../hal/hal.h"
#include "adis.h"

/* MSG_HELLO carries the rate in units of 4 Hz */
#define HELLO_RATE_DIV 4u

static void send_or_count(struct nav_app *app, uint16_t id, const uint8_t *data, int len)
{
    if (len < 0 || !hal_can_send(id, data, (uint8_t)len)) {
        app->counters.can_tx_dropped++;
    }
}

static void send_hello(struct nav_app *app)
{
    struct navmodule_msg_hello_t hello = {
        .fw_major = NAV_FW_MAJOR,
        .fw_minor = NAV_FW_MINOR,
        .reset_cause = app->reset_cause,
        .rate_hz_div4 = (uint8_t)(app->rate.rate_hz / HELLO_RATE_DIV),
    };
    uint8_t buf[NAVMODULE_MSG_HELLO_LENGTH];
    send_or_count(app, NAVMODULE_MSG_HELLO_FRAME_ID, buf,
                  navmodule_msg_hello_pack(buf, &hello, sizeof buf));
}

void nav_app_init(struct nav_app *app, uint8_t reset_cause)
{
    uint8_t *p = (uint8_t *)app;
    for (uint16_t i = 0; i < sizeof *app; i++) {
        p[i] = 0;
    }
    compass_init(&app->compass);
    ratediv_init(&app->rate, HAL_TICK_HZ, NAV_RATE_DEFAULT_HZ);
    app->reset_cause = reset_cause;
    app->gyro_range = ADIS_RANGE_300;
    app->compass_age_runs = 0xFFFFu;
    adis_write16(ADIS_SENS_AVG, adis_sens_avg(ADIS_RANGE_300, 0));
    /* thesis 5.2: the application marks that it ran, so the next non-power-on reset (MSG_RESET)
     * lands in the bootloader's programming mode */
    hal_eeprom_update(BOOT_EE_FLAG, BOOT_FLAG_APP_RAN);
    hal_led_set(0, true);
    hal_debug_write("navmodule up\r\n");
    send_hello(app);
}

void nav_app_on_tick(struct nav_app *app)
{
    if (ratediv_tick(&app->rate)) {
        if (app->master_due) {
            app->counters.master_overruns++;
        }
        app->master_due = 1;
    }
}

void nav_app_on_compass_byte(struct nav_app *app, uint8_t byte)
{
    (void)compass_feed(&app->compass, byte);
}

void nav_app_on_can_frame(struct nav_app *app, uint16_t id, const uint8_t *data, uint8_t len)
{
    if (id < NAVMODULE_MSG_RESET_FRAME_ID || id > NAVMODULE_MSG_CONFIG_SAMPLING_FRAME_ID) {
        return; /* not a command for this node */
    }
    uint8_t head = app->rx_head;
    uint8_t next = (uint8_t)((head + 1u) & (NAV_RX_QUEUE - 1u));
    if (next == app->rx_tail) {
        app->counters.can_rx_overflow++;
        return;
    }
    struct can_rx_frame *f = &app->rx[head];
    f->id = id;
    f->len = len > 8 ? 8 : len;
    for (uint8_t i = 0; i < f->len; i++) {
        f->data[i] = data[i];
    }
    app->rx_head = next; /* publish after the copy: the main loop reads up to rx_head */
}

void nav_app_master(struct nav_app *app)
{
    /* the conversion (13 ADC clocks at 125 kHz = 104 us) runs while the IMU is read */
    hal_adc_start(NAV_PRESSURE_ADC_CHANNEL);

    struct adis_sample imu;
    adis_read(&imu);
    uint8_t seq = app->seq;
    uint8_t buf[6];

    struct navmodule_nav_accel_t accel = {
        .accel_xs = imu.accel_counts[0], .accel_ys = imu.accel_counts[1],
        .accel_zs = imu.accel_counts[2], .seq = seq,
        .imu_nd = imu.accel_new_data, .imu_ea = imu.accel_alarm,
    };
    send_or_count(app, NAVMODULE_NAV_ACCEL_FRAME_ID, buf,
                  navmodule_nav_accel_pack(buf, &accel, sizeof buf));

    struct navmodule_nav_gyro_t gyro = {
        .gyro_xs = imu.gyro_counts[0], .gyro_ys = imu.gyro_counts[1],
        .gyro_zs = imu.gyro_counts[2], .seq = seq,
        .imu_nd = imu.gyro_new_data, .imu_ea = imu.gyro_alarm,
    };
    send_or_count(app, NAVMODULE_NAV_GYRO_FRAME_ID, buf,
                  navmodule_nav_gyro_pack(buf, &gyro, sizeof buf));

    struct compass_reading heading;
    compass_snapshot(&app->compass, &heading);
    /* age in master periods, 1 on the run that takes a new sentence: it arrived within the
     * last period */
    if (heading.fresh) {
        app->compass_age_runs = 1;
        app->compass_ever = true;
    } else if (app->compass_age_runs != 0xFFFFu) {
        app->compass_age_runs++;
    }
    int16_t temperature = heading.temperature_tenths;
    /* the 11-bit field holds -102.4..102.3 degC; the OS4000-T works in -40..80 */
    if (temperature > 1023) temperature = 1023;
    if (temperature < -1024) temperature = -1024;
    /* valid: a good sentence within the last 0.5 s, i.e. within rate/2 master runs */
    bool valid = app->compass_ever &&
                 (uint32_t)app->compass_age_runs * 2u <= (uint32_t)app->rate.rate_hz;

    uint16_t pressure = hal_adc_wait() & 0x03FFu;

    struct navmodule_nav_aux_t aux = {
        .heading = (uint16_t)heading.heading_tenths, .temperature = temperature,
        .pressure_adc = pressure, .seq = seq, .compass_fresh = heading.fresh,
        .compass_valid = valid, .gyro_range = app->gyro_range,
    };
    send_or_count(app, NAVMODULE_NAV_AUX_FRAME_ID, buf,
                  navmodule_nav_aux_pack(buf, &aux, sizeof buf));

    app->seq = (uint8_t)((seq + 1u) & 0x0Fu);
    app->counters.triplets++;
}

void nav_app_poll_commands(struct nav_app *app)
{
    while (app->rx_tail != app->rx_head) {
        uint8_t tail = app->rx_tail;
        struct can_rx_frame f = app->rx[tail];
        app->rx_tail = (uint8_t)((tail + 1u) & (NAV_RX_QUEUE - 1u));
        nav_app_command(app, f.id, f.data, f.len);
    }
}

void nav_app_step(struct nav_app *app)
{
    hal_irq_state_t s = hal_irq_save();
    uint8_t due = app->master_due;
    app->master_due = 0;
    hal_irq_restore(s);
    if (due) {
        nav_app_master(app);
    }
    nav_app_poll_commands(app);
}

bool nav_app_has_work(const struct nav_app *app)
{
    return app->master_due || app->rx_tail != app->rx_head;
}

uint16_t nav_app_rate_hz(const struct nav_app *app)
{
    return app->rate.rate_hz;
}
