//! The streaming accelerometer: model-frame accelerations on the fine grid in, sensor samples
//! at the output data rate out.

use rand_chacha::ChaCha8Rng;

use super::adc::Digitiser;
use super::config::{AccelerometerConfig, Installation};
use super::error::SensorError;
use super::filter::MAX_FILTER_ORDER;
use super::noise::{GaussMarkovBias, NoiseStream, normal3, sensor_rng};
use super::resample::{DecimatingLowPass, DecimatingLowPassConfig};
use super::sample::{SaturatedSample, SensorSample};
use crate::physics::SensorFilterParams;
use crate::physics::SensorLocation;
use crate::physics::analog_filter::FilterDesign;

/// Where the anti-alias filter is.
#[derive(Debug, Clone)]
enum AntiAlias {
    /// A digital Butterworth on a fine grid of model accelerations, then resampling
    /// ([`Accelerometer::push`]).
    Digital(DecimatingLowPass),
    /// An analog filter modelled in the dynamics' state: the sensor is handed the filtered
    /// acceleration at its own instants ([`Accelerometer::push_filtered`]).
    InModel {
        next_index: u64,
        start_time_s: f64,
        delay_s: f64,
    },
}

/// One accelerometer. Per output sample, in this order: mounting (model -> sensor axes), the
/// unit's installation (gain error and misalignment, [`Installation`]; gravity too),
/// anti-alias Butterworth (analog, in the model state, or digital on a fine grid), sampling at
/// `t_n = t0 + n / ODR`, then gravity,
/// constant bias, Gauss-Markov bias and white noise, then saturation and quantisation.
/// Gravity and biases are added after the filter: they are constant or slow, so the unit DC
/// gain of the filter would pass them unchanged, and adding them after avoids a start-up step
/// response. White noise is added at the output rate with sigma = density x sqrt(bandwidth).
#[derive(Debug, Clone)]
pub struct Accelerometer {
    config: AccelerometerConfig,
    anti_alias: AntiAlias,
    constant_bias_mps2: [f64; 3],
    /// `gain R` of the unit's installation; `None` when nominal (the step is skipped).
    installation: Option<[[f64; 3]; 3]>,
    back_end: BackEnd,
}

impl Accelerometer {
    /// Sensor 0 of the run seeded `seed`, fed at `internal_rate_hz` (first fine sample at t = 0).
    pub fn new(
        config: &AccelerometerConfig,
        internal_rate_hz: f64,
        seed: u64,
    ) -> Result<Self, SensorError> {
        Self::new_for_sensor(config, internal_rate_hz, seed, 0)
    }

    /// Sensor `sensor_index` of the run seeded `seed`: its random streams are disjoint from
    /// every other sensor's (see [`NoiseStream`]).
    pub fn new_for_sensor(
        config: &AccelerometerConfig,
        internal_rate_hz: f64,
        seed: u64,
        sensor_index: u64,
    ) -> Result<Self, SensorError> {
        config.validate()?;
        let decimator = Self::digital_anti_alias(config, internal_rate_hz)?;
        Ok(Self::with_anti_alias(
            config,
            AntiAlias::Digital(decimator),
            seed,
            sensor_index,
        ))
    }

    /// Sensor `sensor_index` of the run seeded `seed` whose anti-alias filter is modelled in the
    /// dynamics' state ([`Self::model_filter`]); first output at t = 0. Fed by
    /// [`Self::push_filtered`].
    pub fn new_in_model(
        config: &AccelerometerConfig,
        seed: u64,
        sensor_index: u64,
    ) -> Result<Self, SensorError> {
        config.validate()?;
        if config.filter_order < 2 {
            return Err(SensorError::FilterOrder {
                field: "filter_order",
                order: config.filter_order,
                max: MAX_FILTER_ORDER,
            });
        }
        let delay_s = FilterDesign::butterworth(config.bandwidth_hz, config.filter_order as u32)
            .group_delay_dc_s();
        Ok(Self::with_anti_alias(
            config,
            AntiAlias::InModel {
                next_index: 0,
                start_time_s: 0.0,
                delay_s,
            },
            seed,
            sensor_index,
        ))
    }

