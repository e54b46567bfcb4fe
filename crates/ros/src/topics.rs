//! The messages of every topic the node publishes, built from engine blocks (pure: no I/O, no
//! clock). The node and the offline bag writer both use [`TopicBuilder`], so what is published
//! live and what is recorded offline are the same messages, byte for byte.
//!
//! Usage:
//!
//! ```no_run
//! use gearbox_sim_core::config::GearboxConfig;
//! use gearbox_sim_core::sim::{Block, Gearbox};
//! use gearbox_sim_ros::topics::{SimulatorStatus, TopicBuilder, TopicSettings};
//!
//! let config = GearboxConfig::default();
//! let mut engine = Gearbox::new(&config, config.constant_inputs()).unwrap();
//! let settings = TopicSettings::default();
//! let epoch_ns = 1_767_225_600_000_000_000; // stamps = epoch + simulated time
//! let mut topics = TopicBuilder::new(&config, &settings, &engine, epoch_ns).unwrap();
//! let (mut block, mut out) = (Block::default(), Vec::new());
//! for _ in 0..100 {
//!     block.clear();
//!     engine.advance(200, &mut block).unwrap(); // 10 ms at 20 kHz
//!     topics.push(&block, &engine, &SimulatorStatus::default(), &mut out);
//! }
//! for message in &out {
//!     println!("{} at {} ns", message.topic(), message.stamp_ns);
//! }
//! ```
//!
//! Conventions:
//! - Time. Simulated time `t = 0` is the engine's first output sample. Every header stamp is
//!   `epoch_ns + t` in integer nanoseconds, `t` taken from the sample index (`index / rate`,
//!   rounded to the nanosecond once, never accumulated), so stamps do not drift over any run
//!   length. With sim time (`/clock`), pass `epoch_ns = 0`.
//! - [`TopicMessage::due_ns`] is the simulated instant (relative to `t = 0`) at which the
//!   message's content is complete: a real sensor could not publish it earlier. A real-time
//!   publisher sends each message at `start + due_ns / realtime_factor`. Messages appended by
//!   one [`TopicBuilder::push`] are sorted by `due_ns` (a `/clock` tick before the messages due
//!   at the same instant).
//! - Topics (name, type, QoS, sensor side) are defined once, in [`catalogue`]; names are
//!   relative (`imu/data_raw`), except `/diagnostics` and `/clock`, so a namespace moves them
//!   all. Every destination of the messages is a [`gearbox_sim_core::sim::sink::Sink`] of
//!   [`TopicMessage`] (the node's publishers, [`crate::recording::TopicBag`]).
//! - `imu/data_raw` (REP-145): the driver accelerometer, low-passed (Butterworth, order
//!   [`IMU_FILTER_ORDER`],
//!   corner [`TopicSettings::imu_cutoff_fraction`] x `imu_rate_hz`) and resampled to
//!   `imu_rate_hz` by [`gearbox_sim_core::sensor::DecimatingLowPass`]; at the full sensor rate the samples
//!   pass unchanged. No orientation and no gyro: element 0 of both covariances is -1. The
//!   linear-acceleration covariance is diagonal with the variance of the white noise in the
//!   message's band (`density^2 x` the filter's noise bandwidth, at most the sensor's own
//!   `sigma^2`). The anti-alias filter delays slow content by its group delay, as a sensor's
//!   digital filter does; stamps are the sample instants.
//! - `vibration`: every sensor sample, `round(vibration_batch_s x rate)` per batch, stamped
//!   with the first sample's instant.
//! - `fault_features`: one message per feature window and channel, stamped at the window's end.
//! - `ground_truth`: one state every `ground_truth_period_s`, the model sample at that instant.
//! - `/diagnostics`: every `diagnostics_period_s`, two statuses, `"<node>: gear mesh"` (the
//!   newest indicators of each channel and a level from [`DiagnosticThresholds`]) and
//!   `"<node>: simulator"` (the [`SimulatorStatus`] the caller measured, the engine's health,
//!   and clipping: per fitted sensor and axis the samples clamped at full scale, cumulative
//!   and since the previous report, counted over the sensor samples whose instant is at or
//!   before the report's, so the counts do not depend on how the blocks are cut; WARN while
//!   any sample clipped since the previous report).
//! - `/clock` (only with [`TopicSettings::publish_clock`]): a tick every
//!   `vibration_batch_s`, at least one per published batch.

use crate::msgs::builtin_interfaces::Time;
use crate::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use crate::msgs::gearbox_sim::{
    GearFault, GearFaultFeatures, GearSpectrum, GearboxState, VibrationBatch,
};
use crate::msgs::geometry_msgs::Vector3;
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::sensor_msgs::Imu;
use crate::msgs::std_msgs::Header;
use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::{DynamicsSample, FastModeStatus, GearSide, active_fault_labels};
use gearbox_sim_core::sensor::{
    DecimatingLowPass, DecimatingLowPassConfig, SaturatedSample, SensorError, SensorSample,
};
use gearbox_sim_core::signal::FeatureSet;
use gearbox_sim_core::sim::{Block, Gearbox};

pub mod catalogue;
pub mod spectrum;

pub use catalogue::{Delivery, TopicDemand, TopicId};

/// Order of the IMU anti-alias Butterworth. Eighth order, as the `ideal` sensor preset's: the
/// mesh harmonics above the IMU band are strong (the gear vibration is dominated by 6-10 kHz),
/// and at the default 5 kHz a 4th order let the 4 and 6 kHz harmonics fold onto the 1 kHz
/// line (-7.5 % on it, measured in `node_topics::imu_topic_carries_the_first_mesh_harmonic`);
/// the 8th order attenuates 4 kHz 250-fold (|H| = 1 / sqrt(1 + (4 / 2)^16)).
pub const IMU_FILTER_ORDER: usize = 8;

