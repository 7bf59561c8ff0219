/* adis.c - ADIS16354 pipelined burst read and register writes (see adis.h). */
#include "adis.h"

#include "../hal/hal.h"

static const uint8_t BURST[6] = {ADIS_XGYRO_OUT, ADIS_YGYRO_OUT, ADIS_ZGYRO_OUT,
                                 ADIS_XACCL_OUT, ADIS_YACCL_OUT, ADIS_ZACCL_OUT};

int16_t adis_value(uint16_t word)
{
    /* flip the sign bit (13) and subtract it back: copies bit 13 into bits 14 and 15 */
    return (int16_t)((int16_t)((word & 0x3FFFu) ^ 0x2000u) - 0x2000);
}

void adis_read(struct adis_sample *out)
{
    uint16_t words[6];
    /* request 0's answer is stale (whatever was asked last time): discard it */
    (void)hal_spi_transfer16((uint16_t)BURST[0] << 8);
    for (uint8_t i = 1; i <= 6; i++) {
        /* the 7th request only clocks out ZACCL; it asks for FLASH_CNT, not an output
         * register, so the read does not clear an output's new-data bit before the next burst */
        uint16_t request = (uint16_t)(i < 6 ? BURST[i] : ADIS_FLASH_CNT) << 8;
        words[i - 1] = hal_spi_transfer16(request);
    }
    uint16_t nd_gyro = ADIS_ND_BIT, ea_gyro = 0, nd_accel = ADIS_ND_BIT, ea_accel = 0;
    for (uint8_t i = 0; i < 3; i++) {
        out->gyro_counts[i] = adis_value(words[i]);
        out->accel_counts[i] = adis_value(words[i + 3]);
        nd_gyro &= words[i];
        ea_gyro |= words[i];
        nd_accel &= words[i + 3];
        ea_accel |= words[i + 3];
    }
    out->gyro_new_data = (nd_gyro & ADIS_ND_BIT) != 0;
    out->gyro_alarm = (ea_gyro & ADIS_EA_BIT) != 0;
    out->accel_new_data = (nd_accel & ADIS_ND_BIT) != 0;
    out->accel_alarm = (ea_accel & ADIS_EA_BIT) != 0;
}

void adis_write16(uint8_t addr, uint16_t value)
{
    (void)hal_spi_transfer16((uint16_t)(0x8000u | ((uint16_t)(addr & 0x3Fu) << 8) | (value & 0xFFu)));
    (void)hal_spi_transfer16(
        (uint16_t)(0x8000u | ((uint16_t)((addr + 1u) & 0x3Fu) << 8) | (value >> 8)));
}

uint16_t adis_sens_avg(uint8_t range_code, uint8_t taps_log2)
{
    static const uint8_t RANGE_BITS[3] = {0x04u, 0x02u, 0x01u};
    return (uint16_t)(((uint16_t)RANGE_BITS[range_code % 3u] << 8) | (taps_log2 & 0x07u));
}
