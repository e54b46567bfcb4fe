//! The topic layer (`src/topics.rs`) against its contract: exact stamps from sample indices,
//! message counts per second as configured, REP-145 covariances, batches that hold exactly the
//! sensor's samples, and stamps that do not drift however the blocks are cut.

use std::sync::OnceLock;

use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::GearSide;
use gearbox_sim_core::sensor::{DecimatingLowPass, DecimatingLowPassConfig, SensorSample};
use gearbox_sim_core::signal::FeatureSet;
use gearbox_sim_core::sim::{Block, Gearbox};
use gearbox_sim_ros::msgs::diagnostic_msgs::DiagnosticStatus;
use gearbox_sim_ros::topics::{
    DiagnosticThresholds, IMU_FILTER_ORDER, SimulatorStatus, TopicBuilder, TopicDemand, TopicId,
    TopicMessage, TopicPayload, TopicSettings, butterworth_noise_bandwidth_hz, sample_time_ns,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const EPOCH_NS: i64 = 1_767_225_600_000_000_000;
const DURATION_S: f64 = 2.0;

struct Run {
    messages: Vec<TopicMessage>,
    sensor: Vec<SensorSample>,
    features: Vec<(GearSide, FeatureSet)>,
    sensor_rate_hz: f64,
    sigma_mps2: f64,
    density: f64,
}

/// One run of the default gearbox, cut into blocks of uneven sizes (so no result can depend on
/// block boundaries), shared by the tests.
fn run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        let config = GearboxConfig::default();
        let mut engine = Gearbox::new(&config, config.constant_inputs()).unwrap();
        let settings = TopicSettings::default();
        let mut topics = TopicBuilder::new(&config, &settings, &engine, EPOCH_NS).unwrap();
        let total = (DURATION_S * engine.model_rate_hz()).round() as usize;
        let (mut block, mut messages) = (Block::default(), Vec::new());
        let (mut sensor, mut features) = (Vec::new(), Vec::new());
        let sizes = [137, 200, 1, 999, 64];
        let mut done = 0;
        let mut k = 0;
        while done < total {
            let n = sizes[k % sizes.len()].min(total - done);
            block.clear();
            engine.advance(n, &mut block).unwrap();
            topics.push(&block, &engine, &SimulatorStatus::default(), &mut messages);
            sensor.extend_from_slice(&block.sensors[0]);
            features.extend(block.features.iter().cloned());
            done += n;
            k += 1;
        }
        let s = engine.sensor(GearSide::Driver).unwrap();
        Run {
            messages,
            sensor,
            features,
            sensor_rate_hz: s.output_rate_hz(),
            sigma_mps2: s.noise_sigma_mps2(),
            density: s.config().noise_density_mps2_per_sqrt_hz,
        }
    })
}

fn of_topic<'a>(run: &'a Run, topic: &str) -> Vec<&'a TopicMessage> {
    run.messages.iter().filter(|m| m.topic() == topic).collect()
}

#[test]
fn vibration_batches_hold_every_sensor_sample_with_exact_stamps() {
    let run = run();
    let batches = of_topic(run, "vibration");
    // 10 ms batches at the adxl1002 preset's 20 kHz: 200 samples each.
    assert_eq!(run.sensor_rate_hz, 20_000.0);
    let mut next_index = 0u64;
    let mut samples = run.sensor.iter();
    for m in &batches {
        let TopicPayload::Vibration(GearSide::Driver, b) = &m.payload else {
            panic!("not a driver batch")
        };
        assert_eq!(b.first_sample_index, next_index, "no gap, no overlap");
        assert_eq!(b.accel_x_mps2.len(), 200);
        assert_eq!(b.accel_y_mps2.len(), 200);
        assert_eq!(b.accel_z_mps2.len(), 200);
        // Stamp = first sample's instant: index x 50 us exactly, plus the epoch.
        let expected = EPOCH_NS + b.first_sample_index as i64 * 50_000;
        assert_eq!(b.header.stamp.to_nanos(), expected);
        assert_eq!(m.stamp_ns, expected);
        assert_eq!(m.due_ns, (b.first_sample_index as i64 + 199) * 50_000);
        assert_eq!(b.header.frame_id, "imu_link");
        assert_eq!(b.sample_rate_hz, 20_000.0);
        assert_eq!(b.noise_stddev_mps2, run.sigma_mps2);
        for i in 0..200 {
            let s = samples
                .next()
                .expect("as many samples as the sensor produced");
            assert_eq!(s.index, next_index + i as u64);
            assert_eq!(b.accel_x_mps2[i], s.accel_mps2[0] as f32);
            assert_eq!(b.accel_y_mps2[i], s.accel_mps2[1] as f32);
            assert_eq!(b.accel_z_mps2[i], s.accel_mps2[2] as f32);
        }
        next_index += 200;
    }
    // Every complete batch was published: 2 s = 200 batches.
    assert_eq!(batches.len(), 200);
    assert!(samples.next().is_none());
}

