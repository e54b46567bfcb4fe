//! Datasheet presets for the accelerometer model.
//!
//! Numbers from the manufacturers' datasheets (summarised in `docs/design/signal.md`):
//! - **ST IIS3DWB** (datasheet "IIS3DWB: ultra-wide bandwidth, low-noise, 3-axis digital
//!   vibration sensor", STMicroelectronics): ODR 26.667 kHz (taken as 80/3 kHz, 4 samples per
//!   3 of the 20 kHz model grid); frequency response flat to about
//!   6.3 kHz (the -3 dB edge used here); noise density 75 ug/sqrt(Hz) in 3-axis mode; full scale
//!   +-2/4/8/16 g selectable; 16-bit output (0.061 mg/LSB at +-2 g ... 0.488 mg/LSB at +-16 g).
//! - **ADI ADXL1002** (datasheet "ADXL1002: low noise, high frequency +-50 g MEMS
//!   accelerometer", Analog Devices): 3 dB bandwidth about 11 kHz, resonance about 21 kHz;
//!   noise density 25 ug/sqrt(Hz); +-50 g; single axis, analog output. Modelled as three such
//!   parts (a triaxial block) digitised by a 16-bit ADC over +-50 g at the project's default
//!   20 kHz. Caveat: the 11 kHz edge is above the 10 kHz Nyquist frequency of 20 kHz, so content
//!   between 9 and 11 kHz folds back, as on a DAQ without its own anti-alias filter; choose
//!   `output_rate_hz >= 22 kHz` or a lower `bandwidth_hz` to avoid it.
//! - **ideal**: no noise, bias, quantisation, saturation or gravity; only the anti-alias
//!   filter and the decimation. Its filter is an 8th-order Butterworth at 0.4 x the output rate
//!   (8 kHz at 20 kHz): a 4th order there lets enough of 11-19 kHz fold back to keep a
//!   phase dependence of the RMS of stepped signals (0.44 % vs 0.20 % with 8th order, measured
//!   in `tests/sensor_antialias.rs`). The parts' presets use a 4th order (a model choice).
//!
//! The bias numbers are assumptions, not datasheet figures (neither datasheet specifies a
//! Gauss-Markov model): a constant bias sigma of 20 mg, of the order of typical MEMS zero-g
//! offsets, and a dynamic bias of 0.5 mg with tau = 100 s, of the order of a zero-g temperature
//! drift of a few tenths of a mg per degree over a slow temperature swing.

use std::fmt;
use std::str::FromStr;

use super::error::SensorError;

/// The comma-separated names [`SensorPreset::from_str`] accepts.
pub const PRESET_NAMES: &str = "iis3dwb, adxl1002, ideal";

/// A sensor part whose datasheet numbers fill an [`AccelerometerConfig`](super::AccelerometerConfig).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SensorPreset {
    /// ST IIS3DWB, 3-axis digital vibration sensor.
    #[default]
    Iis3dwb,
    /// ADI ADXL1002, analog, digitised by a 16-bit ADC.
    Adxl1002,
    /// Band-limited but otherwise perfect.
    Ideal,
}

/// The numbers of one preset, in datasheet units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PresetDatasheet {
    /// Output data rate, Hz.
    pub output_rate_hz: f64,
    /// -3 dB bandwidth, Hz.
    pub bandwidth_hz: f64,
    /// Noise density, ug/sqrt(Hz) (1 ug = 1e-6 x 9.80665 m/s^2).
    pub noise_density_ug_per_sqrt_hz: f64,
    /// Full scale used by the preset, +-g; `None` = no saturation.
    pub full_scale_g: Option<f64>,
    /// Ranges the part offers, +-g; empty = any.
    pub selectable_full_scales_g: &'static [f64],
    /// Output resolution, bits; `None` = no quantisation.
    pub resolution_bits: Option<u32>,
    /// Constant bias sigma, mg (assumption, see module docs).
    pub constant_bias_sigma_mg: f64,
    /// Gauss-Markov bias sigma, mg (assumption).
    pub dynamic_bias_sigma_mg: f64,
    /// Gauss-Markov correlation time, s (assumption).
    pub dynamic_bias_tau_s: f64,
    /// Whether the part senses gravity.
    pub senses_gravity: bool,
    /// Order of the anti-alias Butterworth (a model choice, not a datasheet number).
    pub filter_order: usize,
}