    /// The analog anti-alias filter of this sensor at `location`, for the model's state
    /// (`rates`: see [`SensorFilterParams::rates`]).
    pub fn model_filter(
        config: &AccelerometerConfig,
        location: SensorLocation,
        rates: bool,
    ) -> SensorFilterParams {
        SensorFilterParams {
            location,
            cutoff_hz: config.bandwidth_hz,
            order: config.filter_order as u32,
            rates,
        }
    }

    fn digital_anti_alias(
        config: &AccelerometerConfig,
        internal_rate_hz: f64,
    ) -> Result<DecimatingLowPass, SensorError> {
        DecimatingLowPass::new(&DecimatingLowPassConfig {
            input_rate_hz: internal_rate_hz,
            output_rate_hz: config.output_rate_hz,
            cutoff_hz: config.bandwidth_hz,
            filter_order: config.filter_order,
        })
        .map_err(|err| match err {
            SensorError::NotPositive {
                field: "input_rate_hz",
                value,
            } => SensorError::NotPositive {
                field: "internal_rate_hz",
                value,
            },
            SensorError::CutoffNotBelowNyquist {
                cutoff_hz,
                input_rate_hz,
                ..
            } => SensorError::CutoffNotBelowNyquist {
                field: "bandwidth_hz",
                cutoff_hz,
                input_rate_hz,
            },
            other => other,
        })
    }

    fn with_anti_alias(
        config: &AccelerometerConfig,
        anti_alias: AntiAlias,
        seed: u64,
        sensor_index: u64,
    ) -> Self {
        let mut bias_rng = sensor_rng(seed, sensor_index, NoiseStream::ConstantBias);
        let constant_bias_mps2 = if config.constant_bias_sigma_mps2 > 0.0 {
            normal3(&mut bias_rng, config.constant_bias_sigma_mps2)
        } else {
            [0.0; 3]
        };
        let installation =
            (!config.installation.is_nominal()).then(|| config.installation.matrix());
        let mut gravity_mps2 = config.gravity.reading_at_rest_mps2();
        if let Some(matrix) = &installation {
            gravity_mps2 = Installation::apply(matrix, gravity_mps2);
        }
        let offset_mps2 = std::array::from_fn(|i| gravity_mps2[i] + constant_bias_mps2[i]);
        let dynamic_bias = GaussMarkovBias::new(
            config.dynamic_bias_sigma_mps2,
            config.dynamic_bias_tau_s,
            1.0 / config.output_rate_hz,
            sensor_rng(seed, sensor_index, NoiseStream::DynamicBias),
        );
        Self {
            config: config.clone(),
            anti_alias,
            constant_bias_mps2,
            installation,
            back_end: BackEnd {
                digitiser: Digitiser::new(config.full_scale_mps2(), config.resolution_bits),
                offset_mps2,
                dynamic_bias,
                white_sigma_mps2: config.noise_sigma_mps2(),
                white_rng: sensor_rng(seed, sensor_index, NoiseStream::White),
                saturation_counts: [0; 3],
                last_saturations: Vec::new(),
            },
        }
    }

    /// Sets the time of the first fine-grid sample, s (output `n` is at
    /// `start_time_s + n / output_rate_hz`).
    pub fn with_start_time_s(mut self, start_time_s: f64) -> Self {
        self.anti_alias = match self.anti_alias {
            AntiAlias::Digital(d) => AntiAlias::Digital(d.with_start_time_s(start_time_s)),
            AntiAlias::InModel {
                next_index,
                delay_s,
                ..
            } => AntiAlias::InModel {
                next_index,
                start_time_s,
                delay_s,
            },
        };
        self
    }

    /// Whether the anti-alias filter is modelled in the dynamics' state.
    pub fn filters_in_model(&self) -> bool {
        matches!(self.anti_alias, AntiAlias::InModel { .. })
    }

    /// Instant of output sample `index`, s.
    pub fn time_of_sample_s(&self, index: u64) -> f64 {
        match &self.anti_alias {
            AntiAlias::Digital(d) => d.time_of_output_s(index),
            AntiAlias::InModel { start_time_s, .. } => {
                start_time_s + index as f64 / self.config.output_rate_hz
            }
        }
    }

