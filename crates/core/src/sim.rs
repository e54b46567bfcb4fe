//! The gearbox engine: the dynamics, the accelerometers on the bearing housings and the fault
//! features, advanced together in blocks of output samples. The node, `simulate` and the
//! dataset generator all drive this one engine; it takes its configuration, inputs and seed as
//! arguments and knows nothing of ROS, clocks or files.
//!
//! Rates. The model's own outputs come at `simulation.sample_rate_hz` (default 20 kHz). Each
//! fitted sensor's anti-alias filter is an analog Butterworth modelled in the dynamics' state
//! (docs/design/physics.md section 8.2), so the filtered acceleration is exact at every instant
//! the dynamics reaches, with no fine grid. A sensor whose clock falls on the model's grid
//! (output rate = model rate / k) takes every k-th model sample. A clock commensurate with the
//! grid (the IIS3DWB's 80/3 kHz: 4 samples every 3 model samples) is sampled between the model
//! samples by the dynamics itself (`physics::off_grid`: the same RK4 over the part of the
//! sample, an output map in the fast mode), exactly and at about the grid case's cost. Any
//! other clock (e.g. 80/3 kHz against a 21 kHz model, or two sensors on different off-grid
//! clocks) makes the dynamics run at twice the model rate (half the RK4 steps per sample: the
//! same steps) and the sensor's instants are filled by quintic Hermite interpolation of the
//! filtered acceleration and its two time derivatives, which the filter states give exactly;
//! the interpolation error is about `(2 pi f / 40 kHz)^6 / 46080` of a line at `f` (2e-5 at the
//! IIS3DWB's 6.3 kHz corner, 1e-9 at 1 kHz), far below the sensor noise.
//!
//! Around the engine: [`retime`] puts model samples on a sensor's clock, [`csv`] is the CSV
//! schema of `simulate`, [`offline`] drives the engine for `simulate`, and [`sink`] is the one
//! trait every destination of the output implements.

pub mod csv;
pub mod offline;
pub mod retime;
pub mod sink;

use crate::config::GearboxConfig;
use crate::physics::{
    DynamicsSample, DynamicsSimulator, GearSide, InputSchedule, OffGridClock, OffGridSample,
    PhysicsError, SensorLocation,
};
use crate::sensor::{Accelerometer, SensorError, SensorSample};
use crate::signal::{FeatureExtractor, FeatureSet, SignalError};

/// Errors of the engine.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The physics rejected a configuration or an input.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    /// A sensor configuration is invalid.
    #[error("sensor.{side}: {source}")]
    Sensor {
        /// Which sensor.
        side: &'static str,
        /// The cause.
        source: SensorError,
    },
    /// The feature configuration is invalid.
    #[error("features: {0}")]
    Features(#[from] SignalError),
}

/// One fitted accelerometer and the features computed from it.
#[derive(Debug)]
struct Channel {
    side: GearSide,
    location: SensorLocation,
    sensor: Accelerometer,
    /// Index of this sensor's filter in the model state (`DynamicsSample::sensor_filtered_accel`).
    filter_slot: usize,
    /// Dynamics samples per sensor sample, when that is a whole number.
    whole_ratio: Option<u64>,
    /// Dynamics samples per sensor sample.
    ratio: f64,
    /// Whether the dynamics samples this sensor on its own clock (off the model grid; the
    /// simulator's off-grid samples) rather than at dynamics samples.
    clocked: bool,
    extractor: FeatureExtractor,
    axis: usize,
    /// Scratch: the filtered accelerations at this block's sensor instants, the features'
    /// input and the tracked shaft angles.
    filtered: Vec<[f64; 3]>,
    signal: Vec<f64>,
    angles: Vec<f64>,
}

/// What one call to [`Gearbox::advance`] produced.
#[derive(Debug, Default, Clone)]
pub struct Block {
    /// The model's samples at `simulation.sample_rate_hz`.
    pub model: Vec<DynamicsSample>,
    /// Sensor samples: `[driver, driven]` (empty for a sensor that is not fitted).
    pub sensors: [Vec<SensorSample>; 2],
    /// What each sensor took, one per sensor sample: the model-frame (x, y, z = 0)
    /// acceleration at its location through its analog anti-alias filter, before mounting,
    /// offsets, noise and the ADC, m/s^2.
    pub sensor_inputs: [Vec<[f64; 3]>; 2],
    /// Feature windows completed in this block: (sensor side, features).
    pub features: Vec<(GearSide, FeatureSet)>,
}