#[test]
fn counts_per_second_are_as_configured() {
    let run = run();
    // Defaults: IMU at imu_rate_hz, vibration 100 /s, ground truth 100 /s, diagnostics 1 Hz
    // (at t = 0 and t = 1 s in a 2 s run), no clock.
    let imu_rate_hz = TopicSettings::default().imu_rate_hz;
    assert_eq!(
        of_topic(run, "imu/data_raw").len(),
        (DURATION_S * imu_rate_hz) as usize
    );
    assert_eq!(of_topic(run, "vibration").len(), 200);
    assert_eq!(of_topic(run, "ground_truth").len(), 200);
    assert_eq!(of_topic(run, "/diagnostics").len(), 2);
    assert_eq!(of_topic(run, "/clock").len(), 0);
    assert_eq!(of_topic(run, "driven/vibration").len(), 0);
    // 32 revolutions of the driven gear at 40 Hz = 0.8 s windows: two in 2 s.
    assert_eq!(of_topic(run, "fault_features").len(), run.features.len());
    assert_eq!(run.features.len(), 2);
}

#[test]
fn imu_stamps_are_exact_and_covariances_follow_rep_145() {
    let run = run();
    let imu = of_topic(run, "imu/data_raw");
    let settings = TopicSettings::default();
    let step_ns = (1e9 / settings.imu_rate_hz).round() as i64;
    let band = butterworth_noise_bandwidth_hz(
        settings.imu_cutoff_fraction * settings.imu_rate_hz,
        IMU_FILTER_ORDER,
    );
    let variance = (run.density * run.density * band).min(run.sigma_mps2 * run.sigma_mps2);
    assert!(variance > 0.0);
    for (n, m) in imu.iter().enumerate() {
        let TopicPayload::Imu(GearSide::Driver, msg) = &m.payload else {
            panic!("not a driver imu message")
        };
        // Sample n of the stream: n / imu_rate_hz exactly.
        assert_eq!(msg.header.stamp.to_nanos(), EPOCH_NS + n as i64 * step_ns);
        assert_eq!(msg.header.frame_id, "imu_link");
        // REP-145: a field that is not measured has covariance[0] = -1.
        assert_eq!(msg.orientation_covariance[0], -1.0);
        assert_eq!(msg.angular_velocity_covariance[0], -1.0);
        // Diagonal sigma^2 of the noise in the message's band, off-diagonal 0.
        for i in 0..9 {
            let expected = if i % 4 == 0 { variance } else { 0.0 };
            assert_eq!(
                msg.linear_acceleration_covariance[i], expected,
                "element {i}"
            );
        }
    }
    // The anti-alias filter has unit gain at DC (Butterworth): after its start-up transient
    // the mean of the IMU z axis (gravity, REP-145 +g with z up, plus the sensor's bias)
    // equals the mean of the full-rate samples over the same span.
    let mean = |v: &mut dyn Iterator<Item = f64>| {
        let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
        sum / n as f64
    };
    let imu_z = mean(&mut imu[100..].iter().map(|m| match &m.payload {
        TopicPayload::Imu(_, msg) => msg.linear_acceleration.z,
        _ => unreachable!(),
    }));
    let raw_z = mean(&mut run.sensor[2000..].iter().map(|s| s.accel_mps2[2]));
    assert!((imu_z - raw_z).abs() < 1e-3, "imu {imu_z}, raw {raw_z}");
    assert!((raw_z - 9.80665).abs() < 0.5, "gravity on +z: {raw_z}");
}

/// Amplitude of the line at `freq_hz` in `values` sampled at `rate_hz` (single-bin DFT,
/// 2|X|/N; exact for a whole number of periods in the span).
fn line_amplitude(values: &[f64], rate_hz: f64, freq_hz: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (n, v) in values.iter().enumerate() {
        let phase = std::f64::consts::TAU * freq_hz * n as f64 / rate_hz;
        re += v * phase.cos();
        im -= v * phase.sin();
    }
    2.0 * (re * re + im * im).sqrt() / values.len() as f64
}

