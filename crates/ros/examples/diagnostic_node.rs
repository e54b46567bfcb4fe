//! A reference diagnostic node, the one the test bench's end-to-end tests run and a starting
//! point for your own (docs/scenarios.md): it subscribes to `vibration`
//! (`gearbox_sim/msg/VibrationBatch`), computes the gear condition indicators with
//! gearbox_sim_core's signal module (the streaming [`FeatureExtractor`]: TSA, FM4, NA4, ...)
//! and publishes one `diagnostic_msgs/DiagnosticArray` per feature window on `/diagnostics`,
//! its level from a threshold rule on FM4 and NA4 ([`DiagnosticThresholds`]).
//!
//! Like a node without a tachometer it takes the shaft angle from the nominal speed
//! (parameter `driver_speed_rpm`): the time-synchronous average smears when the real speed
//! drifts from it (speed ramps), as it would on a real machine. A gap in the sample indices
//! (a lost batch) restarts the windows. Stamps are the vibration's (sim time under the bench).
//!
//! Parameters (start-up): `driver_speed_rpm` (default 2000), `window_revolutions` (32),
//! `fm4_warn` (3.2), `fm4_error` (10), `na4_warn` (3.3), `na4_error` (10), `status_name`
//! (default `"<node name>: gear mesh"`), `hardware_id` (`"gearbox"`).
//!
//! ```text
//! cargo run --release -p gearbox_sim_ros --example diagnostic_node -- --ros-args -r __node:=gear_monitor
//! ```
//! Run it only inside a loopback-only network namespace: `tests/peers/netns.sh <command>`.

use std::error::Error;
use std::process::ExitCode;

use futures::{FutureExt, StreamExt};
use gearbox_sim_core::config::{GearboxConfig, ParamValue, ValueSource};
use gearbox_sim_core::signal::{FeatureExtractor, FeatureSet};
use gearbox_sim_ros::msgs::RosType;
use gearbox_sim_ros::msgs::builtin_interfaces::Time;
use gearbox_sim_ros::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use gearbox_sim_ros::msgs::gearbox_sim::VibrationBatch;
use gearbox_sim_ros::msgs::std_msgs::Header;
use gearbox_sim_ros::node::publishers::message_type_name;
use gearbox_sim_ros::ros::{
    NodeConfig, ParameterSpec, ParameterValidator, RosArgs, RosNode, ShutdownSignal, qos,
};
use gearbox_sim_ros::topics::DiagnosticThresholds;
use ros2_client::ParameterValue;

fn double(name: &str, initial: f64, description: &str) -> ParameterSpec {
    ParameterSpec {
        name: name.into(),
        initial: ParameterValue::Double(initial),
        read_only: true,
        refused_after_start: false,
        description: description.into(),
    }
}

fn parameter_specs() -> Vec<ParameterSpec> {
    let t = DiagnosticThresholds::default();
    vec![
        double("driver_speed_rpm", 2000.0, "Nominal driver speed, rpm"),
        ParameterSpec {
            name: "window_revolutions".into(),
            initial: ParameterValue::Integer(32),
            read_only: true,
            refused_after_start: false,
            description: "Feature window, revolutions of the cracked gear".into(),
        },
        double("fm4_warn", t.fm4_warn, "FM4 for WARN"),
        double("fm4_error", t.fm4_error, "FM4 for ERROR"),
        double("na4_warn", t.na4_warn, "NA4 for WARN"),
        double("na4_error", t.na4_error, "NA4 for ERROR"),
        ParameterSpec {
            name: "status_name".into(),
            initial: ParameterValue::String(String::new()),
            read_only: true,
            refused_after_start: false,
            description: "Name of the status (empty: \"<node name>: gear mesh\")".into(),
        },
        ParameterSpec {
            name: "hardware_id".into(),
            initial: ParameterValue::String("gearbox".into()),
            read_only: true,
            refused_after_start: false,
            description: "hardware_id of the status".into(),
        },
    ]
}

fn validator() -> ParameterValidator {
    // Every parameter is read-only: start-up values are checked in `Settings::read`.
    Box::new(|_, _| Ok(()))
}