impl Block {
    /// Empties the block, keeping its buffers.
    pub fn clear(&mut self) {
        self.model.clear();
        self.sensors[0].clear();
        self.sensors[1].clear();
        self.sensor_inputs[0].clear();
        self.sensor_inputs[1].clear();
        self.features.clear();
    }
}

/// The engine.
#[derive(Debug)]
pub struct Gearbox {
    dynamics: DynamicsSimulator,
    /// Dynamics samples per model sample (1, or 2 when a sensor's clock is off the model grid).
    fine_per_model: usize,
    fine_rate_hz: f64,
    model_rate_hz: f64,
    channels: Vec<Channel>,
    tracked_gear: GearSide,
    fine: Vec<DynamicsSample>,
    /// The last dynamics sample of the previous block (for interpolation across blocks).
    previous_fine: Option<DynamicsSample>,
    /// Index (since t = 0) of the first dynamics sample of the next block.
    next_fine_index: u64,
    fine_in_model: usize,
    /// Scratch: the dynamics' off-grid clock samples of this block.
    off_grid_samples: Vec<OffGridSample>,
}

/// Whether `value` is a whole number (to 1e-9 relative).
fn whole(value: f64) -> Option<u64> {
    let rounded = value.round();
    ((value - rounded).abs() <= 1e-9 * value && rounded >= 1.0).then_some(rounded as u64)
}

/// What the engine's consumers read from the model samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelOutputs {
    /// Everything the configuration asks for (`simulate`'s CSV writes the band-limited model
    /// kinematics when `band_limit.enabled`).
    AsConfigured,
    /// The ground truth only (inputs, mesh, contacts, angles; point kinematics): the
    /// band-limiting filter states are left out whatever `band_limit.enabled` says. For the
    /// node and dataset runs, whose measured quantities all come from the sensors (which
    /// band-limit their inputs with their own analog filters); it saves most of the state.
    GroundTruth,
}

impl Gearbox {
    /// Builds the engine for `config` with `schedule` as its inputs, and simulates the settling
    /// time (dropped from outputs).
    pub fn new(config: &GearboxConfig, schedule: InputSchedule) -> Result<Self, SimError> {
        Self::with_outputs(config, schedule, ModelOutputs::AsConfigured)
    }