#[test]
fn imu_topic_carries_the_first_mesh_harmonic() {
    // Issue 9: at the defaults a subscriber to imu/data_raw sees the gear mesh. The first mesh
    // harmonic is z1 n1 / 60 = 30 x 2000 / 60 = 1000 Hz (seed Table 2); monitoring MEMS
    // sample far above it (ST IIS3DWB: 26.7 kHz ODR). Oracles: the IMU band (the corner of its
    // Butterworth of order n) holds the first harmonic up to 1.25 x the default speed with less
    // than 1 dB loss, |H(f)| = 1 / sqrt(1 + (f / fc)^2n); and the IMU's line at f_mesh is the
    // full-rate sensor's line at f_mesh times |H(f_mesh)|, over the same whole second.
    let config = GearboxConfig::default();
    let settings = TopicSettings::default();
    let f_mesh = config.operating.mesh_frequency_hz(&config.gears);
    assert_eq!(f_mesh, 1000.0);
    let fc = settings.imu_cutoff_fraction * settings.imu_rate_hz;
    let order = 2 * IMU_FILTER_ORDER as i32;
    let gain = |f: f64| 1.0 / (1.0 + (f / fc).powi(order)).sqrt();
    assert!(
        20.0 * gain(1.25 * f_mesh).log10() > -1.0,
        "IMU band {fc} Hz misses the first mesh harmonic at 1.25 x speed"
    );
    let run = run();
    let imu_y: Vec<f64> = of_topic(run, "imu/data_raw")
        .iter()
        .map(|m| match &m.payload {
            TopicPayload::Imu(_, msg) => msg.linear_acceleration.y,
            _ => unreachable!(),
        })
        .collect();
    let rate = settings.imu_rate_hz;
    let imu_second = &imu_y[(0.5 * rate) as usize..(1.5 * rate) as usize];
    let sensor_y: Vec<f64> = run.sensor.iter().map(|s| s.accel_mps2[1]).collect();
    let full = run.sensor_rate_hz;
    let sensor_second = &sensor_y[(0.5 * full) as usize..(1.5 * full) as usize];
    let at_imu = line_amplitude(imu_second, rate, f_mesh);
    let at_sensor = line_amplitude(sensor_second, full, f_mesh);
    // The line stands far above the white noise: its amplitude in one bin of N samples is
    // about 2 sigma / sqrt(N).
    let noise_floor = 2.0 * run.sigma_mps2 / (sensor_second.len() as f64).sqrt();
    assert!(
        at_sensor > 20.0 * noise_floor,
        "the mesh line {at_sensor} m/s^2 stands above the noise {noise_floor}"
    );
    let expected = gain(f_mesh) * at_sensor;
    assert!(
        (at_imu / expected - 1.0).abs() < 0.01,
        "IMU line {at_imu} m/s^2, expected {expected} (sensor {at_sensor}, |H| {})",
        gain(f_mesh)
    );
}

#[test]
fn butterworth_noise_bandwidth_matches_white_noise_through_the_decimator() {
    // Oracle: the equivalent noise bandwidth of an n-th order Butterworth,
    // B = fc (pi / 2n) / sin(pi / 2n) (Analog Devices tutorial MT-048, Table 1: 1.57 fc for
    // n = 1, 1.11 fc for n = 2, 1.026 fc for n = 4). White noise of density d (one-sided) has
    // variance d^2 B after the filter.
    assert!((butterworth_noise_bandwidth_hz(1.0, 1) - 1.57).abs() < 1e-2);
    assert!((butterworth_noise_bandwidth_hz(1.0, 2) - 1.11).abs() < 1e-2);
    assert!((butterworth_noise_bandwidth_hz(1.0, 4) - 1.026).abs() < 1e-3);
    let fs = 20_000.0;
    let density = 0.01;
    let sigma_in = density * (fs / 2.0_f64).sqrt();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let normal = Normal::new(0.0, sigma_in).unwrap();
    let input: Vec<[f64; 3]> = (0..400_000)
        .map(|_| [normal.sample(&mut rng), 0.0, 0.0])
        .collect();
    let mut decimator = DecimatingLowPass::new(&DecimatingLowPassConfig {
        input_rate_hz: fs,
        output_rate_hz: 1000.0,
        cutoff_hz: 400.0,
        filter_order: 4,
    })
    .unwrap();
    let mut out = Vec::new();
    decimator.push(&input, &mut out);
    let tail = &out[100..];
    let var = tail.iter().map(|s| s.accel_mps2[0].powi(2)).sum::<f64>() / tail.len() as f64;
    let expected = density * density * butterworth_noise_bandwidth_hz(400.0, 4);
    assert!(
        (var / expected - 1.0).abs() < 0.08,
        "variance {var}, expected {expected}"
    );
}