    /// Takes model-frame accelerations already through the analog anti-alias filter, one per
    /// output instant of this sensor in order (sample `samples_emitted()` first), and appends
    /// the sensor samples to `out`. A disabled sensor, or one with a digital filter, appends
    /// nothing (use [`Self::push`]).
    pub fn push_filtered(&mut self, filtered_model_mps2: &[[f64; 3]], out: &mut Vec<SensorSample>) {
        self.back_end.last_saturations.clear();
        if !self.config.enabled {
            return;
        }
        let (first, start_time_s) = match &mut self.anti_alias {
            AntiAlias::InModel {
                next_index,
                start_time_s,
                ..
            } => {
                let first = *next_index;
                *next_index += filtered_model_mps2.len() as u64;
                (first, *start_time_s)
            }
            AntiAlias::Digital(_) => return,
        };
        let mounting = self.config.mounting;
        let rate = self.config.output_rate_hz;
        let installation = self.installation;
        for (k, a) in filtered_model_mps2.iter().enumerate() {
            let index = first + k as u64;
            let time_s = start_time_s + index as f64 / rate;
            let mut sensed = mounting.apply(*a);
            if let Some(matrix) = &installation {
                sensed = Installation::apply(matrix, sensed);
            }
            out.push(self.back_end.convert(index, time_s, sensed));
        }
    }

    /// Feeds fine-grid model-frame accelerations (m/s^2, consecutive samples at the internal
    /// rate) and appends the sensor samples that fall in them to `out`. Chunk boundaries do not
    /// matter. A disabled sensor appends nothing. The samples of this call that clamped at full
    /// scale are then in [`Accelerometer::saturations_of_last_push`].
    pub fn push(&mut self, accel_model_mps2: &[[f64; 3]], out: &mut Vec<SensorSample>) {
        self.back_end.last_saturations.clear();
        if !self.config.enabled {
            return;
        }
        let mounting = self.config.mounting;
        let installation = self.installation;
        let AntiAlias::Digital(decimator) = &mut self.anti_alias else {
            return;
        };
        let back_end = &mut self.back_end;
        // Mount in place chunk-wise to keep the decimator's loop free of per-sample branches.
        let mut mounted = [[0.0; 3]; 256];
        for chunk in accel_model_mps2.chunks(mounted.len()) {
            for (m, a) in mounted.iter_mut().zip(chunk) {
                *m = mounting.apply(*a);
            }
            // Linear and time-invariant like the filter, so applying it before is the same.
            if let Some(matrix) = &installation {
                for m in mounted.iter_mut().take(chunk.len()) {
                    *m = Installation::apply(matrix, *m);
                }
            }
            decimator.push_with(&mounted[..chunk.len()], |index, time_s, filtered| {
                out.push(back_end.convert(index, time_s, filtered));
            });
        }
    }

    /// Changes the white-noise density while the sensor runs (e.g. a ROS parameter set); the
    /// next output sample uses it. On error nothing changes.
    pub fn set_noise_density_mps2_per_sqrt_hz(&mut self, density: f64) -> Result<(), SensorError> {
        let mut config = self.config.clone();
        config.noise_density_mps2_per_sqrt_hz = density;
        config.validate()?;
        self.back_end.white_sigma_mps2 = config.noise_sigma_mps2();
        self.config = config;
        Ok(())
    }

    /// Per-sample white-noise sigma, m/s^2 (density x sqrt(bandwidth)); sigma^2 goes on the
    /// IMU covariance diagonal.
    pub fn noise_sigma_mps2(&self) -> f64 {
        self.back_end.white_sigma_mps2
    }

    /// Samples clamped at full scale so far, per sensor axis.
    pub fn saturation_counts(&self) -> [u64; 3] {
        self.back_end.saturation_counts
    }

    /// The samples of the last [`Accelerometer::push`] that clamped at full scale, in stream
    /// order (empty when none did). The engine pushes once per block, so after
    /// `Gearbox::advance` these are the block's clamped samples: callers can attribute clipping
    /// to the exact samples (a feature window, a report period) without re-deriving it from the
    /// values.
    pub fn saturations_of_last_push(&self) -> &[SaturatedSample] {
        &self.back_end.last_saturations
    }