    /// [`Self::new`] computing only the model outputs `outputs` names.
    pub fn with_outputs(
        config: &GearboxConfig,
        schedule: InputSchedule,
        outputs: ModelOutputs,
    ) -> Result<Self, SimError> {
        let fitted: Vec<GearSide> = [GearSide::Driver, GearSide::Driven]
            .into_iter()
            .filter(|&side| config.sensors.side(side).enabled)
            .collect();
        let model_rate_hz = config.simulation.sample_rate_hz;
        let oversampling = config.simulation.oversampling as usize;
        let mut sensors = Vec::new();
        for (slot, &side) in fitted.iter().enumerate() {
            let sensor_config = config.accelerometer_config(side);
            let sensor = Accelerometer::new_in_model(
                &sensor_config,
                config.sensors.seed,
                side.index() as u64,
            )
            .map_err(|source| SimError::Sensor {
                side: side.as_str(),
                source,
            })?;
            sensors.push((slot, side, sensor_config, sensor));
        }
        // A clock off the model grid: when all such sensors share one clock commensurate with
        // the grid (the IIS3DWB's 80/3 kHz against 20 kHz), the dynamics samples it exactly
        // between its samples (physics::off_grid); else it is interpolated on a grid twice as
        // fine (same RK4 steps).
        let off_grid_rates: Vec<f64> = sensors
            .iter()
            .map(|(.., c, _)| c.output_rate_hz)
            .filter(|&rate| whole(model_rate_hz / rate).is_none())
            .collect();
        let clock = off_grid_rates
            .first()
            .filter(|&&rate| off_grid_rates.iter().all(|&r| r == rate))
            .and_then(|&rate| {
                let slots = sensors
                    .iter()
                    .filter(|(.., c, _)| c.output_rate_hz == rate)
                    .map(|(slot, ..)| *slot)
                    .collect();
                OffGridClock::from_rates(model_rate_hz, rate, slots)
            });
        let off_grid = !off_grid_rates.is_empty() && clock.is_none();
        let fine_per_model = if off_grid && oversampling.is_multiple_of(2) {
            2
        } else {
            1
        };
        let mut dynamics_config = config.clone();
        dynamics_config.simulation.sample_rate_hz = model_rate_hz * fine_per_model as f64;
        dynamics_config.simulation.oversampling = (oversampling / fine_per_model) as u32;
        if outputs == ModelOutputs::GroundTruth {
            dynamics_config.dynamics.band_limit.enabled = false;
        }
        let fine_rate_hz = dynamics_config.simulation.sample_rate_hz;
        // A sensor off the dynamics' grid is interpolated from the filter's value and rates.
        dynamics_config.dynamics.sensor_filters = sensors
            .iter()
            .map(|(_, side, c, _)| {
                let on_grid = whole(fine_rate_hz / c.output_rate_hz).is_some() || clock.is_some();
                Accelerometer::model_filter(c, config.sensor_location(*side), !on_grid)
            })
            .collect();
        let mut dynamics = dynamics_config.dynamics_simulator(schedule)?;
        let clocked_slots = clock.as_ref().map_or(Vec::new(), |c| c.slots.clone());
        if let Some(clock) = clock {
            dynamics.set_off_grid_clock(clock)?;
        }
        dynamics.settle()?;
        let tracked_gear = config.crack.gear;
        let mut channels = Vec::new();
        for (filter_slot, side, sensor_config, sensor) in sensors {
            let extractor =
                FeatureExtractor::new(config.feature_config(sensor.output_rate_hz()), 0.0)?;
            let ratio = fine_rate_hz / sensor_config.output_rate_hz;
            channels.push(Channel {
                side,
                location: config.sensor_location(side),
                sensor,
                filter_slot,
                whole_ratio: whole(ratio),
                ratio,
                clocked: clocked_slots.contains(&filter_slot),
                extractor,
                axis: config.features.axis.index(),
                filtered: Vec::new(),
                signal: Vec::new(),
                angles: Vec::new(),
            });
        }
        Ok(Self {
            dynamics,
            fine_per_model,
            fine_rate_hz,
            model_rate_hz,
            channels,
            tracked_gear,
            fine: Vec::new(),
            previous_fine: None,
            next_fine_index: 0,
            fine_in_model: 0,
            off_grid_samples: Vec::new(),
        })
    }

    /// Rate of the model's samples, Hz.
    pub fn model_rate_hz(&self) -> f64 {
        self.model_rate_hz
    }

    /// Rate of the dynamics' grid, Hz.
    pub fn fine_rate_hz(&self) -> f64 {
        self.fine_rate_hz
    }

    /// Output data rate of a fitted sensor, Hz.
    pub fn sensor_rate_hz(&self, side: GearSide) -> Option<f64> {
        self.sensor(side).map(Accelerometer::output_rate_hz)
    }

    /// Where a fitted sensor sits.
    pub fn sensor_location(&self, side: GearSide) -> Option<SensorLocation> {
        self.channels
            .iter()
            .find(|c| c.side == side)
            .map(|c| c.location)
    }

    /// A fitted sensor.
    pub fn sensor(&self, side: GearSide) -> Option<&Accelerometer> {
        self.channels
            .iter()
            .find(|c| c.side == side)
            .map(|c| &c.sensor)
    }

    /// The dynamics (inputs, stats, model).
    pub fn dynamics(&self) -> &DynamicsSimulator {
        &self.dynamics
    }

    /// Simulated time of the next model sample, s.
    pub fn time_s(&self) -> f64 {
        self.dynamics.time_s()
    }

    /// Sets the load torque from the next sample on.
    pub fn set_load_torque_nm(&mut self, torque_nm: f64) -> Result<(), SimError> {
        Ok(self.dynamics.set_load_torque_nm(torque_nm)?)
    }