#[test]
fn messages_are_sorted_by_due_time_and_stamps_never_exceed_it() {
    let run = run();
    for pair in run.messages.windows(2) {
        assert!(pair[0].due_ns <= pair[1].due_ns);
    }
    for m in &run.messages {
        // A message is due once its content exists: never before its own stamp.
        assert!(m.stamp_ns - EPOCH_NS <= m.due_ns, "{}", m.topic());
    }
}

#[test]
fn features_carry_every_indicator_of_the_window() {
    let run = run();
    let msgs = of_topic(run, "fault_features");
    for (m, (side, set)) in msgs.iter().zip(&run.features) {
        let TopicPayload::Features(f) = &m.payload else {
            panic!()
        };
        assert_eq!(*side, GearSide::Driver);
        assert_eq!(f.channel, "driver/accel_y");
        assert_eq!(f.tracked_gear, "driven");
        let end_ns = ((set.window_start_s + set.window_duration_s) * 1e9).round() as i64;
        assert_eq!(f.header.stamp.to_nanos(), EPOCH_NS + end_ns);
        assert_eq!(f.fm4, set.fm4);
        assert_eq!(f.na4, set.na4);
        assert_eq!(f.rms_mps2, set.rms);
        assert_eq!(f.tsa_revolutions, set.tsa_revolutions);
        assert_eq!(
            f.mesh_harmonic_amplitudes_mps2,
            set.mesh_harmonic_amplitudes
        );
        let h = f.mesh_harmonic_count as usize;
        let k = f.sideband_order_count as usize;
        assert_eq!(f.sideband_amplitudes_tracked_mps2.len(), h * 2 * k);
        assert_eq!(
            f.sideband_amplitudes_tracked_mps2,
            set.sideband_amplitudes_tracked
        );
    }
}

#[test]
fn ground_truth_reports_the_configured_operating_point() {
    let run = run();
    let states = of_topic(run, "ground_truth");
    let config = GearboxConfig::default();
    for (n, m) in states.iter().enumerate() {
        let TopicPayload::GroundTruth(s) = &m.payload else {
            panic!()
        };
        assert_eq!(s.header.stamp.to_nanos(), EPOCH_NS + n as i64 * 10_000_000);
        assert_eq!(s.crack_depth_m, 0.0);
        assert_eq!(s.load_torque_nm, 60.0);
        assert_eq!(s.cracked_gear, "driven");
        assert_eq!(s.crack_angle_rad, config.crack.angle_deg.to_radians());
        // 2000 rpm driver; the driven gear turns z1/z2 = 30/25 faster.
        let w = 2000.0 * std::f64::consts::TAU / 60.0;
        assert!((s.driver_speed_rad_s - w).abs() < 1e-6 * w);
        assert!((s.driven_speed_rad_s - w * 1.2).abs() < 1e-6 * w);
        assert!(s.pairs_in_contact == 1 || s.pairs_in_contact == 2);
        assert_eq!(s.driver_teeth_in_contact.len(), s.pairs_in_contact as usize);
        assert!(s.mesh_stiffness_n_per_m > 1e8);
    }
}

#[test]
fn diagnostics_name_the_node_and_set_hardware_id() {
    let run = run();
    let diags = of_topic(run, "/diagnostics");
    let TopicPayload::Diagnostics(last) = &diags[1].payload else {
        panic!()
    };
    assert_eq!(last.status.len(), 2);
    assert_eq!(last.status[0].name, "gearbox_sim: gear mesh");
    assert_eq!(last.status[1].name, "gearbox_sim: simulator");
    for s in &last.status {
        assert_eq!(s.hardware_id, "gearbox_sim");
    }
    // At t = 1 s one window (ending at 0.8 s) is known: its FM4 is among the values.
    let fm4 = last.status[0]
        .values
        .iter()
        .find(|kv| kv.key == "driver/accel_y fm4")
        .expect("fm4 reported");
    assert_eq!(fm4.value, format!("{}", run.features[0].1.fm4));
    // Nothing else goes wrong offline: the simulator is WARN exactly when a sensor clipped in
    // the last period.
    let clipped = last.status[1]
        .values
        .iter()
        .any(|kv| kv.key.ends_with("saturated_samples_last_period") && kv.value != "0");
    let expected = if clipped {
        DiagnosticStatus::WARN
    } else {
        DiagnosticStatus::OK
    };
    assert_eq!(last.status[1].level, expected, "{}", last.status[1].message);
}