/// Errors of the topic settings.
#[derive(Debug, thiserror::Error)]
pub enum TopicError {
    /// A setting is out of range.
    #[error("{field} = {value}: {reason}")]
    Invalid {
        /// The setting (its parameter name).
        field: &'static str,
        /// The value given.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
    /// The IMU decimator cannot be built for this sensor.
    #[error("imu_rate_hz: {0}")]
    Decimator(#[from] SensorError),
}

fn invalid(field: &'static str, value: impl ToString, reason: impl Into<String>) -> TopicError {
    TopicError::Invalid {
        field,
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// Thresholds that set the level of the `"<node>: gear mesh"` status: WARN when an indicator
/// reaches its `*_warn` value, ERROR at its `*_error` value (levels of REP-107). Defaults are
/// set for the seed's gearbox with the default sensor on the housing at the driver bearing,
/// where this model gives (measured with `simulate --duration-s 6 --sensor adxl1002
/// --crack-depth-m D --out F` and `features --input F`, 60 N m, 2000 rpm; window-to-window
/// spread below 0.01) FM4 2.18 / NA4 2.31 healthy, 2.17 / 2.33 at 0.5 mm, 2.61 / 2.75 at
/// 1 mm, 3.29 / 3.38 at 1.2 mm, 5.38 / 5.31 at 1.5 mm, 11.3 / 11.1 at 2 mm and 15.5 / 16.1 at
/// 2.5 mm: a crack of about 1.2 mm turns the status WARN, one of about 1.95 mm ERROR. Healthy
/// runs with the ADXL1002 stay below 2.9 from 1000 rpm / 40 N m to 2500 rpm / 120 N m (the
/// IIS3DWB at 2500 rpm and 120 N m reads 4.1: raise the thresholds for it there).
#[derive(Debug, Clone, PartialEq)]
pub struct DiagnosticThresholds {
    /// FM4 (kurtosis of the difference signal) for WARN (default: 3.2).
    pub fm4_warn: f64,
    /// FM4 for ERROR (default: 10.0).
    pub fm4_error: f64,
    /// NA4 for WARN (default: 3.3).
    pub na4_warn: f64,
    /// NA4 for ERROR (default: 10.0).
    pub na4_error: f64,
}

impl Default for DiagnosticThresholds {
    fn default() -> Self {
        Self {
            fm4_warn: 3.2,
            fm4_error: 10.0,
            na4_warn: 3.3,
            na4_error: 10.0,
        }
    }
}

impl DiagnosticThresholds {
    /// Checks that every threshold is finite and each WARN value is at most its ERROR value.
    pub fn validate(&self) -> Result<(), TopicError> {
        let pairs = [
            ("diagnostics.fm4_warn", self.fm4_warn, self.fm4_error),
            ("diagnostics.na4_warn", self.na4_warn, self.na4_error),
        ];
        for (field, warn, error) in pairs {
            if !(warn.is_finite() && error.is_finite()) {
                return Err(invalid(field, warn, "thresholds must be finite"));
            }
            if warn > error {
                return Err(invalid(
                    field,
                    warn,
                    format!("must not exceed the ERROR threshold {error}"),
                ));
            }
        }
        Ok(())
    }

    /// The level of a feature set: the worst over the indicators, with the reason.
    pub fn level_of(&self, features: &FeatureSet) -> (u8, String) {
        let checks = [
            ("FM4", features.fm4, self.fm4_warn, self.fm4_error),
            ("NA4", features.na4, self.na4_warn, self.na4_error),
        ];
        let mut level = DiagnosticStatus::OK;
        let mut reasons = Vec::new();
        for (name, value, warn, error) in checks {
            if !value.is_finite() {
                continue;
            }
            let this = if value >= error {
                DiagnosticStatus::ERROR
            } else if value >= warn {
                DiagnosticStatus::WARN
            } else {
                continue;
            };
            let limit = if this == DiagnosticStatus::ERROR {
                error
            } else {
                warn
            };
            reasons.push(format!("{name} {value:.3} >= {limit}"));
            level = level.max(this);
        }
        (level, reasons.join(", "))
    }
}

/// What the topics look like.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicSettings {
    /// Rate of `imu/data_raw`, Hz; at most the sensor's output data rate. The default's band
    /// (0.4 x rate = 2 kHz) holds the first mesh harmonic of the seed pair (1000 Hz at
    /// 2000 rpm) with margin, as monitoring MEMS do (docs/node.md, "The IMU rate")
    /// (default: 5000.0).
    pub imu_rate_hz: f64,
    /// Corner of the IMU anti-alias filter as a fraction of `imu_rate_hz`, below 0.5 (default:
    /// 0.4).
    pub imu_cutoff_fraction: f64,
    /// Length of one `vibration` batch, s (default: 0.01).
    pub vibration_batch_s: f64,
    /// `frame_id` of the driver accelerometer (default: "imu_link", REP-145).
    pub driver_frame_id: String,
    /// `frame_id` of the driven-side accelerometer (default: "driven_imu_link").
    pub driven_frame_id: String,
    /// `frame_id` of `ground_truth` (default: "gearbox_link").
    pub gearbox_frame_id: String,
    /// Period of `/diagnostics`, s (default: 1.0, REP-107's about 1 Hz).
    pub diagnostics_period_s: f64,
    /// Period of `ground_truth`, s (default: 0.01).
    pub ground_truth_period_s: f64,
    /// Levels of the gear-mesh status (default: see [`DiagnosticThresholds`]).
    pub thresholds: DiagnosticThresholds,
    /// `hardware_id` of both statuses (default: "gearbox_sim").
    pub hardware_id: String,
    /// Node name in the status names `"<node>: gear mesh"` (default: "gearbox_sim").
    pub node_name: String,
    /// Emit `/clock` ticks (sim time; default: false).
    pub publish_clock: bool,
}

impl Default for TopicSettings {
    fn default() -> Self {
        Self {
            imu_rate_hz: 5000.0,
            imu_cutoff_fraction: 0.4,
            vibration_batch_s: 0.01,
            driver_frame_id: "imu_link".into(),
            driven_frame_id: "driven_imu_link".into(),
            gearbox_frame_id: "gearbox_link".into(),
            diagnostics_period_s: 1.0,
            ground_truth_period_s: 0.01,
            thresholds: DiagnosticThresholds::default(),
            hardware_id: "gearbox_sim".into(),
            node_name: "gearbox_sim".into(),
            publish_clock: false,
        }
    }
}

fn positive_finite(field: &'static str, value: f64) -> Result<(), TopicError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, value, "must be finite and > 0"))
    }
}

impl TopicSettings {
    /// Checks the settings on their own (the rates against a sensor are checked by
    /// [`TopicBuilder::new`]).
    pub fn validate(&self) -> Result<(), TopicError> {
        positive_finite("imu_rate_hz", self.imu_rate_hz)?;
        if !(self.imu_cutoff_fraction > 0.0 && self.imu_cutoff_fraction < 0.5) {
            return Err(invalid(
                "imu_cutoff_fraction",
                self.imu_cutoff_fraction,
                "must be in (0, 0.5) (below Nyquist of the IMU rate)",
            ));
        }
        positive_finite("vibration_batch_s", self.vibration_batch_s)?;
        if self.vibration_batch_s > 1.0 {
            return Err(invalid(
                "vibration_batch_s",
                self.vibration_batch_s,
                "must be at most 1 s",
            ));
        }
        positive_finite("diagnostics_period_s", self.diagnostics_period_s)?;
        positive_finite("ground_truth_period_s", self.ground_truth_period_s)?;
        for (field, id) in [
            ("frame_id", &self.driver_frame_id),
            ("driven_frame_id", &self.driven_frame_id),
            ("gearbox_frame_id", &self.gearbox_frame_id),
        ] {
            if id.is_empty() {
                return Err(invalid(field, "''", "a frame id must not be empty"));
            }
        }
        if self.hardware_id.is_empty() {
            // diagnostic_updater warns about an empty hardware_id: refuse it outright.
            return Err(invalid("hardware_id", "''", "must not be empty"));
        }
        self.thresholds.validate()
    }
}

/// What the node measured about itself, shown in the `"<node>: simulator"` status.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimulatorStatus {
    /// Requested real-time factor (0 = as fast as possible).
    pub realtime_factor_target: f64,
    /// Simulated seconds per wall-clock second over the last report period.
    pub realtime_factor_achieved: f64,
    /// Messages published later than their due time by more than one batch, cumulative.
    pub late_messages: u64,
    /// Messages that could not be published, cumulative.
    pub dropped_messages: u64,
    /// Largest publication lateness seen, s.
    pub max_lateness_s: f64,
    /// Inputs (topics, parameters) rejected, cumulative.
    pub rejected_inputs: u64,
    /// The reason of the newest rejection, empty if none.
    pub last_rejection: String,
    /// Bytes of heap in use (allocated and not freed), as of the last heap trim; `None`
    /// where the C library does not tell (not glibc) or before the first trim.
    pub heap_in_use_bytes: Option<u64>,
}

/// The payload of one message.
#[derive(Debug, Clone, PartialEq)]
pub enum TopicPayload {
    /// `imu/data_raw` or `driven/imu/data_raw`.
    Imu(GearSide, Imu),
    /// `vibration` or `driven/vibration`.
    Vibration(GearSide, VibrationBatch),
    /// `fault_features`.
    Features(GearFaultFeatures),
    /// `ground_truth`.
    GroundTruth(GearboxState),
    /// `/diagnostics`.
    Diagnostics(DiagnosticArray),
    /// `/clock`.
    Clock(Clock),
    /// `spectrum`.
    Spectrum(GearSpectrum),
}

/// One message for one topic.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicMessage {
    /// Header stamp (or clock value), ns since the Unix epoch or since the start of sim time.
    pub stamp_ns: i64,
    /// Simulated instant at which the content is complete, ns since `t = 0`.
    pub due_ns: i64,
    /// The message.
    pub payload: TopicPayload,
}