    /// Sets the crack depth from the next sample on (rejects a severing crack; nothing changes
    /// then).
    pub fn set_crack_depth_m(&mut self, depth_m: f64) -> Result<(), SimError> {
        Ok(self.dynamics.set_crack_depth_m(depth_m)?)
    }

    /// Replaces the faults other than the crack from the next sample on
    /// ([`DynamicsSimulator::set_faults`]; on error nothing changes).
    pub fn set_faults(&mut self, faults: &[crate::physics::ToothFault]) -> Result<(), SimError> {
        Ok(self.dynamics.set_faults(faults)?)
    }

    /// Sets the driver speed from the next sample on.
    pub fn set_driver_speed_rpm(&mut self, speed_rpm: f64) -> Result<(), SimError> {
        Ok(self.dynamics.set_driver_speed_rpm(speed_rpm)?)
    }

    /// Replaces the input schedule.
    pub fn set_schedule(&mut self, schedule: InputSchedule) -> Result<(), SimError> {
        Ok(self.dynamics.set_schedule(schedule)?)
    }

    /// Changes a sensor's noise density while running.
    pub fn set_noise_density(&mut self, side: GearSide, density: f64) -> Result<(), SimError> {
        match self.channels.iter_mut().find(|c| c.side == side) {
            Some(channel) => channel
                .sensor
                .set_noise_density_mps2_per_sqrt_hz(density)
                .map_err(|source| SimError::Sensor {
                    side: side.as_str(),
                    source,
                }),
            None => Ok(()),
        }
    }

    /// Simulates `model_samples` more model samples, appending everything they produce to
    /// `block` (call [`Block::clear`] between blocks to keep memory flat).
    pub fn advance(&mut self, model_samples: usize, block: &mut Block) -> Result<(), SimError> {
        let fine_count = model_samples * self.fine_per_model;
        let fine: &[DynamicsSample] = if self.fine_per_model == 1 {
            // The dynamics runs on the model grid: its samples go straight into the block (a
            // copy of each 0.6 KB sample less).
            let start = block.model.len();
            block
                .model
                .resize(start + fine_count, DynamicsSample::default());
            if let Err(e) = self.dynamics.fill(&mut block.model[start..]) {
                block.model.truncate(start);
                return Err(e.into());
            }
            &block.model[start..]
        } else {
            self.fine.resize(fine_count, DynamicsSample::default());
            self.dynamics.fill(&mut self.fine)?;
            // Model samples: the dynamics samples that fall on the model grid.
            for s in &self.fine {
                if self.fine_in_model == 0 {
                    block.model.push(*s);
                }
                self.fine_in_model = (self.fine_in_model + 1) % self.fine_per_model;
            }
            &self.fine
        };
        let base = self.next_fine_index;
        let end = base + fine_count as u64;
        let tracked = self.tracked_gear;
        let angle_of = |s: &DynamicsSample| match tracked {
            GearSide::Driver => s.driver_angle_rad,
            GearSide::Driven => s.driven_angle_rad,
        };
        let step_s = 1.0 / self.fine_rate_hz;
        self.off_grid_samples.clear();
        self.dynamics
            .take_off_grid_samples(&mut self.off_grid_samples);
        for channel in &mut self.channels {
            channel.filtered.clear();
            channel.angles.clear();
            let slot = channel.filter_slot;
            let mut n = channel.sensor.samples_emitted();
            if channel.clocked {
                for s in &self.off_grid_samples {
                    debug_assert_eq!(s.sensor_index, n, "the clock's samples in order");
                    let [x, y] = s.filtered_mps2[slot];
                    channel.filtered.push([x, y, 0.0]);
                    channel.angles.push(match tracked {
                        GearSide::Driver => s.driver_angle_rad,
                        GearSide::Driven => s.driven_angle_rad,
                    });
                    n += 1;
                }
            } else {
                loop {
                    // Sensor sample n falls at dynamics position n * ratio (sample 0 at t = 0).
                    let (k, theta) = match channel.whole_ratio {
                        Some(m) => (n * m, 0.0),
                        None => {
                            let position = n as f64 * channel.ratio;
                            let k = position.floor();
                            (k as u64, position - k)
                        }
                    };
                    let needs_next = theta > 0.0;
                    if k + u64::from(needs_next) >= end {
                        break;
                    }
                    let at = |index: u64| -> &DynamicsSample {
                        if index < base {
                            self.previous_fine
                                .as_ref()
                                .expect("the previous block's last sample")
                        } else {
                            &fine[(index - base) as usize]
                        }
                    };
                    let a = at(k);
                    let (value, angle) = if needs_next {
                        let b = at(k + 1);
                        let axis = |i: usize| {
                            crate::physics::quintic_hermite(
                                a.sensor_filtered_accel[slot][i],
                                b.sensor_filtered_accel[slot][i],
                                step_s,
                                theta,
                            )
                        };
                        let (a0, a1) = (angle_of(a), angle_of(b));
                        ([axis(0), axis(1), 0.0], a0 + (a1 - a0) * theta)
                    } else {
                        let f = &a.sensor_filtered_accel[slot];
                        ([f[0][0], f[1][0], 0.0], angle_of(a))
                    };
                    channel.filtered.push(value);
                    channel.angles.push(angle);
                    n += 1;
                }
            }
            let out = &mut block.sensors[channel.side.index()];
            let start = out.len();
            channel.sensor.push_filtered(&channel.filtered, out);
            block.sensor_inputs[channel.side.index()].extend_from_slice(&channel.filtered);
            channel.signal.clear();
            channel
                .signal
                .extend(out[start..].iter().map(|s| s.accel_mps2[channel.axis]));
            let side = channel.side;
            channel
                .extractor
                .push_with(&channel.signal, &channel.angles, |features| {
                    block.features.push((side, features));
                })?;
        }
        self.previous_fine = fine.last().copied();
        self.next_fine_index = end;
        Ok(())
    }
}