/// A clamped sample as the engine listed it: sensor side, sample instant (ns), axes.
type Clamped = (GearSide, i64, [bool; 3]);

/// The `/diagnostics` messages of `config` over `duration_s`, cut into blocks of `sizes`
/// (cycled), with every clamped sample the engine listed: (sensor side, instant ns, axes).
fn diagnostics_and_clamped(
    config: &GearboxConfig,
    duration_s: f64,
    sizes: &[usize],
) -> (Vec<DiagnosticStatus>, Vec<Clamped>) {
    let mut engine = Gearbox::new(config, config.constant_inputs()).unwrap();
    let mut topics =
        TopicBuilder::new(config, &TopicSettings::default(), &engine, EPOCH_NS).unwrap();
    let total = (duration_s * engine.model_rate_hz()).round() as usize;
    let (mut block, mut messages, mut clamped) = (Block::default(), Vec::new(), Vec::new());
    let (mut done, mut k) = (0, 0);
    while done < total {
        let n = sizes[k % sizes.len()].min(total - done);
        block.clear();
        engine.advance(n, &mut block).unwrap();
        topics.push(&block, &engine, &SimulatorStatus::default(), &mut messages);
        for side in [GearSide::Driver, GearSide::Driven] {
            if let Some(sensor) = engine.sensor(side) {
                let rate = sensor.output_rate_hz();
                clamped.extend(
                    sensor
                        .saturations_of_last_push()
                        .iter()
                        .map(|s| (side, sample_time_ns(s.index, rate), s.axes)),
                );
            }
        }
        done += n;
        k += 1;
    }
    let statuses = messages
        .iter()
        .filter_map(|m| match &m.payload {
            TopicPayload::Diagnostics(d) => Some(d.status[1].clone()),
            _ => None,
        })
        .collect();
    (statuses, clamped)
}

fn status_value<'a>(status: &'a DiagnosticStatus, key: &str) -> &'a str {
    status
        .values
        .iter()
        .find(|kv| kv.key == key)
        .map(|kv| kv.value.as_str())
        .unwrap_or_else(|| panic!("{key} missing from {:?}", status.values))
}

#[test]
fn simulator_status_reports_clipping_per_sensor_and_axis() {
    // A configuration that clips whatever the dynamics add: the IIS3DWB at its +-16 g range with
    // a white-noise density of 1 m/s^2/sqrt(Hz) (sigma = 1 x sqrt(6300 Hz) = 79 m/s^2 = 8 g per
    // sample, so about 5 % of the samples of every axis lie beyond 2 sigma = 16 g), and an
    // ideal sensor (no range: it never clips) on the driven side. Oracle: the engine's own
    // list of clamped samples, counted by their instants up to each report.
    let mut config = GearboxConfig::default();
    config.sensors.driver.preset = gearbox_sim_core::sensor::SensorPreset::Iis3dwb;
    config.sensors.driver.noise_density_mps2_per_sqrt_hz = Some(1.0);
    config.sensors.driven.enabled = true;
    config.sensors.driven.preset = gearbox_sim_core::sensor::SensorPreset::Ideal;
    config.validate().unwrap();
    let (statuses, clamped) = diagnostics_and_clamped(&config, 2.5, &[137, 200, 1, 999, 64]);
    assert_eq!(statuses.len(), 3, "reports at 0, 1 and 2 s");
    let mut previous = [0u64; 3];
    for (k, status) in statuses.iter().enumerate() {
        let t_ns = k as i64 * 1_000_000_000;
        assert_eq!(status_value(status, "driver location"), "driver_bearing");
        assert_eq!(status_value(status, "driven location"), "driven_bearing");
        assert_eq!(status_value(status, "driver full_scale_g"), "16");
        assert_eq!(status_value(status, "driven full_scale_g"), "none");
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            let expected = clamped
                .iter()
                .filter(|(side, t, axes)| *side == GearSide::Driver && *t <= t_ns && axes[axis])
                .count() as u64;
            let total: u64 =
                status_value(status, &format!("driver/accel_{name} saturated_samples"))
                    .parse()
                    .unwrap();
            let recent: u64 = status_value(
                status,
                &format!("driver/accel_{name} saturated_samples_last_period"),
            )
            .parse()
            .unwrap();
            assert_eq!(total, expected, "report {k}, axis {name}");
            assert_eq!(recent, total - previous[axis], "report {k}, axis {name}");
            previous[axis] = total;
            assert_eq!(
                status_value(status, &format!("driven/accel_{name} saturated_samples")),
                "0"
            );
            if k > 0 {
                // At least the noise's share, about 5 % of 26 667 samples per second and axis
                // (the gear vibration adds its own).
                assert!(recent > 500, "report {k}, axis {name}: {recent}");
            }
        }
        if k > 0 {
            assert_eq!(status.level, DiagnosticStatus::WARN);
            assert!(
                status.message.contains("clipping: driver/accel_y"),
                "{}",
                status.message
            );
            assert!(
                !status.message.contains("driven/accel"),
                "{}",
                status.message
            );
        }
    }
    // The counts belong to sample instants, not to blocks: other cuts, same reports.
    let (recut, _) = diagnostics_and_clamped(&config, 2.5, &[50, 3, 2000]);
    assert_eq!(recut, statuses);
}

