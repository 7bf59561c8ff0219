/* test_adis.c - sign extension, the seven-transfer pipelined burst, register writes. */
#include "../../src/app/adis.h"
#include "fake_world.h"
#include "tinytest.h"

static struct host_hal hal;
static struct fake_world w;

static void sign_extension(void)
{
    TT_EQ(adis_value(0x0000), 0);
    TT_EQ(adis_value(0x0001), 1);
    TT_EQ(adis_value(0x1FFF), 8191);
    TT_EQ(adis_value(0x2000), -8192);
    TT_EQ(adis_value(0x3FFF), -1);
    TT_EQ(adis_value(0x8000u | 0x3FFF), -1);  /* ND does not leak into the value */
    TT_EQ(adis_value(0xC000u | 0x2001), -8191); /* nor does EA */
    TT_EQ(adis_value(0x8000u | 0x0F00), 0x0F00);
}

static void pipelined_burst(void)
{
    fake_install(&hal, &w);
    const uint16_t values[6] = {100, 0x3FFF /* -1 */, 0x2000 /* -8192 */, 1, 2162, 0x1FFF};
    for (uint8_t i = 0; i < 6; i++) w.regs[(ADIS_XGYRO_OUT + 2u * i) / 2u] = ADIS_ND_BIT | values[i];
    struct adis_sample s;
    adis_read(&s);
    TT_EQ(w.spi_count, 7);
    TT_EQ(w.spi_log[0], ADIS_XGYRO_OUT << 8);
    TT_EQ(w.spi_log[5], ADIS_ZACCL_OUT << 8);
    TT_EQ(w.spi_log[6], ADIS_FLASH_CNT << 8); /* the seventh only clocks out ZACCL */
    TT_EQ(s.gyro_counts[0], 100);
    TT_EQ(s.gyro_counts[1], -1);
    TT_EQ(s.gyro_counts[2], -8192);
    TT_EQ(s.accel_counts[0], 1);
    TT_EQ(s.accel_counts[1], 2162);
    TT_EQ(s.accel_counts[2], 8191);
    TT_TRUE(s.gyro_new_data && s.accel_new_data);
    TT_TRUE(!s.gyro_alarm && !s.accel_alarm);
}

static void new_data_and_alarm_per_frame(void)
{
    fake_install(&hal, &w);
    for (uint8_t i = 0; i < 6; i++) w.regs[(ADIS_XGYRO_OUT + 2u * i) / 2u] = ADIS_ND_BIT;
    w.regs[ADIS_YACCL_OUT / 2u] = 5;                          /* no ND on one accel axis */
    w.regs[ADIS_ZGYRO_OUT / 2u] = ADIS_ND_BIT | ADIS_EA_BIT;  /* alarm on one gyro axis */
    struct adis_sample s;
    adis_read(&s);
    TT_TRUE(s.gyro_new_data);
    TT_TRUE(!s.accel_new_data);
    TT_TRUE(s.gyro_alarm);
    TT_TRUE(!s.accel_alarm);
    TT_EQ(s.accel_counts[1], 5);
}

static void register_write(void)
{
    fake_install(&hal, &w);
    adis_write16(ADIS_SENS_AVG, 0x0203);
    TT_EQ(w.spi_count, 2);
    TT_EQ(w.spi_log[0], 0x8000u | (ADIS_SENS_AVG << 8) | 0x03); /* low byte first */
    TT_EQ(w.spi_log[1], 0x8000u | ((ADIS_SENS_AVG + 1u) << 8) | 0x02);
    TT_EQ(w.regs[ADIS_SENS_AVG / 2u], 0x0203);
    TT_EQ(adis_sens_avg(ADIS_RANGE_300, 0), 0x0400);
    TT_EQ(adis_sens_avg(ADIS_RANGE_150, 2), 0x0202);
    TT_EQ(adis_sens_avg(ADIS_RANGE_75, 4), 0x0104);
}

void test_adis_all(void);
void test_adis_all(void)
{
    TT_RUN(sign_extension);
    TT_RUN(pipelined_burst);
    TT_RUN(new_data_and_alarm_per_frame);
    TT_RUN(register_write);
}