impl SensorPreset {
    /// All presets.
    pub const ALL: [SensorPreset; 3] = [
        SensorPreset::Iis3dwb,
        SensorPreset::Adxl1002,
        SensorPreset::Ideal,
    ];

    /// The lower-case name (`iis3dwb`, `adxl1002`, `ideal`).
    pub fn name(self) -> &'static str {
        match self {
            SensorPreset::Iis3dwb => "iis3dwb",
            SensorPreset::Adxl1002 => "adxl1002",
            SensorPreset::Ideal => "ideal",
        }
    }

    /// The preset's numbers.
    pub fn datasheet(self) -> PresetDatasheet {
        match self {
            SensorPreset::Iis3dwb => PresetDatasheet {
                output_rate_hz: 80_000.0 / 3.0,
                bandwidth_hz: 6_300.0,
                noise_density_ug_per_sqrt_hz: 75.0,
                full_scale_g: Some(16.0),
                selectable_full_scales_g: &[2.0, 4.0, 8.0, 16.0],
                resolution_bits: Some(16),
                constant_bias_sigma_mg: 20.0,
                dynamic_bias_sigma_mg: 0.5,
                dynamic_bias_tau_s: 100.0,
                senses_gravity: true,
                filter_order: 4,
            },
            SensorPreset::Adxl1002 => PresetDatasheet {
                output_rate_hz: 20_000.0,
                bandwidth_hz: 11_000.0,
                noise_density_ug_per_sqrt_hz: 25.0,
                full_scale_g: Some(50.0),
                selectable_full_scales_g: &[50.0],
                resolution_bits: Some(16),
                constant_bias_sigma_mg: 20.0,
                dynamic_bias_sigma_mg: 0.5,
                dynamic_bias_tau_s: 100.0,
                senses_gravity: true,
                filter_order: 4,
            },
            SensorPreset::Ideal => PresetDatasheet {
                output_rate_hz: 20_000.0,
                bandwidth_hz: 8_000.0,
                noise_density_ug_per_sqrt_hz: 0.0,
                full_scale_g: None,
                selectable_full_scales_g: &[],
                resolution_bits: None,
                constant_bias_sigma_mg: 0.0,
                dynamic_bias_sigma_mg: 0.0,
                dynamic_bias_tau_s: 100.0,
                senses_gravity: false,
                filter_order: 8,
            },
        }
    }
}

impl fmt::Display for SensorPreset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SensorPreset {
    type Err = SensorError;

    /// Parses `iis3dwb`, `adxl1002`, `ideal` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let wanted = s.trim().to_ascii_lowercase();
        SensorPreset::ALL
            .into_iter()
            .find(|p| p.name() == wanted)
            .ok_or_else(|| SensorError::UnknownPreset {
                name: s.to_string(),
                valid: PRESET_NAMES,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_errors_list_the_valid_ones() {
        for preset in SensorPreset::ALL {
            assert_eq!(preset.name().parse::<SensorPreset>().unwrap(), preset);
            assert_eq!(preset.to_string(), preset.name());
        }
        assert_eq!(
            "IIS3DWB".parse::<SensorPreset>().unwrap(),
            SensorPreset::Iis3dwb
        );
        let err = "adxl345".parse::<SensorPreset>().unwrap_err();
        let message = err.to_string();
        assert!(message.contains("adxl345"), "{message}");
        assert!(message.contains(PRESET_NAMES), "{message}");
    }
}
