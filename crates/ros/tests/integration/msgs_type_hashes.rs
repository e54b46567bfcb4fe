//! RIHS01 type hashes (REP-2016) and DDS names against values published by ROS 2 itself.
//!
//! Oracles: the hashes rosidl generated for the Jazzy interface packages, as they appear
//! in rosidl_generator_c output (`*__description.c`, `*_EXPECTED_HASH` / `get_type_hash`)
//! of colcon builds on GitHub, and for Imu the value measured in `docs/design/bags.md`.

use gearbox_sim_ros::msgs::builtin_interfaces::Time;
use gearbox_sim_ros::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use gearbox_sim_ros::msgs::gearbox_sim::{
    GearFault, GearFaultFeatures, GearSpectrum, GearboxState, VibrationBatch,
};
use gearbox_sim_ros::msgs::geometry_msgs::{Quaternion, Vector3};
use gearbox_sim_ros::msgs::rosgraph_msgs::Clock;
use gearbox_sim_ros::msgs::sensor_msgs::Imu;
use gearbox_sim_ros::msgs::std_msgs::{Bool, Float64, Header};
use gearbox_sim_ros::msgs::{RosType, definition, registry};

fn hash_of<T: RosType>() -> String {
    T::type_hash().expect("hash computable")
}

#[test]
fn hashes_match_those_rosidl_generated_for_jazzy() {
    let known = [
        (
            hash_of::<Imu>(),
            "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b",
        ),
        (
            hash_of::<Time>(),
            "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
        ),
        (
            hash_of::<Header>(),
            "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
        ),
        (
            hash_of::<Float64>(),
            "RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a",
        ),
        (
            hash_of::<Bool>(),
            "RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9",
        ),
        (
            hash_of::<Vector3>(),
            "RIHS01_cc12fe83e4c02719f1ce8070bfd14aecd40f75a96696a67a2a1f37f7dbb0765d",
        ),
        (
            hash_of::<Quaternion>(),
            "RIHS01_8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684",
        ),
        (
            hash_of::<KeyValue>(),
            "RIHS01_d68081eaa540288c5440753baecef0c4e16e81a5f78ad68902ded5100413bb42",
        ),
        (
            hash_of::<DiagnosticStatus>(),
            "RIHS01_b0e3e692ea2d54a8af2f4ef1930e81556a2db55216b771f8a7d2724ed47bf0e4",
        ),
        (
            hash_of::<DiagnosticArray>(),
            "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
        ),
        (
            hash_of::<Clock>(),
            "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
        ),
    ];
    for (computed, expected) in known {
        assert_eq!(computed, expected);
    }
}

#[test]
fn our_types_hash_to_well_formed_distinct_values() {
    let hashes = [
        hash_of::<VibrationBatch>(),
        hash_of::<GearFaultFeatures>(),
        hash_of::<GearboxState>(),
        hash_of::<GearSpectrum>(),
        hash_of::<GearFault>(),
    ];
    for hash in &hashes {
        let hex = hash.strip_prefix("RIHS01_").expect("RIHS01 prefix");
        assert_eq!(hex.len(), 64);
        assert!(
            hex.chars()
                .all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase())
        );
    }
    assert_ne!(hashes[0], hashes[1]);
    assert_ne!(hashes[1], hashes[2]);
    assert_ne!(hashes[2], hashes[3]);
    assert_eq!(
        GearSpectrum::dds_type_name(),
        "gearbox_sim::msg::dds_::GearSpectrum_"
    );
}

#[test]
fn the_hash_changes_with_a_field_but_not_with_comments_or_defaults() {
    // REP-2016: comments and default values are not part of the type description.
    let mut lookup = registry().clone();
    let base = definition::type_hash(&lookup, "geometry_msgs/msg/Vector3").unwrap();
    lookup.insert(
        "geometry_msgs/msg/Vector3".into(),
        "# another comment\nfloat64 x 1.5\nfloat64 y\nfloat64 z # trailing\n".into(),
    );
    assert_eq!(
        definition::type_hash(&lookup, "geometry_msgs/msg/Vector3").unwrap(),
        base
    );
    lookup.insert(
        "geometry_msgs/msg/Vector3".into(),
        "float64 x\nfloat64 y\nfloat32 z\n".into(),
    );
    assert_ne!(
        definition::type_hash(&lookup, "geometry_msgs/msg/Vector3").unwrap(),
        base
    );
}

#[test]
fn bounded_sequences_give_no_hash_rather_than_a_guess() {
    let mut lookup = registry().clone();
    lookup.insert(
        "test_msgs/msg/Bounded".into(),
        "float64[<=3] values\n".into(),
    );
    assert!(definition::type_hash(&lookup, "test_msgs/msg/Bounded").is_err());
}

#[test]
fn dds_type_names_follow_the_ros2_mangling() {
    // docs/design/ros.md: topic types are matched by `pkg::msg::dds_::Type_`.
    assert_eq!(Imu::dds_type_name(), "sensor_msgs::msg::dds_::Imu_");
    assert_eq!(Clock::dds_type_name(), "rosgraph_msgs::msg::dds_::Clock_");
    assert_eq!(
        VibrationBatch::dds_type_name(),
        "gearbox_sim::msg::dds_::VibrationBatch_"
    );
}