impl TopicMessage {
    /// The message's topic in the catalogue.
    pub fn id(&self) -> TopicId {
        match &self.payload {
            TopicPayload::Imu(side, _) => TopicId::imu(*side),
            TopicPayload::Vibration(side, _) => TopicId::vibration(*side),
            TopicPayload::Features(_) => TopicId::Features,
            TopicPayload::GroundTruth(_) => TopicId::GroundTruth,
            TopicPayload::Diagnostics(_) => TopicId::Diagnostics,
            TopicPayload::Clock(_) => TopicId::Clock,
            TopicPayload::Spectrum(_) => TopicId::Spectrum,
        }
    }

    /// The topic name (relative unless it starts with `/`).
    pub fn topic(&self) -> &'static str {
        self.id().name()
    }

    /// Ordering among messages due at the same instant: the clock first.
    fn rank(&self) -> u8 {
        match self.payload {
            TopicPayload::Clock(_) => 0,
            _ => 1,
        }
    }
}

/// Seconds to integer nanoseconds, rounded once.
pub fn seconds_to_ns(time_s: f64) -> i64 {
    (time_s * 1e9).round() as i64
}

/// Time of sample `index` at `rate_hz`, ns: computed from the index, so it cannot drift.
pub fn sample_time_ns(index: u64, rate_hz: f64) -> i64 {
    (index as f64 * 1e9 / rate_hz).round() as i64
}

