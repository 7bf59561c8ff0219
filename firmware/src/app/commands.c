/*
 * commands.c - the CAN command set (navmodule.dbc): MSG_RESET, MSG_CONFIG_COMPASS,
 * MSG_CONFIG_IMU, MSG_CONFIG_SAMPLING, each answered by one MSG_ACK. Out-of-range values are
 * refused and change nothing; they are never clamped.
 */
#include "../gen/navmodule.h"
#include "../hal/hal.h"
#include "adis.h"
#include "nav_app.h"

enum ack_result {
    ACK_ACCEPTED = 0,
    ACK_OUT_OF_RANGE = 1,
    ACK_BAD_LENGTH = 2,
    ACK_UNKNOWN_ACTION = 3,
    ACK_BUSY = 4,
    ACK_BAD_MAGIC = 5,
};

enum compass_action { CAL_START = 1, CAL_STOP = 2, SET_RATE = 3, SET_DECLINATION = 4 };

#define RESET_MAGIC 0xA5u
#define ESC 0x1Bu

static void ack(struct nav_app *app, uint8_t token, uint16_t command, uint8_t result, uint16_t value)
{
    struct navmodule_msg_ack_t msg = {
        .token = token, .command = (uint8_t)command, .result = result, .value = value,
    };
    uint8_t buf[NAVMODULE_MSG_ACK_LENGTH];
    int n = navmodule_msg_ack_pack(buf, &msg, sizeof buf);
    if (n < 0 || !hal_can_send(NAVMODULE_MSG_ACK_FRAME_ID, buf, (uint8_t)n)) {
        app->counters.can_tx_dropped++;
    }
}

/* Decimal text of `value` into `out`; returns the number of characters. */
static uint8_t put_decimal(uint8_t *out, int16_t value)
{
    uint8_t n = 0;
    uint16_t v = (uint16_t)value;
    if (value < 0) {
        out[n++] = '-';
        v = (uint16_t)(-value);
    }
    uint8_t digits[5];
    uint8_t k = 0;
    do {
        digits[k++] = (uint8_t)('0' + v % 10u);
        v /= 10u;
    } while (v != 0 && k < sizeof digits);
    while (k > 0) {
        out[n++] = digits[--k];
    }
    return n;
}

/* ESC <letter> [decimal] CR, the OS4000-T command form */
static bool compass_command(uint8_t letter, bool with_arg, int16_t arg)
{
    uint8_t text[10];
    uint8_t n = 0;
    text[n++] = ESC;
    text[n++] = letter;
    if (with_arg) {
        n = (uint8_t)(n + put_decimal(&text[n], arg));
    }
    text[n++] = '\r';
    return hal_compass_write(text, n);
}

static void config_compass(struct nav_app *app, const struct navmodule_msg_config_compass_t *m)
{
    uint16_t command = NAVMODULE_MSG_CONFIG_COMPASS_FRAME_ID;
    bool sent;
    switch (m->action) {
    case CAL_START:
        sent = compass_command('C', false, 0);
        break;
    case CAL_STOP:
        sent = compass_command('E', false, 0);
        break;
    case SET_RATE:
        if (m->arg < NAV_COMPASS_RATE_MIN_HZ || m->arg > NAV_COMPASS_RATE_MAX_HZ) {
            ack(app, m->token, command, ACK_OUT_OF_RANGE, (uint16_t)m->arg);
            return;
        }
        sent = compass_command('R', true, m->arg);
        break;
    case SET_DECLINATION:
        if (m->arg < NAV_DECLINATION_MIN_TENTHS || m->arg > NAV_DECLINATION_MAX_TENTHS) {
            ack(app, m->token, command, ACK_OUT_OF_RANGE, (uint16_t)m->arg);
            return;
        }
        sent = compass_command('D', true, m->arg);
        break;
    default:
        ack(app, m->token, command, ACK_UNKNOWN_ACTION, m->action);
        return;
    }
    ack(app, m->token, command, sent ? ACK_ACCEPTED : ACK_BUSY, (uint16_t)m->arg);
}

