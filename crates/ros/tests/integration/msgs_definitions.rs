//! The Rust wire types against their `.msg` files, and the MCAP definition text.
//!
//! The layout check parses each `.msg` and compares it with the serde layout of a sample
//! value (field names, order, element types, array kinds), so any drift fails here.
//! The full-text oracle is rosbag2_storage_mcap's rule (`message_definition_cache.cpp`,
//! `get_full_text`) applied by hand.

use gearbox_sim_ros::msgs::builtin_interfaces::{Duration, Time};
use gearbox_sim_ros::msgs::definition::{self, ArrayKind, BaseType, DefinitionError};
use gearbox_sim_ros::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use gearbox_sim_ros::msgs::gearbox_sim::{
    GearFault, GearFaultFeatures, GearboxState, VibrationBatch,
};
use gearbox_sim_ros::msgs::geometry_msgs::{Quaternion, Vector3};
use gearbox_sim_ros::msgs::rosgraph_msgs::Clock;
use gearbox_sim_ros::msgs::sensor_msgs::Imu;
use gearbox_sim_ros::msgs::std_msgs::{Bool, Float64, Header};
use gearbox_sim_ros::msgs::{RosType, check_layout, registry};
use serde::{Deserialize, Serialize};

fn sample_diagnostics() -> DiagnosticArray {
    DiagnosticArray {
        header: Header::default(),
        status: vec![DiagnosticStatus {
            values: vec![KeyValue::default()],
            ..Default::default()
        }],
    }
}

#[test]
fn every_wire_type_matches_its_msg_file() {
    check_layout(&Time::default()).unwrap();
    check_layout(&Duration::default()).unwrap();
    check_layout(&Header::default()).unwrap();
    check_layout(&Float64::default()).unwrap();
    check_layout(&Bool::default()).unwrap();
    check_layout(&Vector3::default()).unwrap();
    check_layout(&Quaternion::default()).unwrap();
    check_layout(&Imu::default()).unwrap();
    check_layout(&KeyValue::default()).unwrap();
    check_layout(&DiagnosticStatus {
        values: vec![KeyValue::default()],
        ..Default::default()
    })
    .unwrap();
    check_layout(&sample_diagnostics()).unwrap();
    check_layout(&Clock::default()).unwrap();
    check_layout(&VibrationBatch {
        accel_x_mps2: vec![0.0],
        accel_y_mps2: vec![0.0],
        accel_z_mps2: vec![0.0],
        ..Default::default()
    })
    .unwrap();
    check_layout(&GearFaultFeatures {
        mesh_harmonic_amplitudes_mps2: vec![0.0],
        sideband_amplitudes_tracked_mps2: vec![0.0],
        sideband_amplitudes_other_mps2: vec![0.0],
        ..Default::default()
    })
    .unwrap();
    check_layout(&GearboxState {
        driver_teeth_in_contact: vec![0],
        driven_teeth_in_contact: vec![0],
        faults: vec![GearFault::default()],
        ..Default::default()
    })
    .unwrap();
    check_layout(&GearFault::default()).unwrap();
}

// A Vector3 look-alike with two fields swapped: the check must reject it.
#[derive(Serialize, Deserialize)]
struct SwappedVector3 {
    y: f64,
    x: f64,
    z: f64,
}

// A Vector3 look-alike with a narrower field type.
#[derive(Serialize, Deserialize)]
struct NarrowVector3 {
    x: f64,
    y: f64,
    z: f32,
}

#[test]
fn a_drifted_struct_fails_the_layout_check() {
    let swapped = definition::check_layout(
        registry(),
        "geometry_msgs/msg/Vector3",
        &SwappedVector3 {
            y: 0.0,
            x: 0.0,
            z: 0.0,
        },
    );
    assert!(matches!(
        swapped,
        Err(DefinitionError::LayoutMismatch { .. })
    ));
    let narrow = definition::check_layout(
        registry(),
        "geometry_msgs/msg/Vector3",
        &NarrowVector3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        },
    );
    assert!(matches!(
        narrow,
        Err(DefinitionError::LayoutMismatch { .. })
    ));
    // An empty sequence hides its element type: the check asks for a sample element.
    let empty = check_layout(&DiagnosticArray::default());
    assert!(matches!(empty, Err(DefinitionError::LayoutMismatch { .. })));
}