/// Equivalent noise bandwidth of an order-`n` Butterworth low-pass with corner `fc`:
/// `fc (pi / 2n) / sin(pi / 2n)` (e.g. Analog Devices MT-048 for n = 1: 1.57 fc).
pub fn butterworth_noise_bandwidth_hz(cutoff_hz: f64, order: usize) -> f64 {
    let x = std::f64::consts::PI / (2.0 * order as f64);
    cutoff_hz * x / x.sin()
}

fn header(stamp_ns: i64, frame_id: &str) -> Header {
    Header {
        stamp: Time::from_nanos(stamp_ns),
        frame_id: frame_id.to_string(),
    }
}

/// The topics of one accelerometer.
#[derive(Debug)]
struct SideTopics {
    side: GearSide,
    frame_id: String,
    sensor_rate_hz: f64,
    /// `None` when the IMU rate is the sensor rate (samples pass unchanged).
    decimator: Option<DecimatingLowPass>,
    imu_cutoff_hz: f64,
    batch_len: usize,
    batch: VibrationBatch,
    imu_scratch: Vec<SensorSample>,
    imu_input: Vec<[f64; 3]>,
    clipping: ClippingCounter,
}

/// Clamped samples of one sensor, attributed to reports by their sample instants.
#[derive(Debug, Default)]
struct ClippingCounter {
    /// Clamped samples not yet counted by a report (their instants are after the last one).
    pending: std::collections::VecDeque<SaturatedSample>,
    /// Per axis, clamped samples at or before the last report's instant.
    total: [u64; 3],
    /// `total` at the report before.
    previous: [u64; 3],
}

impl ClippingCounter {
    /// Counts the pending samples whose instant is at or before `t_ns` into the totals and
    /// returns (cumulative, since the previous report) per axis.
    fn report(&mut self, t_ns: i64, rate_hz: f64) -> ([u64; 3], [u64; 3]) {
        while let Some(s) = self.pending.front() {
            if sample_time_ns(s.index, rate_hz) > t_ns {
                break;
            }
            for (total, &clamped) in self.total.iter_mut().zip(&s.axes) {
                *total += u64::from(clamped);
            }
            self.pending.pop_front();
        }
        let recent = std::array::from_fn(|axis| self.total[axis] - self.previous[axis]);
        self.previous = self.total;
        (self.total, recent)
    }
}

/// Builds the stamped messages of every topic from engine blocks. See the module docs.
#[derive(Debug)]
pub struct TopicBuilder {
    settings: TopicSettings,
    epoch_ns: i64,
    sides: Vec<SideTopics>,
    model_rate_hz: f64,
    /// Model samples seen so far (index of the next one).
    model_index: u64,
    ground_truth_stride: u64,
    diagnostics_stride: u64,
    clock_stride: u64,
    next_diagnostics: u64,
    latest_features: [Option<FeatureSet>; 2],
    channel_names: [String; 2],
    cracked_gear: GearSide,
    cracked_tooth: u32,
    crack_angle_rad: f64,
    gear_ratio: f64,
    previous_late: u64,
    previous_dropped: u64,
    previous_rejected: u64,
    spectra: spectrum::SpectrumBuilder,
    /// Which topics to build messages for.
    demand: TopicDemand,
    /// Messages not built since the last [`TopicBuilder::take_skipped`]: nobody took their topic.
    skipped: u64,
}

fn stride(field: &'static str, period_s: f64, rate_hz: f64) -> Result<u64, TopicError> {
    let samples = (period_s * rate_hz).round();
    if samples < 1.0 {
        return Err(invalid(
            field,
            period_s,
            format!("shorter than one sample at {rate_hz} Hz"),
        ));
    }
    Ok(samples as u64)
}