/// The node's settings, from its parameters.
struct Settings {
    gearbox: GearboxConfig,
    thresholds: DiagnosticThresholds,
    status_name: String,
    hardware_id: String,
}

impl Settings {
    fn read(node: &RosNode) -> Result<Self, Box<dyn Error>> {
        let double = |name: &str| match node.parameter(name) {
            Some(ParameterValue::Double(v)) => Ok(v),
            Some(ParameterValue::Integer(v)) => Ok(v as f64),
            other => Err(format!("parameter {name} is {other:?}, expected a double")),
        };
        let text = |name: &str| match node.parameter(name) {
            Some(ParameterValue::String(s)) => Ok(s),
            other => Err(format!("parameter {name} is {other:?}, expected a string")),
        };
        let mut gearbox = GearboxConfig::default();
        let origin = ValueSource::CommandLine;
        gearbox.apply(
            "driver_speed_rpm",
            &ParamValue::Double(double("driver_speed_rpm")?),
            &origin,
        )?;
        let revolutions = match node.parameter("window_revolutions") {
            Some(ParameterValue::Integer(v)) => v,
            other => {
                return Err(format!("window_revolutions is {other:?}, expected an integer").into());
            }
        };
        gearbox.apply(
            "features.window_revolutions",
            &ParamValue::Integer(revolutions),
            &origin,
        )?;
        gearbox.validate_from(&origin)?;
        let thresholds = DiagnosticThresholds {
            fm4_warn: double("fm4_warn")?,
            fm4_error: double("fm4_error")?,
            na4_warn: double("na4_warn")?,
            na4_error: double("na4_error")?,
        };
        thresholds.validate()?;
        let status_name = match text("status_name")? {
            name if name.is_empty() => format!("{}: gear mesh", node.name()),
            name => name,
        };
        Ok(Self {
            gearbox,
            thresholds,
            status_name,
            hardware_id: text("hardware_id")?,
        })
    }
}

/// The vibration stream turned into feature windows.
struct Monitor {
    settings: Settings,
    extractor: Option<FeatureExtractor>,
    /// Index of the next sample expected, and the rate.
    next_index: u64,
    rate_hz: f64,
    samples: Vec<f64>,
    angles: Vec<f64>,
}

impl Monitor {
    /// Feeds one batch; returns the completed windows.
    fn push(&mut self, batch: &VibrationBatch) -> Result<Vec<FeatureSet>, Box<dyn Error>> {
        let fresh = self.extractor.is_none()
            || batch.first_sample_index != self.next_index
            || batch.sample_rate_hz != self.rate_hz;
        if fresh {
            // First batch, a lost batch or a new rate: restart the windows there.
            let config = self.settings.gearbox.feature_config(batch.sample_rate_hz);
            let start_s = batch.first_sample_index as f64 / batch.sample_rate_hz;
            self.extractor = Some(FeatureExtractor::new(config, start_s)?);
            self.rate_hz = batch.sample_rate_hz;
        }
        let axis = match self.settings.gearbox.features.axis.index() {
            0 => &batch.accel_x_mps2,
            1 => &batch.accel_y_mps2,
            _ => &batch.accel_z_mps2,
        };
        // The tracked gear's angle from the nominal speed (no tachometer).
        let config = self.settings.gearbox.feature_config(batch.sample_rate_hz);
        let radians_per_sample = std::f64::consts::TAU * config.nominal_tracked_shaft_frequency_hz
            / batch.sample_rate_hz;
        self.samples.clear();
        self.angles.clear();
        for (k, &a) in axis.iter().enumerate() {
            self.samples.push(f64::from(a));
            self.angles
                .push((batch.first_sample_index + k as u64) as f64 * radians_per_sample);
        }
        self.next_index = batch.first_sample_index + axis.len() as u64;
        let extractor = self.extractor.as_mut().expect("created above");
        Ok(extractor.push(&self.samples, &self.angles)?)
    }

