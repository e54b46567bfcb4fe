//! ROS 2 wire types, one module per ROS package, and their CDR encoding.
//!
//! Conventions:
//! - Each struct mirrors one `.msg` file field by field, in file order (CDR has no field
//!   names: order is the layout). `byte`/`char`/`uint8` are `u8`, `float64[9]` is `[f64; 9]`,
//!   `T[]` is `Vec<T>`; no `char`, `Option` or enums (serde would encode them as u32).
//! - The `.msg` texts of the standard types are the Jazzy files of `common_interfaces`
//!   (commit 5283bd97) and `rcl_interfaces` (commit 003987ec), copied verbatim under
//!   `src/msgs/jazzy/`; ours are the files in `msg/` at the top of the repository.
//! - [`RosType`] gives every type its names, the full definition text MCAP embeds and its
//!   RIHS01 type hash (REP-2016), all computed from those texts.
//! - Payloads are CDR little-endian with the 4-byte encapsulation header `00 01 00 00`
//!   ([`to_cdr_le`], [`from_cdr`]); alignment counts from the start of the body.

pub mod builtin_interfaces;
pub mod definition;
pub mod diagnostic_msgs;
pub mod gearbox_sim;
pub mod geometry_msgs;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;

use std::collections::BTreeMap;
use std::sync::OnceLock;

use serde::Serialize;
use serde::de::DeserializeOwned;

pub use definition::DefinitionError;
use definition::MsgLookup;

/// A ROS 2 message type with a `.msg` definition known to this crate.
pub trait RosType: Serialize + DeserializeOwned {
    /// The ROS type name, `pkg/msg/Type` (e.g. `sensor_msgs/msg/Imu`).
    const TYPE_NAME: &'static str;
    /// The verbatim text of this type's own `.msg` file.
    const MSG_TEXT: &'static str;

    /// The DDS type name, e.g. `sensor_msgs::msg::dds_::Imu_`.
    fn dds_type_name() -> String {
        definition::dds_type_name(Self::TYPE_NAME).expect("TYPE_NAME is pkg/msg/Type")
    }

    /// The full `ros2msg` definition text as rosbag2 embeds it in MCAP (root `.msg`, then
    /// every dependency once).
    fn full_definition() -> Result<String, DefinitionError> {
        definition::full_definition_text(registry(), Self::TYPE_NAME)
    }

    /// The RIHS01 type hash (`RIHS01_` + 64 hex digits).
    fn type_hash() -> Result<String, DefinitionError> {
        definition::type_hash(registry(), Self::TYPE_NAME)
    }
}

/// Registers the `.msg` texts of the types named.
macro_rules! registry_of {
    ($($t:ty),* $(,)?) => {{
        let mut map = BTreeMap::new();
        $(map.insert(<$t as RosType>::TYPE_NAME.to_string(), <$t as RosType>::MSG_TEXT.to_string());)*
        map
    }};
}

/// Every `.msg` text this crate knows, by `pkg/msg/Type`.
pub fn registry() -> &'static BTreeMap<String, String> {
    static REGISTRY: OnceLock<BTreeMap<String, String>> = OnceLock::new();
    REGISTRY.get_or_init(|| {
        registry_of!(
            builtin_interfaces::Time,
            builtin_interfaces::Duration,
            std_msgs::Header,
            std_msgs::Float64,
            std_msgs::Bool,
            geometry_msgs::Vector3,
            geometry_msgs::Quaternion,
            sensor_msgs::Imu,
            diagnostic_msgs::KeyValue,
            diagnostic_msgs::DiagnosticStatus,
            diagnostic_msgs::DiagnosticArray,
            rosgraph_msgs::Clock,
            gearbox_sim::VibrationBatch,
            gearbox_sim::GearFaultFeatures,
            gearbox_sim::GearFault,
            gearbox_sim::GearboxState,
            gearbox_sim::GearSpectrum,
        )
    })
}

/// Checks that the serde layout of `sample` matches `T`'s `.msg` (see
/// [`definition::check_layout`]); sequences in `sample` need one element at least.
pub fn check_layout<T: RosType>(sample: &T) -> Result<(), DefinitionError> {
    definition::check_layout(registry() as &dyn MsgLookup, T::TYPE_NAME, sample)
}

/// Encapsulation header of a CDR little-endian payload (RTPS `CDR_LE`, options 0).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// Encapsulation identifier of CDR big-endian (`CDR_BE`).
const CDR_BE_ID: [u8; 2] = [0x00, 0x00];

/// Errors of CDR encoding and decoding.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// The payload is shorter than the 4-byte encapsulation header.
    #[error("CDR payload of {len} bytes is shorter than its 4-byte encapsulation header")]
    TooShort { len: usize },
    /// The encapsulation is neither CDR_LE nor CDR_BE.
    #[error("unsupported CDR encapsulation {id:02x?} (expected 00 01 or 00 00)")]
    UnsupportedEncapsulation { id: [u8; 2] },
    /// The value could not be encoded.
    #[error("CDR encoding failed: {0}")]
    Encode(String),
    /// The body could not be decoded as the requested type.
    #[error("CDR decoding failed: {0}")]
    Decode(String),
}

/// Serializes `message` as a CDR little-endian payload with its encapsulation header.
pub fn to_cdr_le<T: Serialize>(message: &T) -> Result<Vec<u8>, CdrError> {
    let mut payload = Vec::with_capacity(64);
    payload.extend_from_slice(&CDR_LE_HEADER);
    cdr_encoding::to_writer::<T, byteorder::LittleEndian, _>(&mut payload, message)
        .map_err(|e| CdrError::Encode(e.to_string()))?;
    Ok(payload)
}

/// Deserializes a CDR payload (little- or big-endian, with its encapsulation header).
pub fn from_cdr<T: DeserializeOwned>(payload: &[u8]) -> Result<T, CdrError> {
    if payload.len() < 4 {
        return Err(CdrError::TooShort { len: payload.len() });
    }
    let id = [payload[0], payload[1]];
    let body = &payload[4..];
    let decoded = if id == [CDR_LE_HEADER[0], CDR_LE_HEADER[1]] {
        cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body)
    } else if id == CDR_BE_ID {
        cdr_encoding::from_bytes::<T, byteorder::BigEndian>(body)
    } else {
        return Err(CdrError::UnsupportedEncapsulation { id });
    };
    decoded
        .map(|(value, _consumed)| value)
        .map_err(|e| CdrError::Decode(e.to_string()))
}

/// Implements [`RosType`] and `ros2_client::Message` for a wire type.
macro_rules! ros_type {
    ($t:ty, $name:literal, $text:expr) => {
        impl $crate::msgs::RosType for $t {
            const TYPE_NAME: &'static str = $name;
            const MSG_TEXT: &'static str = $text;
        }
        impl ros2_client::Message for $t {}
    };
}
pub(crate) use ros_type;