/// The model sample at weight `w` in [0, 1] between `a` and `b`: continuous quantities linearly
/// interpolated, discrete ones (contacts, teeth) taken from `a`. Used where a sensor's sample
/// instants fall between model samples (an output data rate that is not the model's).
pub fn interpolate_sample(a: &DynamicsSample, b: &DynamicsSample, w: f64) -> DynamicsSample {
    let mix = |x: f64, y: f64| x + (y - x) * w;
    let mix2 = |x: [f64; 2], y: [f64; 2]| [mix(x[0], y[0]), mix(x[1], y[1])];
    DynamicsSample {
        time_s: mix(a.time_s, b.time_s),
        driver_displacement_m: mix2(a.driver_displacement_m, b.driver_displacement_m),
        driven_displacement_m: mix2(a.driven_displacement_m, b.driven_displacement_m),
        driver_velocity_mps: mix2(a.driver_velocity_mps, b.driver_velocity_mps),
        driven_velocity_mps: mix2(a.driven_velocity_mps, b.driven_velocity_mps),
        driver_accel_mps2: mix2(a.driver_accel_mps2, b.driver_accel_mps2),
        driven_accel_mps2: mix2(a.driven_accel_mps2, b.driven_accel_mps2),
        relative_rotation_m: std::array::from_fn(|i| {
            mix(a.relative_rotation_m[i], b.relative_rotation_m[i])
        }),
        mesh_deflection_m: mix(a.mesh_deflection_m, b.mesh_deflection_m),
        mesh_force_n: mix(a.mesh_force_n, b.mesh_force_n),
        mesh_stiffness_n_per_m: mix(a.mesh_stiffness_n_per_m, b.mesh_stiffness_n_per_m),
        driver_angle_rad: mix(a.driver_angle_rad, b.driver_angle_rad),
        driven_angle_rad: mix(a.driven_angle_rad, b.driven_angle_rad),
        driver_speed_rad_s: mix(a.driver_speed_rad_s, b.driver_speed_rad_s),
        crack_depth_m: mix(a.crack_depth_m, b.crack_depth_m),
        load_torque_nm: mix(a.load_torque_nm, b.load_torque_nm),
        sensor_filtered_accel: std::array::from_fn(|j| {
            std::array::from_fn(|axis| {
                std::array::from_fn(|k| {
                    mix(
                        a.sensor_filtered_accel[j][axis][k],
                        b.sensor_filtered_accel[j][axis][k],
                    )
                })
            })
        }),
        ..*a
    }
}
