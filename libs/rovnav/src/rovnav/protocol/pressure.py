"""The pressure chain of thesis 5.1.6 and 5.4: 19C100PA4K (0-100 psi absolute, 0-50 mV at 5 V),
INA155 gain 50, 10-bit ADC with the internal 2.56 V reference, depth by equation 5.3."""

from __future__ import annotations

ADC_REF_V = 2.56
ADC_FULL_SCALE = 1023
AMP_GAIN = 50.0
SENSOR_FULL_SCALE_PSI = 100.0
SENSOR_FULL_SCALE_V = 0.050
PA_PER_PSI = 6894.0  # the thesis's rounding of 6894.757
SEAWATER_GAMMA_N_M3 = 10050.0
STANDARD_ATMOSPHERE_PA = 101325.0

# 0.1 psi per count (thesis 5.1.6).
PA_PER_COUNT = (ADC_REF_V * SENSOR_FULL_SCALE_PSI * PA_PER_PSI
                / (ADC_FULL_SCALE * AMP_GAIN * SENSOR_FULL_SCALE_V))
MAX_DEPTH_M = (SENSOR_FULL_SCALE_PSI * PA_PER_PSI - STANDARD_ATMOSPHERE_PA) / SEAWATER_GAMMA_N_M3  # ~58.5 m


def adc_to_pa(adc: int | float) -> float:
    """Absolute pressure for an ADC reading."""
    return float(adc) * PA_PER_COUNT


def depth_m(adc: int | float, surface_pa: float = STANDARD_ATMOSPHERE_PA,
            gamma_n_m3: float = SEAWATER_GAMMA_N_M3) -> float:
    """Equation 5.3: z = ADC*2.56*100*6894 / (1023*50*0.05*gamma) - p_atm/gamma."""
    return (adc_to_pa(adc) - surface_pa) / gamma_n_m3


def pa_to_adc(pressure_pa: float) -> int:
    """The ADC count the chain produces for an absolute pressure (for the simulator)."""
    # The amplifier tops out at 2.5 V, i.e. 999 counts (thesis 5.1.6).
    counts = round(pressure_pa / PA_PER_COUNT)
    return max(0, min(999, counts))