    /// Samples emitted so far (the stream index of the next one).
    pub fn samples_emitted(&self) -> u64 {
        match &self.anti_alias {
            AntiAlias::Digital(d) => d.outputs_emitted(),
            AntiAlias::InModel { next_index, .. } => *next_index,
        }
    }

    /// The constant bias drawn for this run, sensor axes, m/s^2.
    pub fn constant_bias_mps2(&self) -> [f64; 3] {
        self.constant_bias_mps2
    }

    /// The configuration.
    pub fn config(&self) -> &AccelerometerConfig {
        &self.config
    }

    /// Output data rate, Hz.
    pub fn output_rate_hz(&self) -> f64 {
        self.config.output_rate_hz
    }

    /// Lag of slow content behind the sample instants (the anti-alias filter's DC group
    /// delay), s.
    pub fn filter_delay_s(&self) -> f64 {
        match &self.anti_alias {
            AntiAlias::Digital(d) => d.delay_s(),
            AntiAlias::InModel { delay_s, .. } => *delay_s,
        }
    }

    /// The digital resampler (filter design, ratio, counts); `None` when the filter is in the
    /// model.
    pub fn decimator(&self) -> Option<&DecimatingLowPass> {
        match &self.anti_alias {
            AntiAlias::Digital(d) => Some(d),
            AntiAlias::InModel { .. } => None,
        }
    }

    /// Quantisation step, m/s^2, if quantising.
    pub fn lsb_mps2(&self) -> Option<f64> {
        self.back_end.digitiser.lsb_mps2()
    }

    /// Full scale, m/s^2, if saturating.
    pub fn full_scale_mps2(&self) -> Option<f64> {
        self.back_end.digitiser.full_scale_mps2()
    }
}

/// The stages after the anti-alias filter: offsets, noise, saturation, quantisation.
#[derive(Debug, Clone)]
struct BackEnd {
    digitiser: Digitiser,
    /// Gravity plus constant bias, sensor axes, m/s^2.
    offset_mps2: [f64; 3],
    dynamic_bias: GaussMarkovBias,
    white_sigma_mps2: f64,
    white_rng: ChaCha8Rng,
    saturation_counts: [u64; 3],
    /// The samples clamped during the last push.
    last_saturations: Vec<SaturatedSample>,
}

impl BackEnd {
    #[inline]
    fn convert(&mut self, index: u64, time_s: f64, filtered: [f64; 3]) -> SensorSample {
        let bias = self.dynamic_bias.next_mps2();
        let noise = if self.white_sigma_mps2 > 0.0 {
            normal3(&mut self.white_rng, self.white_sigma_mps2)
        } else {
            [0.0; 3]
        };
        let mut clamped = [false; 3];
        let accel_mps2 = std::array::from_fn(|axis| {
            let analog = filtered[axis] + self.offset_mps2[axis] + bias[axis] + noise[axis];
            let (digital, saturated) = self.digitiser.convert(analog);
            self.saturation_counts[axis] += u64::from(saturated);
            clamped[axis] = saturated;
            digital
        });
        if clamped.iter().any(|&c| c) {
            self.last_saturations.push(SaturatedSample {
                index,
                axes: clamped,
            });
        }
        SensorSample {
            index,
            time_s,
            accel_mps2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_internal_rates_that_cannot_carry_the_bandwidth() {
        let config = AccelerometerConfig::default();
        let err = Accelerometer::new(&config, 10_000.0, 1).unwrap_err();
        // 10 kHz grid: the 26.667 kHz ODR would need upsampling.
        assert!(err.to_string().contains("output_rate_hz"), "{err}");
        let err = Accelerometer::new(&config, -5.0, 1).unwrap_err();
        assert!(err.to_string().contains("internal_rate_hz"), "{err}");
        let slow = AccelerometerConfig {
            output_rate_hz: 10_000.0,
            ..config
        };
        let err = Accelerometer::new(&slow, 12_000.0, 1).unwrap_err();
        assert!(err.to_string().contains("bandwidth_hz"), "{err}");
    }
}