impl TopicBuilder {
    /// A builder for the engine's fitted sensors; `epoch_ns` is the stamp of simulated `t = 0`.
    /// The engine must not have advanced yet (the builder counts samples from the first).
    pub fn new(
        config: &GearboxConfig,
        settings: &TopicSettings,
        engine: &Gearbox,
        epoch_ns: i64,
    ) -> Result<Self, TopicError> {
        settings.validate()?;
        let model_rate_hz = engine.model_rate_hz();
        let mut sides = Vec::new();
        for side in [GearSide::Driver, GearSide::Driven] {
            let Some(sensor_rate_hz) = engine.sensor_rate_hz(side) else {
                continue;
            };
            if settings.imu_rate_hz > sensor_rate_hz * (1.0 + 1e-12) {
                return Err(invalid(
                    "imu_rate_hz",
                    settings.imu_rate_hz,
                    format!(
                        "above the {} sensor's output data rate {sensor_rate_hz} Hz",
                        side.as_str()
                    ),
                ));
            }
            let imu_cutoff_hz = settings.imu_cutoff_fraction * settings.imu_rate_hz;
            let decimator =
                if (settings.imu_rate_hz - sensor_rate_hz).abs() <= 1e-12 * sensor_rate_hz {
                    None
                } else {
                    Some(DecimatingLowPass::new(&DecimatingLowPassConfig {
                        input_rate_hz: sensor_rate_hz,
                        output_rate_hz: settings.imu_rate_hz,
                        cutoff_hz: imu_cutoff_hz,
                        filter_order: IMU_FILTER_ORDER,
                    })?)
                };
            let batch_len = stride(
                "vibration_batch_s",
                settings.vibration_batch_s,
                sensor_rate_hz,
            )? as usize;
            let frame_id = match side {
                GearSide::Driver => settings.driver_frame_id.clone(),
                GearSide::Driven => settings.driven_frame_id.clone(),
            };
            let batch = VibrationBatch {
                header: header(0, &frame_id),
                sample_rate_hz: sensor_rate_hz,
                first_sample_index: 0,
                accel_x_mps2: Vec::with_capacity(batch_len),
                accel_y_mps2: Vec::with_capacity(batch_len),
                accel_z_mps2: Vec::with_capacity(batch_len),
                noise_stddev_mps2: 0.0,
            };
            sides.push(SideTopics {
                side,
                frame_id,
                sensor_rate_hz,
                decimator,
                imu_cutoff_hz,
                batch_len,
                batch,
                imu_scratch: Vec::new(),
                imu_input: Vec::new(),
                clipping: ClippingCounter::default(),
            });
        }
        let axis = config.features.axis.index();
        let axis_name = ["x", "y", "z"][axis];
        let gears = &config.gears;
        Ok(Self {
            epoch_ns,
            sides,
            model_rate_hz,
            model_index: 0,
            ground_truth_stride: stride(
                "ground_truth_period_s",
                settings.ground_truth_period_s,
                model_rate_hz,
            )?,
            diagnostics_stride: stride(
                "diagnostics_period_s",
                settings.diagnostics_period_s,
                model_rate_hz,
            )?,
            clock_stride: stride(
                "vibration_batch_s",
                settings.vibration_batch_s,
                model_rate_hz,
            )?,
            next_diagnostics: 0,
            latest_features: [None, None],
            channel_names: [
                format!("driver/accel_{axis_name}"),
                format!("driven/accel_{axis_name}"),
            ],
            cracked_gear: config.crack.gear,
            cracked_tooth: config.crack.tooth,
            crack_angle_rad: config.crack.angle_deg.to_radians(),
            gear_ratio: f64::from(gears.driver_teeth) / f64::from(gears.driven_teeth),
            previous_late: 0,
            previous_dropped: 0,
            previous_rejected: 0,
            spectra: spectrum::SpectrumBuilder::new(axis),
            settings: settings.clone(),
            demand: TopicDemand::default(),
            skipped: 0,
        })
    }

    /// Builds messages only for the topics `demand` says somebody takes (every topic without
    /// this call).
    pub fn set_demand(&mut self, demand: TopicDemand) {
        self.demand = demand;
    }

    /// Messages not built since the last call because nobody took their topic.
    pub fn take_skipped(&mut self) -> u64 {
        std::mem::take(&mut self.skipped)
    }

    /// The settings in use.
    pub fn settings(&self) -> &TopicSettings {
        &self.settings
    }

    /// Replaces the gear-mesh thresholds from the next diagnostics report on.
    pub fn set_thresholds(&mut self, thresholds: DiagnosticThresholds) {
        self.settings.thresholds = thresholds;
    }

    /// The stamp of simulated `t = 0`, ns.
    pub fn epoch_ns(&self) -> i64 {
        self.epoch_ns
    }

    /// Samples per `vibration` batch of a fitted sensor.
    pub fn batch_len(&self, side: GearSide) -> Option<usize> {
        self.sides
            .iter()
            .find(|s| s.side == side)
            .map(|s| s.batch_len)
    }

    /// Appends to `out` every message the block completes, sorted by due time. Call it with
    /// every block of the engine, in order.
    pub fn push(
        &mut self,
        block: &Block,
        engine: &Gearbox,
        status: &SimulatorStatus,
        out: &mut Vec<TopicMessage>,
    ) {
        let start = out.len();
        let epoch_ns = self.epoch_ns;
        for side_topics in &mut self.sides {
            let side = side_topics.side;
            let samples = &block.sensors[side.index()];
            let sigma = engine.sensor(side).map_or(0.0, |s| s.noise_sigma_mps2());
            let density = engine
                .sensor(side)
                .map_or(0.0, |s| s.config().noise_density_mps2_per_sqrt_hz);
            self.spectra.push_samples(side, samples);
            side_topics.push_vibration(samples, sigma, epoch_ns, out);
            let imu_wanted = self.demand.wants(TopicId::imu(side));
            self.skipped +=
                side_topics.push_imu(samples, sigma, density, epoch_ns, imu_wanted, out);
            if let Some(sensor) = engine.sensor(side) {
                side_topics
                    .clipping
                    .pending
                    .extend(sensor.saturations_of_last_push());
            }
        }
        let mut features: Vec<&(GearSide, FeatureSet)> = block.features.iter().collect();
        features.sort_by(|a, b| window_end_s(&a.1).total_cmp(&window_end_s(&b.1)));
        let mut next_feature = 0;
        for (side, set) in &features {
            out.push(self.features_message(*side, set));
            if let Some(spectrum) = self.spectrum_message(*side, set) {
                out.push(spectrum);
            }
        }
        self.spectra.trim();
        for sample in &block.model {
            let m = self.model_index;
            let t_ns = sample_time_ns(m, self.model_rate_hz);
            if m.is_multiple_of(self.ground_truth_stride) {
                out.push(TopicMessage {
                    stamp_ns: epoch_ns + t_ns,
                    due_ns: t_ns,
                    payload: TopicPayload::GroundTruth(self.ground_truth(sample, engine, t_ns)),
                });
            }
            if self.settings.publish_clock && m.is_multiple_of(self.clock_stride) {
                out.push(TopicMessage {
                    stamp_ns: epoch_ns + t_ns,
                    due_ns: t_ns,
                    payload: TopicPayload::Clock(Clock {
                        clock: Time::from_nanos(epoch_ns + t_ns),
                    }),
                });
            }
            if m == self.next_diagnostics * self.diagnostics_stride {
                // Features whose window ended by now count for this report.
                while next_feature < features.len()
                    && seconds_to_ns(window_end_s(&features[next_feature].1)) <= t_ns
                {
                    let (side, set) = features[next_feature];
                    self.latest_features[side.index()] = Some(set.clone());
                    next_feature += 1;
                }
                let array = self.diagnostics(engine, status, t_ns);
                out.push(TopicMessage {
                    stamp_ns: epoch_ns + t_ns,
                    due_ns: t_ns,
                    payload: TopicPayload::Diagnostics(array),
                });
                self.next_diagnostics += 1;
            }
            self.model_index += 1;
        }
        for (side, set) in &features[next_feature..] {
            self.latest_features[side.index()] = Some(set.clone());
        }
        out[start..].sort_by_key(|m| (m.due_ns, m.rank()));
    }

