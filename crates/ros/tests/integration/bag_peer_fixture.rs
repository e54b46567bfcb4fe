//! Writes the bag that the independent Python readers check (tests/peers/test_bags.py):
//! one topic per wire type, plus `expected.json` with every message as written.
//!
//! With `GEARBOX_SIM_PEER_BAG_DIR` set, the bag goes there (the Python test sets it);
//! without, into a temporary directory, where it is read back with the mcap crate.

use std::path::Path;

use gearbox_sim_ros::msgs::builtin_interfaces::Time;
use gearbox_sim_ros::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use gearbox_sim_ros::msgs::gearbox_sim::{
    GearFault, GearFaultFeatures, GearboxState, VibrationBatch,
};
use gearbox_sim_ros::msgs::geometry_msgs::{Quaternion, Vector3};
use gearbox_sim_ros::msgs::rosgraph_msgs::Clock;
use gearbox_sim_ros::msgs::sensor_msgs::Imu;
use gearbox_sim_ros::msgs::std_msgs::{Float64, Header};
use gearbox_sim_ros::recording::{BagConfig, BagWriter, MetadataVersion, QosProfile};
use serde_json::json;

const START_NS: u64 = 1_767_225_600_000_000_000;

fn header(t_ns: u64, frame: &str) -> Header {
    Header {
        stamp: Time::from_nanos(t_ns as i64),
        frame_id: frame.into(),
    }
}