#[test]
fn simulator_status_is_ok_without_clipping() {
    // The ideal preset has no range: nothing can clip, and nothing else goes wrong offline.
    let mut config = GearboxConfig::default();
    config.sensors.driver.preset = gearbox_sim_core::sensor::SensorPreset::Ideal;
    let (statuses, clamped) = diagnostics_and_clamped(&config, 1.2, &[200]);
    assert!(clamped.is_empty());
    let last = statuses.last().unwrap();
    assert_eq!(last.level, DiagnosticStatus::OK, "{}", last.message);
    assert_eq!(last.message, "running");
    assert_eq!(status_value(last, "driver full_scale_g"), "none");
    assert_eq!(status_value(last, "driver/accel_y saturated_samples"), "0");
    assert!(last.values.iter().all(|kv| !kv.key.starts_with("driven")));
}

#[test]
fn thresholds_set_the_gear_mesh_level() {
    let mut set = run().features[0].1.clone();
    let thresholds = DiagnosticThresholds::default();
    // The healthy seed gearbox's values (measured, see DiagnosticThresholds).
    set.fm4 = 1.73;
    set.na4 = 1.75;
    assert_eq!(thresholds.level_of(&set).0, DiagnosticStatus::OK);
    set.fm4 = thresholds.fm4_warn;
    assert_eq!(thresholds.level_of(&set).0, DiagnosticStatus::WARN);
    set.na4 = thresholds.na4_error + 1.0;
    let (level, why) = thresholds.level_of(&set);
    assert_eq!(level, DiagnosticStatus::ERROR);
    assert!(why.contains("NA4"), "{why}");
    let bad = DiagnosticThresholds {
        fm4_warn: 5.0,
        fm4_error: 4.0,
        ..DiagnosticThresholds::default()
    };
    assert!(bad.validate().unwrap_err().to_string().contains("fm4_warn"));
}

#[test]
fn sample_times_do_not_drift_over_a_week() {
    // Exact integer oracle: sample n at an integer rate r is n * 1e9 / r ns.
    for rate in [20_000u64, 26_667, 1000, 3200] {
        for n in [0u64, 1, 7, 1_000_003, 20_000 * 3600 * 24 * 7] {
            let exact = (n as i128 * 1_000_000_000 + rate as i128 / 2) / rate as i128;
            assert_eq!(
                sample_time_ns(n, rate as f64) as i128,
                exact,
                "n {n} rate {rate}"
            );
        }
    }
}

#[test]
fn imu_rate_checks_against_the_sensor() {
    let config = GearboxConfig::default();
    let engine = Gearbox::new(&config, config.constant_inputs()).unwrap();
    let too_fast = TopicSettings {
        imu_rate_hz: 40_000.0,
        ..TopicSettings::default()
    };
    let err = TopicBuilder::new(&config, &too_fast, &engine, 0).unwrap_err();
    assert!(err.to_string().contains("imu_rate_hz"), "{err}");
    let bad_batch = TopicSettings {
        vibration_batch_s: f64::NAN,
        ..TopicSettings::default()
    };
    assert!(TopicBuilder::new(&config, &bad_batch, &engine, 0).is_err());
}