    /// The `spectrum` message of a window, due with its `fault_features`.
    fn spectrum_message(&mut self, side: GearSide, set: &FeatureSet) -> Option<TopicMessage> {
        let end_ns = seconds_to_ns(window_end_s(set));
        let frame_id = self
            .sides
            .iter()
            .find(|s| s.side == side)
            .map_or("", |s| s.frame_id.as_str());
        let channel = &self.channel_names[side.index()];
        let msg = self
            .spectra
            .spectrum(side, set, channel, self.epoch_ns + end_ns, frame_id)?;
        Some(TopicMessage {
            stamp_ns: self.epoch_ns + end_ns,
            due_ns: end_ns,
            payload: TopicPayload::Spectrum(msg),
        })
    }

    fn features_message(&self, side: GearSide, set: &FeatureSet) -> TopicMessage {
        let end_ns = seconds_to_ns(window_end_s(set));
        let harmonics = set.mesh_harmonic_amplitudes.len();
        let orders = if harmonics == 0 {
            0
        } else {
            set.sideband_amplitudes_tracked.len() / (2 * harmonics)
        };
        let frame_id = self
            .sides
            .iter()
            .find(|s| s.side == side)
            .map_or("", |s| s.frame_id.as_str());
        let msg = GearFaultFeatures {
            header: header(self.epoch_ns + end_ns, frame_id),
            channel: self.channel_names[side.index()].clone(),
            tracked_gear: self.cracked_gear.as_str().to_string(),
            window_start_s: set.window_start_s,
            window_duration_s: set.window_duration_s,
            sample_count: set.sample_count,
            sample_rate_hz: set.sample_rate_hz,
            rms_mps2: set.rms,
            kurtosis: set.kurtosis,
            crest_factor: set.crest_factor,
            peak_to_peak_mps2: set.peak_to_peak,
            skewness: set.skewness,
            mesh_frequency_hz: set.mesh_frequency_hz,
            tracked_shaft_frequency_hz: set.tracked_shaft_frequency_hz,
            other_shaft_frequency_hz: set.other_shaft_frequency_hz,
            mesh_harmonic_count: harmonics as u32,
            sideband_order_count: orders as u32,
            mesh_harmonic_amplitudes_mps2: set.mesh_harmonic_amplitudes.clone(),
            sideband_amplitudes_tracked_mps2: set.sideband_amplitudes_tracked.clone(),
            sideband_amplitudes_other_mps2: set.sideband_amplitudes_other.clone(),
            sideband_energy_ratio: set.sideband_energy_ratio,
            fm0: set.fm0,
            fm4: set.fm4,
            m6a: set.m6a,
            m8a: set.m8a,
            na4: set.na4,
            nb4: set.nb4,
            energy_ratio: set.energy_ratio,
            sideband_level_factor: set.sideband_level_factor,
            sideband_index: set.sideband_index,
            envelope_tracked_shaft_amplitude_mps2: set.envelope_tracked_shaft_amplitude,
            tsa_revolutions: set.tsa_revolutions,
        };
        TopicMessage {
            stamp_ns: self.epoch_ns + end_ns,
            due_ns: end_ns,
            payload: TopicPayload::Features(msg),
        }
    }

    fn ground_truth(&self, s: &DynamicsSample, engine: &Gearbox, t_ns: i64) -> GearboxState {
        let (mut driver_teeth, mut driven_teeth) =
            (vec![s.newest_pair_teeth.0], vec![s.newest_pair_teeth.1]);
        if s.pairs_in_contact >= 2 {
            driver_teeth.push(s.older_pair_teeth.0);
            driven_teeth.push(s.older_pair_teeth.1);
        }
        GearboxState {
            header: header(self.epoch_ns + t_ns, &self.settings.gearbox_frame_id),
            crack_depth_m: s.crack_depth_m,
            crack_angle_rad: self.crack_angle_rad,
            cracked_gear: self.cracked_gear.as_str().to_string(),
            cracked_tooth: self.cracked_tooth,
            load_torque_nm: s.load_torque_nm,
            driver_torque_nm: engine.dynamics().model().driver_torque_nm(s.load_torque_nm),
            driver_speed_rad_s: s.driver_speed_rad_s,
            driven_speed_rad_s: s.driver_speed_rad_s * self.gear_ratio,
            driver_angle_rad: s.driver_angle_rad,
            driven_angle_rad: s.driven_angle_rad,
            mesh_stiffness_n_per_m: s.mesh_stiffness_n_per_m,
            mesh_deflection_m: s.mesh_deflection_m,
            mesh_force_n: s.mesh_force_n,
            pairs_in_contact: s.pairs_in_contact,
            driver_teeth_in_contact: driver_teeth,
            driven_teeth_in_contact: driven_teeth,
            cracked_tooth_in_contact: s.cracked_pair_in_contact,
            faults: active_fault_labels(
                engine.dynamics().model().mesh(),
                engine.dynamics().model().eccentricity(),
            )
            .iter()
            .map(GearFault::from)
            .collect(),
        }
    }

