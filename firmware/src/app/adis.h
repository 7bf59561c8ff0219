/*
 * adis.h - ADIS16354 IMU over SPI (thesis 5.2.2, figures 5.14-5.15).
 *
 * A read request is the register address in the high byte (bit 15 clear) and don't-care low
 * byte; the word clocked back during a request is the answer to the *previous* request. Six
 * output registers therefore take seven 16-bit transfers: the first answer is discarded and
 * the seventh request only clocks out the last answer.
 * A write is 0x80|address in the high byte and one data byte in the low byte; a 16-bit
 * register is written as its low byte (even address) and then its high byte (address + 1).
 */
#ifndef ROVNAV_ADIS_H
#define ROVNAV_ADIS_H

#include <stdbool.h>
#include <stdint.h>

#define ADIS_FLASH_CNT 0x00u
#define ADIS_XGYRO_OUT 0x04u
#define ADIS_YGYRO_OUT 0x06u
#define ADIS_ZGYRO_OUT 0x08u
#define ADIS_XACCL_OUT 0x0Au
#define ADIS_YACCL_OUT 0x0Cu
#define ADIS_ZACCL_OUT 0x0Eu
#define ADIS_SMPL_PRD 0x36u
#define ADIS_SENS_AVG 0x38u
#define ADIS_GLOB_CMD 0x3Eu

#define ADIS_ND_BIT 0x8000u
#define ADIS_EA_BIT 0x4000u
#define ADIS_GLOB_CMD_AUTONULL 0x0001u
#define ADIS_FILTER_TAPS_LOG2_MAX 4u

/* gyro range codes (CAN GYRO_RANGE) */
#define ADIS_RANGE_300 0u
#define ADIS_RANGE_150 1u
#define ADIS_RANGE_75 2u

/* One burst: gyro x, y, z then accel x, y, z, in the sensor frame S, in counts. */
struct adis_sample {
    int16_t gyro_counts[3];
    int16_t accel_counts[3];
    bool gyro_new_data;   /* all three gyro words had ND */
    bool gyro_alarm;      /* any gyro word had EA */
    bool accel_new_data;
    bool accel_alarm;
};

/* Sign-extend the 14-bit two's-complement value in bits 13..0 of an output word. */
int16_t adis_value(uint16_t word);

/* Read the six output registers with seven pipelined transfers. */
void adis_read(struct adis_sample *out);

/* Write a 16-bit register: low byte at `addr`, then high byte at `addr + 1`. */
void adis_write16(uint8_t addr, uint16_t value);

/* SENS_AVG word for a range code (bits 10..8: 4 = 300, 2 = 150, 1 = 75 deg/s) and 2^N taps. */
uint16_t adis_sens_avg(uint8_t range_code, uint8_t taps_log2);

#endif