#[test]
fn parser_reads_fields_arrays_constants_and_defaults() {
    let spec = definition::parse_msg(
        "diagnostic_msgs/msg/DiagnosticStatus",
        DiagnosticStatus::MSG_TEXT,
    )
    .unwrap();
    let names: Vec<&str> = spec.fields.iter().map(|f| f.name.as_str()).collect();
    // DiagnosticStatus.msg: the four `byte X=n` lines are constants, not fields.
    assert_eq!(names, ["level", "name", "message", "hardware_id", "values"]);
    assert_eq!(spec.fields[0].base, BaseType::Primitive("byte".into()));
    assert_eq!(spec.fields[4].array, ArrayKind::Unbounded);
    let imu = definition::parse_msg("sensor_msgs/msg/Imu", Imu::MSG_TEXT).unwrap();
    assert_eq!(imu.fields[2].array, ArrayKind::Fixed(9));
    let quaternion =
        definition::parse_msg("geometry_msgs/msg/Quaternion", Quaternion::MSG_TEXT).unwrap();
    assert_eq!(quaternion.fields.len(), 4, "defaults are not fields");
    assert!(definition::parse_msg("a/msg/B", "float64\n").is_err());
    assert!(definition::parse_msg("a/msg/B", "float64 BadName\n").is_err());
}

const RULE: &str =
    "================================================================================";

#[test]
fn imu_full_definition_follows_rosbag2s_rule() {
    let expected = format!(
        "{imu}\n{RULE}\nMSG: geometry_msgs/Quaternion\n{q}\n{RULE}\nMSG: geometry_msgs/Vector3\n{v}\n{RULE}\nMSG: std_msgs/Header\n{h}\n{RULE}\nMSG: builtin_interfaces/Time\n{t}",
        imu = Imu::MSG_TEXT,
        q = Quaternion::MSG_TEXT,
        v = Vector3::MSG_TEXT,
        h = Header::MSG_TEXT,
        t = Time::MSG_TEXT,
    );
    assert_eq!(Imu::full_definition().unwrap(), expected);
}

#[test]
fn same_package_dependencies_get_their_package_prefix() {
    // DiagnosticArray.msg says `DiagnosticStatus[] status`: the block is named
    // `diagnostic_msgs/DiagnosticStatus`, and KeyValue (already a dependency of it) once.
    let text = DiagnosticArray::full_definition().unwrap();
    let blocks: Vec<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("MSG: "))
        .collect();
    assert_eq!(
        blocks,
        [
            "diagnostic_msgs/DiagnosticStatus",
            "diagnostic_msgs/KeyValue",
            "std_msgs/Header",
            "builtin_interfaces/Time"
        ]
    );
}

#[test]
fn our_msg_files_are_embedded_verbatim() {
    let from_disk = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../msg/GearboxState.msg"
    ))
    .unwrap();
    assert_eq!(GearboxState::MSG_TEXT, from_disk);
    assert!(
        VibrationBatch::full_definition()
            .unwrap()
            .contains("\nMSG: std_msgs/Header\n")
    );
}

#[test]
fn sideband_layout_is_row_major_negative_orders_first() {
    // msg/GearFaultFeatures.msg: [n in 1..H][k in -K..-1, 1..K].
    let features = GearFaultFeatures {
        mesh_harmonic_count: 3,
        sideband_order_count: 2,
        ..Default::default()
    };
    let order: Vec<usize> = (1..=3)
        .flat_map(|n| [-2, -1, 1, 2].map(|k| features.sideband_position(n, k).unwrap()))
        .collect();
    assert_eq!(order, (0..12).collect::<Vec<_>>());
    assert_eq!(features.sideband_position(1, 0), None);
    assert_eq!(features.sideband_position(4, 1), None);
    assert_eq!(features.sideband_position(1, 3), None);
}