    fn diagnostics(
        &mut self,
        engine: &Gearbox,
        status: &SimulatorStatus,
        t_ns: i64,
    ) -> DiagnosticArray {
        let node = &self.settings.node_name;
        let hardware_id = self.settings.hardware_id.clone();
        // Gear mesh: the newest window of every channel; the worst level wins.
        let mut values = Vec::new();
        let mut level = DiagnosticStatus::OK;
        let mut reasons = Vec::new();
        for side in [GearSide::Driver, GearSide::Driven] {
            let Some(set) = &self.latest_features[side.index()] else {
                continue;
            };
            let channel = &self.channel_names[side.index()];
            let (this, why) = self.settings.thresholds.level_of(set);
            if !why.is_empty() {
                reasons.push(format!("{channel}: {why}"));
            }
            level = level.max(this);
            let kv = |key: &str, value: f64| KeyValue {
                key: format!("{channel} {key}"),
                value: format!("{value}"),
            };
            values.extend([
                kv("window_end_s", window_end_s(set)),
                kv("rms_mps2", set.rms),
                kv("kurtosis", set.kurtosis),
                kv("crest_factor", set.crest_factor),
                kv("fm0", set.fm0),
                kv("fm4", set.fm4),
                kv("m6a", set.m6a),
                kv("m8a", set.m8a),
                kv("na4", set.na4),
                kv("nb4", set.nb4),
                kv("energy_ratio", set.energy_ratio),
                kv("sideband_energy_ratio", set.sideband_energy_ratio),
                kv("sideband_level_factor", set.sideband_level_factor),
                kv("sideband_index", set.sideband_index),
            ]);
        }
        let message = if values.is_empty() {
            "no feature window completed yet".to_string()
        } else if reasons.is_empty() {
            "indicators within limits".to_string()
        } else {
            reasons.join("; ")
        };
        let mesh = DiagnosticStatus {
            level,
            name: format!("{node}: gear mesh"),
            message,
            hardware_id: hardware_id.clone(),
            values,
        };

        // Simulator: timing, rejected inputs, integrator.
        let dynamics = engine.dynamics();
        let stats = dynamics.stats();
        let fast_mode = match dynamics.fast_mode_status() {
            FastModeStatus::Table => "table",
            FastModeStatus::SpeedChanging => "general RK4 (speed changing)",
            FastModeStatus::NonIntegerPeriod => "general RK4 (non-integer period)",
            FastModeStatus::NotFast => "reference",
        };
        let state_finite = dynamics.state().iter().all(|x| x.is_finite());
        let new_late = status.late_messages.saturating_sub(self.previous_late);
        let new_dropped = status
            .dropped_messages
            .saturating_sub(self.previous_dropped);
        let new_rejected = status
            .rejected_inputs
            .saturating_sub(self.previous_rejected);
        self.previous_late = status.late_messages;
        self.previous_dropped = status.dropped_messages;
        self.previous_rejected = status.rejected_inputs;
        let mut problems = Vec::new();
        let mut sim_level = DiagnosticStatus::OK;
        if !state_finite {
            sim_level = DiagnosticStatus::ERROR;
            problems.push("integrator state is not finite".to_string());
        }
        if new_late > 0 || new_dropped > 0 {
            sim_level = sim_level.max(DiagnosticStatus::WARN);
            problems.push(format!(
                "{new_late} late and {new_dropped} dropped messages since the last report"
            ));
        }
        if new_rejected > 0 {
            sim_level = sim_level.max(DiagnosticStatus::WARN);
            problems.push(format!(
                "{new_rejected} inputs rejected since the last report (last: {})",
                status.last_rejection
            ));
        }
        let mut clipping_values = Vec::new();
        for side_topics in &mut self.sides {
            let side = side_topics.side;
            let name = side.as_str();
            let (total, recent) = side_topics
                .clipping
                .report(t_ns, side_topics.sensor_rate_hz);
            let sensor = engine.sensor(side);
            let full_scale = sensor
                .and_then(|s| s.config().full_scale_g)
                .map_or_else(|| "none".to_string(), |g| format!("{g}"));
            let location = engine.sensor_location(side).map_or("", |l| l.as_str());
            clipping_values.push(KeyValue {
                key: format!("{name} location"),
                value: location.to_string(),
            });
            clipping_values.push(KeyValue {
                key: format!("{name} full_scale_g"),
                value: full_scale.clone(),
            });
            let period_samples =
                (self.settings.diagnostics_period_s * side_topics.sensor_rate_hz).round();
            for (axis, axis_name) in ["x", "y", "z"].iter().enumerate() {
                clipping_values.push(KeyValue {
                    key: format!("{name}/accel_{axis_name} saturated_samples"),
                    value: total[axis].to_string(),
                });
                clipping_values.push(KeyValue {
                    key: format!("{name}/accel_{axis_name} saturated_samples_last_period"),
                    value: recent[axis].to_string(),
                });
                if recent[axis] > 0 {
                    sim_level = sim_level.max(DiagnosticStatus::WARN);
                    problems.push(format!(
                        "clipping: {name}/accel_{axis_name} {} samples ({:.2} %) at the +-{full_scale} g full scale since the last report",
                        recent[axis],
                        100.0 * recent[axis] as f64 / period_samples.max(1.0)
                    ));
                }
            }
        }
        let kv = |key: &str, value: String| KeyValue {
            key: key.to_string(),
            value,
        };
        let mut simulator_values = vec![
            kv("simulated_time_s", format!("{}", t_ns as f64 * 1e-9)),
            kv(
                "realtime_factor_target",
                format!("{}", status.realtime_factor_target),
            ),
            kv(
                "realtime_factor_achieved",
                format!("{:.4}", status.realtime_factor_achieved),
            ),
            kv("late_messages", status.late_messages.to_string()),
            kv("dropped_messages", status.dropped_messages.to_string()),
            kv("max_lateness_s", format!("{:.6}", status.max_lateness_s)),
            kv("rejected_inputs", status.rejected_inputs.to_string()),
            kv("last_rejection", status.last_rejection.clone()),
            kv("integrator_state_finite", state_finite.to_string()),
            kv("fast_mode", fast_mode.to_string()),
            kv("fallback_samples", stats.fallback_samples.to_string()),
            kv("crack_updates", stats.crack_updates.to_string()),
            kv("maps_rebuilt", stats.maps_rebuilt.to_string()),
            kv("table_builds", stats.table_builds.to_string()),
        ];
        if let Some(bytes) = status.heap_in_use_bytes {
            simulator_values.push(kv("heap_in_use_bytes", bytes.to_string()));
        }
        simulator_values.extend(clipping_values);
        let simulator = DiagnosticStatus {
            level: sim_level,
            name: format!("{node}: simulator"),
            message: if problems.is_empty() {
                "running".to_string()
            } else {
                problems.join("; ")
            },
            hardware_id,
            values: simulator_values,
        };
        DiagnosticArray {
            header: header(self.epoch_ns + t_ns, ""),
            status: vec![mesh, simulator],
        }
    }
}