fn write_peer_bag(dir: &Path, version: MetadataVersion) -> usize {
    let config = BagConfig {
        metadata_version: version,
        chunk_duration_ns: 50_000_000,
        ..BagConfig::default()
    };
    let mut bag = BagWriter::create(dir, config).unwrap();
    let imu = bag
        .add_topic::<Imu>("/gearbox/imu/data_raw", &QosProfile::sensor_data())
        .unwrap();
    let clock = bag
        .add_topic::<Clock>("/clock", &QosProfile::clock())
        .unwrap();
    let diagnostics = bag
        .add_topic::<DiagnosticArray>("/diagnostics", &QosProfile::reliable(10))
        .unwrap();
    let rms = bag
        .add_topic::<Float64>("/gearbox/rms_mps2", &QosProfile::default())
        .unwrap();
    let vibration = bag
        .add_topic::<VibrationBatch>("/gearbox/vibration", &QosProfile::sensor_data())
        .unwrap();
    let features = bag
        .add_topic::<GearFaultFeatures>("/gearbox/features", &QosProfile::default())
        .unwrap();
    let state = bag
        .add_topic::<GearboxState>("/gearbox/state", &QosProfile::default())
        .unwrap();
    let mut expected = Vec::new();
    for i in 0..40u64 {
        let t = START_NS + i * 10_000_000;
        let k = i as f64;
        let imu_msg = Imu {
            header: header(t, "imu_link"),
            orientation: Quaternion::default(),
            orientation_covariance: [-1.0, 0., 0., 0., 0., 0., 0., 0., 0.],
            angular_velocity: Vector3::default(),
            angular_velocity_covariance: [-1.0, 0., 0., 0., 0., 0., 0., 0., 0.],
            linear_acceleration: Vector3 {
                x: 0.01 * k,
                y: -0.02 * k,
                z: 9.80665,
            },
            linear_acceleration_covariance: [0.0034, 0., 0., 0., 0.0034, 0., 0., 0., 0.0034],
        };
        bag.write(imu, &imu_msg, t).unwrap();
        expected.push(json!({"topic": "/gearbox/imu/data_raw", "log_time": t, "msg": imu_msg}));
        let clock_msg = Clock {
            clock: Time::from_nanos(t as i64),
        };
        bag.write(clock, &clock_msg, t).unwrap();
        expected.push(json!({"topic": "/clock", "log_time": t, "msg": clock_msg}));
        let rms_msg = Float64 { data: 0.5 + k };
        bag.write(rms, &rms_msg, t).unwrap();
        expected.push(json!({"topic": "/gearbox/rms_mps2", "log_time": t, "msg": rms_msg}));
        let vib = VibrationBatch {
            header: header(t, "imu_link"),
            sample_rate_hz: 4000.0,
            first_sample_index: i * 40,
            accel_x_mps2: (0..40).map(|j| (j as f32) * 0.25).collect(),
            accel_y_mps2: (0..40).map(|j| -(j as f32)).collect(),
            accel_z_mps2: vec![9.80665; 40],
            noise_stddev_mps2: 0.058,
        };
        bag.write(vibration, &vib, t).unwrap();
        expected.push(json!({"topic": "/gearbox/vibration", "log_time": t, "msg": vib}));
        let st = GearboxState {
            header: header(t, "gearbox"),
            crack_depth_m: 0.0012,
            crack_angle_rad: std::f64::consts::FRAC_PI_4,
            cracked_gear: "driven".into(),
            cracked_tooth: 3,
            load_torque_nm: 50.0,
            driver_torque_nm: 25.5,
            driver_speed_rad_s: 150.0,
            driven_speed_rad_s: 75.0,
            driver_angle_rad: 1.5 * k,
            driven_angle_rad: 0.75 * k,
            mesh_stiffness_n_per_m: 3.2e8,
            mesh_deflection_m: 1.1e-5,
            mesh_force_n: 3520.0,
            pairs_in_contact: if i % 3 == 0 { 2 } else { 1 },
            driver_teeth_in_contact: if i % 3 == 0 { vec![4, 5] } else { vec![4] },
            driven_teeth_in_contact: vec![(i % 50) as u32],
            cracked_tooth_in_contact: i % 5 == 0,
            faults: vec![
                GearFault {
                    kind: "crack".into(),
                    gear: "driven".into(),
                    tooth: 3,
                    depth_m: 0.0012,
                    ..Default::default()
                },
                GearFault {
                    kind: "spall".into(),
                    gear: "driver".into(),
                    tooth: 7,
                    depth_m: 2.0e-4,
                    length_m: 1.0e-3,
                    width_m: 5.0e-3,
                    ..Default::default()
                },
            ],
        };
        bag.write(state, &st, t).unwrap();
        expected.push(json!({"topic": "/gearbox/state", "log_time": t, "msg": st}));
        if i % 10 == 0 {
            let diag = DiagnosticArray {
                header: header(t, ""),
                status: vec![DiagnosticStatus {
                    level: DiagnosticStatus::WARN,
                    name: "gearbox_sim: simulation".into(),
                    message: "real-time factor below 1".into(),
                    hardware_id: "gearbox_sim".into(),
                    values: vec![
                        KeyValue {
                            key: "real_time_factor".into(),
                            value: "0.93".into(),
                        },
                        KeyValue {
                            key: "step".into(),
                            value: i.to_string(),
                        },
                    ],
                }],
            };
            bag.write(diagnostics, &diag, t).unwrap();
            expected.push(json!({"topic": "/diagnostics", "log_time": t, "msg": diag}));
            let feat = GearFaultFeatures {
                header: header(t, "imu_link"),
                channel: "driver/accel_y".into(),
                tracked_gear: "driven".into(),
                window_start_s: k * 0.01 - 0.8,
                window_duration_s: 0.8,
                sample_count: 3200,
                sample_rate_hz: 4000.0,
                rms_mps2: 1.25,
                kurtosis: 3.4,
                crest_factor: 4.1,
                peak_to_peak_mps2: 9.5,
                skewness: -0.05,
                mesh_frequency_hz: 1000.0,
                tracked_shaft_frequency_hz: 20.0,
                other_shaft_frequency_hz: 40.0,
                mesh_harmonic_count: 2,
                sideband_order_count: 1,
                mesh_harmonic_amplitudes_mps2: vec![1.5, 0.4],
                sideband_amplitudes_tracked_mps2: vec![0.1, 0.12, 0.05, 0.06],
                sideband_amplitudes_other_mps2: vec![0.01, 0.02, 0.03, 0.04],
                sideband_energy_ratio: 0.175,
                fm0: 4.9,
                fm4: 3.2,
                m6a: 16.0,
                m8a: 110.0,
                na4: 3.1,
                nb4: 2.9,
                energy_ratio: 0.33,
                sideband_level_factor: 0.18,
                sideband_index: 0.11,
                envelope_tracked_shaft_amplitude_mps2: 0.07,
                tsa_revolutions: 32,
            };
            bag.write(features, &feat, t).unwrap();
            expected.push(json!({"topic": "/gearbox/features", "log_time": t, "msg": feat}));
        }
    }
    bag.finish().unwrap();
    let text = serde_json::to_string_pretty(&expected).unwrap();
    std::fs::write(dir.with_extension("expected.json"), text).unwrap();
    expected.len()
}

#[test]
fn write_peer_bags() {
    let temp = tempfile::tempdir().unwrap();
    let base = match std::env::var("GEARBOX_SIM_PEER_BAG_DIR") {
        Ok(dir) => std::path::PathBuf::from(dir),
        Err(_) => temp.path().to_path_buf(),
    };
    for (name, version) in [
        ("peer_v8", MetadataVersion::V8),
        ("peer_v9", MetadataVersion::V9),
    ] {
        let dir = base.join(name);
        if dir.exists() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
        let count = write_peer_bag(&dir, version);
        let bytes = std::fs::read(dir.join(format!("{name}_0.mcap"))).unwrap();
        let read = mcap::MessageStream::new(&bytes).unwrap().count();
        assert_eq!(read, count);
        assert!(dir.with_extension("expected.json").exists());
    }
}
