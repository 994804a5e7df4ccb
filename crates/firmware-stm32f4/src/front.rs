//! The analog front end: the strain gauge and the PVDF film on ADC1, read as volts through the
//! firmware's sensor traits ([`ForceSensor`], [`RateSensor`]).
//!
//! Scale: `V = counts × VDDA / 4095` (12 bits), VDDA in volts as the HAL measured it at start-up
//! from VREFINT and its factory calibration. The film channel's front end adds VDDA/2 so that the
//! film's bipolar signal fits the ADC's 0 … VDDA; it is taken off here.

use core::convert::Infallible;

use piezogrip_firmware::hal::{ErrorType, ForceSensor, RateSensor};
use piezogrip_firmware::units::Volts;
use stm32f4xx_hal::adc::config::{AdcConfig, Clock, Resolution, SampleTime};
use stm32f4xx_hal::adc::Adc;
use stm32f4xx_hal::gpio::{Analog, PB0, PB1};
use stm32f4xx_hal::pac::ADC1;
use stm32f4xx_hal::rcc::Rcc;

/// Full scale of a 12-bit conversion, counts.
const FULL_SCALE: f32 = 4095.0;
/// Sampling time per conversion: 112 ADC cycles (+ 12 for the conversion) at 21 MHz ≈ 5.9 µs,
/// generous for the op-amp outputs that drive both channels.
const SAMPLE_TIME: SampleTime = SampleTime::Cycles_112;

/// ADC1 with the gauge on PB0 (IN8) and the film on PB1 (IN9).
pub struct Front {
    adc: Adc<ADC1>,
    gauge: PB0<Analog>,
    film: PB1<Analog>,
    /// Volts per count, V.
    volts_per_count: f32,
    /// The film channel's level shift, V (VDDA/2).
    film_offset: f32,
}

impl Front {
    /// ADC1 at PCLK2/4 (21 MHz at PCLK2 = 84 MHz: the limit is 36 MHz), 12 bits, calibrated.
    pub fn new(adc: ADC1, gauge: PB0, film: PB1, rcc: &mut Rcc) -> Self {
        let config = AdcConfig::default()
            .clock(Clock::Pclk2_div_4)
            .resolution(Resolution::Twelve);
        let adc = Adc::new(adc, true, config, rcc);
        let vdda = adc.reference_voltage() as f32 * 1.0e-3; // mV → V
        Self {
            adc,
            gauge: gauge.into_analog(),
            film: film.into_analog(),
            volts_per_count: vdda / FULL_SCALE,
            film_offset: 0.5 * vdda,
        }
    }
}

impl ErrorType for Front {
    /// A started conversion always ends (the ADC's sequencer), so reading cannot fail.
    type Error = Infallible;
}

impl ForceSensor for Front {
    fn read_strain_gauge(&mut self) -> Result<Volts<f32>, Infallible> {
        let counts = self.adc.convert(&self.gauge, SAMPLE_TIME);
        Ok(Volts(f32::from(counts) * self.volts_per_count))
    }
}

impl RateSensor for Front {
    fn read_pvdf(&mut self) -> Result<Volts<f32>, Infallible> {
        let counts = self.adc.convert(&self.film, SAMPLE_TIME);
        Ok(Volts(
            f32::from(counts) * self.volts_per_count - self.film_offset,
        ))
    }
}