fn window_end_s(set: &FeatureSet) -> f64 {
    set.window_start_s + set.window_duration_s
}

impl SideTopics {
    fn push_vibration(
        &mut self,
        samples: &[SensorSample],
        sigma_mps2: f64,
        epoch_ns: i64,
        out: &mut Vec<TopicMessage>,
    ) {
        for sample in samples {
            if self.batch.accel_x_mps2.is_empty() {
                self.batch.first_sample_index = sample.index;
                self.batch.header.stamp =
                    Time::from_nanos(epoch_ns + sample_time_ns(sample.index, self.sensor_rate_hz));
            }
            self.batch.accel_x_mps2.push(sample.accel_mps2[0] as f32);
            self.batch.accel_y_mps2.push(sample.accel_mps2[1] as f32);
            self.batch.accel_z_mps2.push(sample.accel_mps2[2] as f32);
            if self.batch.accel_x_mps2.len() == self.batch_len {
                self.batch.noise_stddev_mps2 = sigma_mps2;
                let stamp_ns = self.batch.header.stamp.to_nanos();
                let next = VibrationBatch {
                    header: self.batch.header.clone(),
                    sample_rate_hz: self.sensor_rate_hz,
                    first_sample_index: 0,
                    accel_x_mps2: Vec::with_capacity(self.batch_len),
                    accel_y_mps2: Vec::with_capacity(self.batch_len),
                    accel_z_mps2: Vec::with_capacity(self.batch_len),
                    noise_stddev_mps2: 0.0,
                };
                let full = std::mem::replace(&mut self.batch, next);
                // Complete when its last sample is taken.
                let due_ns = sample_time_ns(sample.index, self.sensor_rate_hz);
                out.push(TopicMessage {
                    stamp_ns,
                    due_ns,
                    payload: TopicPayload::Vibration(self.side, full),
                });
            }
        }
    }

    fn push_imu(
        &mut self,
        samples: &[SensorSample],
        sigma_mps2: f64,
        density: f64,
        epoch_ns: i64,
        wanted: bool,
        out: &mut Vec<TopicMessage>,
    ) -> u64 {
        let (rate_hz, variance) = match &mut self.decimator {
            None => {
                self.imu_scratch.clear();
                self.imu_scratch.extend_from_slice(samples);
                (self.sensor_rate_hz, sigma_mps2 * sigma_mps2)
            }
            Some(decimator) => {
                self.imu_scratch.clear();
                self.imu_input.clear();
                self.imu_input.extend(samples.iter().map(|s| s.accel_mps2));
                decimator.push(&self.imu_input, &mut self.imu_scratch);
                let band = butterworth_noise_bandwidth_hz(self.imu_cutoff_hz, IMU_FILTER_ORDER);
                let in_band = density * density * band;
                (
                    decimator.output_rate_hz(),
                    in_band.min(sigma_mps2 * sigma_mps2),
                )
            }
        };
        if !wanted {
            // The decimator ran (its state carries on); the messages are not built.
            return self.imu_scratch.len() as u64;
        }
        let mut unknown = [0.0; 9];
        unknown[0] = -1.0;
        let mut accel_covariance = [0.0; 9];
        for axis in 0..3 {
            accel_covariance[axis * 4] = variance;
        }
        for s in &self.imu_scratch {
            let t_ns = sample_time_ns(s.index, rate_hz);
            out.push(TopicMessage {
                stamp_ns: epoch_ns + t_ns,
                due_ns: t_ns,
                payload: TopicPayload::Imu(
                    self.side,
                    Imu {
                        header: header(epoch_ns + t_ns, &self.frame_id),
                        orientation: Default::default(),
                        orientation_covariance: unknown,
                        angular_velocity: Vector3::default(),
                        angular_velocity_covariance: unknown,
                        linear_acceleration: Vector3 {
                            x: s.accel_mps2[0],
                            y: s.accel_mps2[1],
                            z: s.accel_mps2[2],
                        },
                        linear_acceleration_covariance: accel_covariance,
                    },
                ),
            });
        }
        0
    }
}