    fn status(&self, features: &FeatureSet) -> DiagnosticStatus {
        let (level, reason) = self.settings.thresholds.level_of(features);
        let kv = |key: &str, value: f64| KeyValue {
            key: key.into(),
            value: format!("{value:.4}"),
        };
        DiagnosticStatus {
            level,
            name: self.settings.status_name.clone(),
            message: if reason.is_empty() {
                "gear mesh OK".into()
            } else {
                reason
            },
            hardware_id: self.settings.hardware_id.clone(),
            values: vec![
                kv("fm4", features.fm4),
                kv("na4", features.na4),
                kv("rms_mps2", features.rms),
                kv("kurtosis", features.kurtosis),
                kv("window_start_s", features.window_start_s),
            ],
        }
    }
}

fn run() -> Result<(), Box<dyn Error>> {
    let parsed = RosArgs::parse(std::env::args())?;
    if parsed.remaining.len() > 1 {
        return Err(format!("unexpected arguments {:?}", &parsed.remaining[1..]).into());
    }
    let shutdown = ShutdownSignal::install()?;
    let config = NodeConfig {
        node_name: "gear_monitor".into(),
        ..NodeConfig::default()
    };
    let mut node = RosNode::new(&config, &parsed.ros, parameter_specs(), validator())?;
    let settings = Settings::read(&node)?;
    let vibration = node.subscription::<VibrationBatch>(
        "vibration",
        message_type_name(VibrationBatch::TYPE_NAME),
        &qos::SENSOR_DATA,
    )?;
    let diagnostics = node.publisher::<DiagnosticArray>(
        "/diagnostics",
        message_type_name(DiagnosticArray::TYPE_NAME),
        &qos::DIAGNOSTICS,
    )?;
    let logger = node.logger().clone();
    let spinner = node.spinner()?;
    logger.info(&format!(
        "{} watching {} (status \"{}\", FM4 WARN {} ERROR {}, NA4 WARN {} ERROR {})",
        node.fully_qualified_name(),
        node.resolve_topic("vibration")?,
        settings.status_name,
        settings.thresholds.fm4_warn,
        settings.thresholds.fm4_error,
        settings.thresholds.na4_warn,
        settings.thresholds.na4_error,
    ));
    let mut monitor = Monitor {
        settings,
        extractor: None,
        next_index: 0,
        rate_hz: 0.0,
        samples: Vec::new(),
        angles: Vec::new(),
    };

    let executor = smol::LocalExecutor::new();
    let spin_logger = logger.clone();
    executor
        .spawn(async move {
            if let Err(e) = spinner.spin().await {
                spin_logger.error(&format!("spinner stopped: {e:?}"));
            }
        })
        .detach();
    let mut windows = 0u64;
    smol::block_on(executor.run(async {
        let mut batches = Box::pin(vibration.async_stream());
        let mut stop = Box::pin(shutdown.wait().fuse());
        loop {
            futures::select! {
                _ = stop => break,
                received = batches.next() => match received {
                    Some(Ok((batch, _))) => match monitor.push(&batch) {
                        Ok(sets) => for features in sets {
                            // Stamped at the window's end, on the vibration's clock.
                            let end_s = features.window_start_s + features.window_duration_s;
                            let array = DiagnosticArray {
                                header: Header {
                                    stamp: Time::from_nanos((end_s * 1e9).round() as i64 + stamp_offset_ns(&batch)),
                                    frame_id: String::new(),
                                },
                                status: vec![monitor.status(&features)],
                            };
                            let _ = diagnostics.publish(array);
                            windows += 1;
                        },
                        Err(e) => {
                            monitor.extractor = None;
                            logger.warn(&format!("features: {e}; restarting the windows"));
                        }
                    },
                    Some(Err(e)) => logger.warn(&format!("vibration: {e:?}")),
                    None => {}
                },
            }
        }
    }));
    logger.info(&format!("stopping after {windows} feature windows"));
    drop(executor);
    drop(node);
    Ok(())
}

/// Stamp of the batch minus its first sample's time since the start of the run: the epoch of
/// the vibration's clock (0 under sim time).
fn stamp_offset_ns(batch: &VibrationBatch) -> i64 {
    let stamp = &batch.header.stamp;
    let stamp_ns = i64::from(stamp.sec) * 1_000_000_000 + i64::from(stamp.nanosec);
    stamp_ns - (batch.first_sample_index as f64 / batch.sample_rate_hz * 1e9).round() as i64
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("diagnostic_node: {e}");
            ExitCode::from(2)
        }
    }
}
