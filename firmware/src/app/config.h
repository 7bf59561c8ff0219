/* config.h - build-time settings of the navigation-module application. */
#ifndef ROVNAV_APP_CONFIG_H
#define ROVNAV_APP_CONFIG_H

#define NAV_FW_MAJOR 1u
#define NAV_FW_MINOR 0u

#define NAV_RATE_DEFAULT_HZ 100u  /* master routine rate after boot */
#define NAV_RATE_MIN_HZ 1u
#define NAV_RATE_MAX_HZ 905u      /* three 92-bit frames per sample fill 250 kbit/s */

#define NAV_PRESSURE_ADC_CHANNEL 0u /* INA155 output on ADC0 (PF0) */

#define NAV_COMPASS_RATE_MIN_HZ 1
#define NAV_COMPASS_RATE_MAX_HZ 40
#define NAV_DECLINATION_MIN_TENTHS (-1800)
#define NAV_DECLINATION_MAX_TENTHS 1800

#define NAV_RX_QUEUE 4u /* command frames waiting for the main loop (power of two) */

#endif