/* MSG_ACK VALUE of MSG_CONFIG_IMU: the gyro range in force, in deg/s */
static uint16_t range_deg_s(uint8_t range_code)
{
    return (uint16_t)(300u >> range_code);
}

static void config_imu(struct nav_app *app, const struct navmodule_msg_config_imu_t *m)
{
    uint16_t command = NAVMODULE_MSG_CONFIG_IMU_FRAME_ID;
    if (m->gyro_range > ADIS_RANGE_75 || m->filter_taps_log2 > ADIS_FILTER_TAPS_LOG2_MAX ||
        m->smpl_prd == 0) {
        ack(app, m->token, command, ACK_OUT_OF_RANGE, range_deg_s(app->gyro_range));
        return;
    }
    if (m->bias_null) {
        /* the datasheet asks for the null before range/filter changes settle */
        adis_write16(ADIS_GLOB_CMD, ADIS_GLOB_CMD_AUTONULL);
    }
    adis_write16(ADIS_SENS_AVG, adis_sens_avg(m->gyro_range, m->filter_taps_log2));
    adis_write16(ADIS_SMPL_PRD, m->smpl_prd);
    app->gyro_range = m->gyro_range;
    ack(app, m->token, command, ACK_ACCEPTED, range_deg_s(app->gyro_range));
}

static void config_sampling(struct nav_app *app, const struct navmodule_msg_config_sampling_t *m)
{
    uint16_t command = NAVMODULE_MSG_CONFIG_SAMPLING_FRAME_ID;
    if (m->rate_hz < NAV_RATE_MIN_HZ || m->rate_hz > NAV_RATE_MAX_HZ) {
        ack(app, m->token, command, ACK_OUT_OF_RANGE, app->rate.rate_hz);
        return;
    }
    hal_irq_state_t s = hal_irq_save(); /* the tick interrupt reads the divider */
    ratediv_set(&app->rate, m->rate_hz);
    hal_irq_restore(s);
    ack(app, m->token, command, ACK_ACCEPTED, m->rate_hz);
}

void nav_app_command(struct nav_app *app, uint16_t id, const uint8_t *data, uint8_t len)
{
    uint8_t token = len > 0 ? data[0] : 0;
    switch (id) {
    case NAVMODULE_MSG_RESET_FRAME_ID: {
        struct navmodule_msg_reset_t m;
        if (len != NAVMODULE_MSG_RESET_LENGTH || navmodule_msg_reset_unpack(&m, data, len) != 0) {
            ack(app, token, id, ACK_BAD_LENGTH, 0);
        } else if (m.magic != RESET_MAGIC) {
            ack(app, m.token, id, ACK_BAD_MAGIC, m.magic);
        } else {
            ack(app, m.token, id, ACK_ACCEPTED, RESET_MAGIC);
            hal_watchdog_reset();
        }
        break;
    }
    case NAVMODULE_MSG_CONFIG_COMPASS_FRAME_ID: {
        struct navmodule_msg_config_compass_t m;
        if (len != NAVMODULE_MSG_CONFIG_COMPASS_LENGTH ||
            navmodule_msg_config_compass_unpack(&m, data, len) != 0) {
            ack(app, token, id, ACK_BAD_LENGTH, 0);
        } else {
            config_compass(app, &m);
        }
        break;
    }
    case NAVMODULE_MSG_CONFIG_IMU_FRAME_ID: {
        struct navmodule_msg_config_imu_t m;
        if (len != NAVMODULE_MSG_CONFIG_IMU_LENGTH ||
            navmodule_msg_config_imu_unpack(&m, data, len) != 0) {
            ack(app, token, id, ACK_BAD_LENGTH, 0);
        } else {
            config_imu(app, &m);
        }
        break;
    }
    case NAVMODULE_MSG_CONFIG_SAMPLING_FRAME_ID: {
        struct navmodule_msg_config_sampling_t m;
        if (len != NAVMODULE_MSG_CONFIG_SAMPLING_LENGTH ||
            navmodule_msg_config_sampling_unpack(&m, data, len) != 0) {
            ack(app, token, id, ACK_BAD_LENGTH, 0);
        } else {
            config_sampling(app, &m);
        }
        break;
    }
    default:
        break;
    }
}