#[test]
fn full_rate_imu_passes_samples_unchanged_and_clock_ticks_every_batch() {
    let config = GearboxConfig::default();
    let mut engine = Gearbox::new(&config, config.constant_inputs()).unwrap();
    let settings = TopicSettings {
        imu_rate_hz: 20_000.0,
        publish_clock: true,
        ..TopicSettings::default()
    };
    let mut topics = TopicBuilder::new(&config, &settings, &engine, 0).unwrap();
    let (mut block, mut out) = (Block::default(), Vec::new());
    engine.advance(2000, &mut block).unwrap();
    topics.push(&block, &engine, &SimulatorStatus::default(), &mut out);
    let imu: Vec<_> = out.iter().filter(|m| m.topic() == "imu/data_raw").collect();
    assert_eq!(imu.len(), block.sensors[0].len());
    for (m, s) in imu.iter().zip(&block.sensors[0]) {
        let TopicPayload::Imu(_, msg) = &m.payload else {
            panic!()
        };
        assert_eq!(msg.linear_acceleration.y, s.accel_mps2[1]);
        assert_eq!(msg.header.stamp.to_nanos(), s.index as i64 * 50_000);
    }
    // 100 ms of sim time: clock at 0, 10, ..., 90 ms, each before the messages due then.
    let clocks: Vec<_> = out.iter().filter(|m| m.topic() == "/clock").collect();
    assert_eq!(clocks.len(), 10);
    for (k, c) in clocks.iter().enumerate() {
        assert_eq!(c.stamp_ns, k as i64 * 10_000_000);
    }
    let first_at_10ms = out.iter().position(|m| m.due_ns == 10_000_000).unwrap();
    assert_eq!(out[first_at_10ms].topic(), "/clock");
}

#[test]
fn a_topic_nobody_takes_is_not_built_and_resumes_exactly() {
    // Two builders on the same blocks: one builds every topic, the other is told for the
    // first 100 ms that nobody takes the IMU topic. It must build none of those messages, count
    // them, build every other message alike, and afterwards give the very same IMU messages
    // (the decimator ran on meanwhile, so no filter transient follows).
    let config = GearboxConfig::default();
    let mut engine = Gearbox::new(&config, config.constant_inputs()).unwrap();
    let settings = TopicSettings::default();
    let mut every = TopicBuilder::new(&config, &settings, &engine, EPOCH_NS).unwrap();
    let mut gated = TopicBuilder::new(&config, &settings, &engine, EPOCH_NS).unwrap();
    let demand = TopicDemand::default();
    gated.set_demand(demand.clone());
    let status = SimulatorStatus::default();
    let (mut block, mut all, mut some) = (Block::default(), Vec::new(), Vec::new());
    let mut skipped = 0;
    let mut imu_while_off = 0;
    for chunk in 0..16 {
        let off = chunk < 8;
        demand.set(TopicId::DriverImu, !off);
        block.clear();
        engine.advance(250, &mut block).unwrap();
        let before = all.len();
        every.push(&block, &engine, &status, &mut all);
        gated.push(&block, &engine, &status, &mut some);
        skipped += gated.take_skipped();
        if off {
            imu_while_off += all[before..]
                .iter()
                .filter(|m| m.id() == TopicId::DriverImu)
                .count();
        }
    }
    assert!(
        imu_while_off >= 500,
        "{imu_while_off} IMU messages in 100 ms"
    );
    assert_eq!(skipped, imu_while_off as u64);
    assert_eq!(gated.take_skipped(), 0);
    let first_on_ns = all
        .iter()
        .filter(|m| m.id() == TopicId::DriverImu)
        .nth(imu_while_off)
        .unwrap()
        .due_ns;
    let expected: Vec<&TopicMessage> = all
        .iter()
        .filter(|m| m.id() != TopicId::DriverImu || m.due_ns >= first_on_ns)
        .collect();
    let got: Vec<&TopicMessage> = some.iter().collect();
    assert_eq!(got.len(), expected.len());
    assert!(got.iter().zip(&expected).all(|(a, b)| a == b));
}
