//! CDR encoding of the wire types.
//!
//! Oracle for the byte-exact test: the CDR rules of OMG CORBA 3.4 Part 2 §9.3 (primitives
//! aligned to their size, counted from the start of the body; strings as u32 length
//! including the NUL, bytes, NUL; fixed arrays without a length; sequences with a u32
//! count) and the RTPS encapsulation header `00 01 00 00` for CDR_LE (DDSI-RTPS 2.3 §10).

use gearbox_sim_ros::msgs::builtin_interfaces::Time;
use gearbox_sim_ros::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use gearbox_sim_ros::msgs::gearbox_sim::{
    GearFault, GearFaultFeatures, GearboxState, VibrationBatch,
};
use gearbox_sim_ros::msgs::geometry_msgs::{Quaternion, Vector3};
use gearbox_sim_ros::msgs::rosgraph_msgs::Clock;
use gearbox_sim_ros::msgs::sensor_msgs::Imu;
use gearbox_sim_ros::msgs::std_msgs::{Float64, Header};
use gearbox_sim_ros::msgs::{CdrError, from_cdr, to_cdr_le};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn small_imu() -> Imu {
    Imu {
        header: Header {
            stamp: Time {
                sec: 7,
                nanosec: 500,
            },
            // 8 characters: string length 9 with the NUL, so padding follows it.
            frame_id: "imu_link".into(),
        },
        orientation: Quaternion::default(),
        orientation_covariance: [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        angular_velocity: Vector3::default(),
        angular_velocity_covariance: [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        linear_acceleration: Vector3 {
            x: 0.25,
            y: -0.5,
            z: 9.80665,
        },
        linear_acceleration_covariance: [0.01, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.01],
    }
}

#[test]
fn imu_encodes_byte_for_byte_as_the_cdr_rules_say() {
    let imu = small_imu();
    let mut expected: Vec<u8> = vec![0x00, 0x01, 0x00, 0x00];
    let mut body: Vec<u8> = Vec::new();
    let f64s = |body: &mut Vec<u8>, values: &[f64]| {
        // Every f64 here starts at a multiple of 8 once the header's padding is in.
        assert_eq!(body.len() % 8, 0);
        for v in values {
            body.extend_from_slice(&v.to_le_bytes());
        }
    };
    body.extend_from_slice(&7i32.to_le_bytes()); // stamp.sec at 0
    body.extend_from_slice(&500u32.to_le_bytes()); // stamp.nanosec at 4
    body.extend_from_slice(&9u32.to_le_bytes()); // frame_id length (with NUL) at 8
    body.extend_from_slice(b"imu_link\0"); // 12..21
    body.extend_from_slice(&[0, 0, 0]); // pad to 24 for the first f64
    f64s(&mut body, &[0.0, 0.0, 0.0, 1.0]);
    f64s(&mut body, &imu.orientation_covariance);
    f64s(&mut body, &[0.0, 0.0, 0.0]);
    f64s(&mut body, &imu.angular_velocity_covariance);
    f64s(&mut body, &[0.25, -0.5, 9.80665]);
    f64s(&mut body, &imu.linear_acceleration_covariance);
    assert_eq!(body.len(), 24 + 8 * (4 + 9 + 3 + 9 + 3 + 9));
    expected.extend_from_slice(&body);
    assert_eq!(to_cdr_le(&imu).unwrap(), expected);
}

#[test]
fn alignment_counts_from_the_body_not_the_header() {
    // Clock is two u32-sized words; a Float64 body is its 8 bytes at offset 0 (no padding
    // after the 4-byte header, which would appear if alignment counted from the header).
    let encoded = to_cdr_le(&Float64 { data: 1.5 }).unwrap();
    assert_eq!(encoded.len(), 4 + 8);
    assert_eq!(&encoded[4..], &1.5f64.to_le_bytes());
    let clock = to_cdr_le(&Clock {
        clock: Time {
            sec: -1,
            nanosec: 2,
        },
    })
    .unwrap();
    assert_eq!(clock, [0, 1, 0, 0, 0xff, 0xff, 0xff, 0xff, 2, 0, 0, 0]);
}

#[test]
fn big_endian_payloads_decode_too() {
    let payload = [0x00, 0x00, 0x00, 0x00, 0x3f, 0xf8, 0, 0, 0, 0, 0, 0];
    let value: Float64 = from_cdr(&payload).unwrap();
    assert_eq!(value.data, 1.5);
}

#[test]
fn bad_payloads_are_typed_errors() {
    assert!(matches!(
        from_cdr::<Float64>(&[0, 1]),
        Err(CdrError::TooShort { len: 2 })
    ));
    assert!(matches!(
        from_cdr::<Float64>(&[0, 7, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8]),
        Err(CdrError::UnsupportedEncapsulation { id: [0, 7] })
    ));
    assert!(matches!(
        from_cdr::<Float64>(&[0, 1, 0, 0, 1, 2]),
        Err(CdrError::Decode(_))
    ));
}

fn round_trip<T>(value: &T)
where
    T: serde::Serialize + serde::de::DeserializeOwned + PartialEq + std::fmt::Debug,
{
    let encoded = to_cdr_le(value).unwrap();
    let decoded: T = from_cdr(&encoded).unwrap();
    assert_eq!(&decoded, value);
}

#[test]
fn every_type_round_trips_with_random_contents() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261213);
    for _ in 0..20 {
        let header = Header {
            stamp: Time {
                sec: rng.random(),
                nanosec: rng.random_range(0..1_000_000_000),
            },
            frame_id: "x".repeat(rng.random_range(0..12)),
        };
        round_trip(&small_imu());
        round_trip(&Clock {
            clock: header.stamp,
        });
        round_trip(&Float64 { data: rng.random() });
        round_trip(&DiagnosticArray {
            header: header.clone(),
            status: (0..rng.random_range(0..4))
                .map(|i| DiagnosticStatus {
                    level: DiagnosticStatus::WARN,
                    name: format!("gearbox_sim: task {i}"),
                    message: "ok".into(),
                    hardware_id: "sim".into(),
                    values: vec![KeyValue {
                        key: "k".into(),
                        value: format!("{i}"),
                    }],
                })
                .collect(),
        });
        let n = rng.random_range(0..50);
        round_trip(&VibrationBatch {
            header: header.clone(),
            sample_rate_hz: 26_667.0,
            first_sample_index: rng.random(),
            accel_x_mps2: (0..n).map(|_| rng.random()).collect(),
            accel_y_mps2: (0..n).map(|_| rng.random()).collect(),
            accel_z_mps2: (0..n).map(|_| rng.random()).collect(),
            noise_stddev_mps2: 0.058,
        });
        round_trip(&GearFaultFeatures {
            header: header.clone(),
            channel: "driver/accel_y".into(),
            tracked_gear: "driven".into(),
            sample_count: rng.random(),
            mesh_harmonic_count: 3,
            sideband_order_count: 2,
            mesh_harmonic_amplitudes_mps2: (0..3).map(|_| rng.random()).collect(),
            sideband_amplitudes_tracked_mps2: (0..12).map(|_| rng.random()).collect(),
            sideband_amplitudes_other_mps2: (0..12).map(|_| rng.random()).collect(),
            fm4: rng.random(),
            ..Default::default()
        });
        round_trip(&GearboxState {
            header,
            crack_depth_m: rng.random(),
            cracked_gear: "driven".into(),
            pairs_in_contact: rng.random_range(1..3),
            driver_teeth_in_contact: vec![rng.random(), rng.random()],
            driven_teeth_in_contact: vec![rng.random()],
            cracked_tooth_in_contact: rng.random(),
            faults: vec![
                GearFault {
                    kind: "spall".into(),
                    gear: "driven".into(),
                    tooth: rng.random_range(0..40),
                    depth_m: rng.random(),
                    length_m: rng.random(),
                    width_m: rng.random(),
                    ..Default::default()
                },
                GearFault {
                    kind: "eccentricity".into(),
                    gear: "driver".into(),
                    tooth: -1,
                    count: rng.random(),
                    amplitude_m: rng.random(),
                    phase_rad: rng.random(),
                    ..Default::default()
                },
            ],
            ..Default::default()
        });
    }
}

#[test]
fn time_converts_to_and_from_nanoseconds() {
    for ns in [
        0i64,
        1,
        999_999_999,
        1_000_000_000,
        -1,
        1_767_225_600_123_456_789,
    ] {
        assert_eq!(Time::from_nanos(ns).to_nanos(), ns);
    }
    assert_eq!(
        Time::from_nanos(-1),
        Time {
            sec: -1,
            nanosec: 999_999_999
        }
    );
    assert_eq!(Time::from_nanos(i64::MAX).sec, i32::MAX);
}
