//! The watched outputs of the node under test: one subscription per watched topic, its
//! messages recorded into the bench's bag, and the level each message reports.

use futures::StreamExt;
use futures::stream::LocalBoxStream;

use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::gearbox_sim::GearFaultFeatures;
use crate::msgs::std_msgs::{Bool, Float64};
use crate::msgs::{RosType, from_cdr};
use crate::node::publishers::message_type_name;
use crate::recording::{BagError, BagWriter, QosProfile, RawTopicId};
use crate::ros::{RosNode, RosNodeError};
use gearbox_sim_core::scenario::bench::{Level, Watch, WatchKind};

/// One message of a watched topic.
#[derive(Debug, Clone, PartialEq)]
pub enum WatchedMessage {
    /// `diagnostic_msgs/msg/DiagnosticArray`.
    Diagnostics(DiagnosticArray),
    /// `std_msgs/msg/Bool`.
    Bool(Bool),
    /// `std_msgs/msg/Float64`.
    Float64(Float64),
    /// `gearbox_sim/msg/GearFaultFeatures`.
    Features(Box<GearFaultFeatures>),
}

/// Why a recorded message could not be read.
#[derive(Debug, thiserror::Error)]
#[error("{topic}: {reason}")]
pub struct WatchDecodeError {
    /// The topic.
    pub topic: String,
    /// What went wrong.
    pub reason: String,
}

impl WatchedMessage {
    /// Decodes a CDR payload of the type `kind` watches.
    pub fn decode(kind: &WatchKind, topic: &str, payload: &[u8]) -> Result<Self, WatchDecodeError> {
        let err = |e: crate::msgs::CdrError| WatchDecodeError {
            topic: topic.to_string(),
            reason: e.to_string(),
        };
        Ok(match kind {
            WatchKind::Diagnostics { .. } => Self::Diagnostics(from_cdr(payload).map_err(err)?),
            WatchKind::Bool { .. } => Self::Bool(from_cdr(payload).map_err(err)?),
            WatchKind::Float64 { .. } => Self::Float64(from_cdr(payload).map_err(err)?),
            WatchKind::Features { .. } => Self::Features(Box::new(from_cdr(payload).map_err(err)?)),
        })
    }

    /// The level this message reports under `kind`; None when it reports nothing of what is
    /// watched (a `DiagnosticArray` without the chosen status, or with only the bench's own).
    /// `bench_node` is the bench's node name: statuses named `"<bench_node>: ..."` are its own.
    pub fn level(&self, kind: &WatchKind, bench_node: &str) -> Option<Level> {
        match (self, kind) {
            (Self::Diagnostics(array), WatchKind::Diagnostics { status }) => {
                let own = format!("{bench_node}: ");
                array
                    .status
                    .iter()
                    .filter(|s| match status {
                        Some(name) => &s.name == name,
                        None => !s.name.starts_with(&own),
                    })
                    .filter_map(|s| Level::from_byte(s.level))
                    .max()
            }
            (Self::Bool(b), WatchKind::Bool { alarm_level }) => {
                Some(if b.data { *alarm_level } else { Level::Ok })
            }
            (Self::Float64(f), WatchKind::Float64 { warn, error }) => {
                Some(WatchKind::threshold_level(f.data, *warn, *error))
            }
            (Self::Features(f), WatchKind::Features { field, warn, error }) => {
                feature_value(f, field).map(|v| WatchKind::threshold_level(v, *warn, *error))
            }
            _ => None,
        }
    }

    /// Whether this is the bench's own `/diagnostics` message come back through the watch
    /// (every status is the bench node's): already in the bag, not recorded twice.
    pub fn is_bench_echo(&self, bench_node: &str) -> bool {
        let own = format!("{bench_node}: ");
        match self {
            Self::Diagnostics(array) => {
                !array.status.is_empty() && array.status.iter().all(|s| s.name.starts_with(&own))
            }
            _ => false,
        }
    }
}

/// The indicator `field` of a features message (the names of
/// [`gearbox_sim_core::scenario::bench::FEATURE_FIELDS`]).
pub fn feature_value(f: &GearFaultFeatures, field: &str) -> Option<f64> {
    Some(match field {
        "rms_mps2" => f.rms_mps2,
        "kurtosis" => f.kurtosis,
        "crest_factor" => f.crest_factor,
        "peak_to_peak_mps2" => f.peak_to_peak_mps2,
        "skewness" => f.skewness,
        "sideband_energy_ratio" => f.sideband_energy_ratio,
        "fm0" => f.fm0,
        "fm4" => f.fm4,
        "m6a" => f.m6a,
        "m8a" => f.m8a,
        "na4" => f.na4,
        "nb4" => f.nb4,
        "energy_ratio" => f.energy_ratio,
        "sideband_level_factor" => f.sideband_level_factor,
        "sideband_index" => f.sideband_index,
        "envelope_tracked_shaft_amplitude_mps2" => f.envelope_tracked_shaft_amplitude_mps2,
        _ => return None,
    })
}

/// QoS the bench subscribes with: best effort matches reliable and best-effort publishers
/// alike; keep last 100 covers bursts.
fn watch_qos() -> ros2_client::QosProfile {
    use ros2_client::qos::{Durability, History, Reliability};
    ros2_client::QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 100 })
}

/// A subscription to one watched topic.
pub enum WatchedSubscription {
    /// `diagnostic_msgs/msg/DiagnosticArray`.
    Diagnostics(ros2_client::Subscription<DiagnosticArray>),
    /// `std_msgs/msg/Bool`.
    Bool(ros2_client::Subscription<Bool>),
    /// `std_msgs/msg/Float64`.
    Float64(ros2_client::Subscription<Float64>),
    /// `gearbox_sim/msg/GearFaultFeatures`.
    Features(ros2_client::Subscription<GearFaultFeatures>),
}

impl WatchedSubscription {
    /// Subscribes to `watch`'s topic with its type.
    pub fn create(node: &mut RosNode, watch: &Watch) -> Result<Self, RosNodeError> {
        fn sub<M: RosType + ros2_client::Message + 'static>(
            node: &mut RosNode,
            topic: &str,
        ) -> Result<ros2_client::Subscription<M>, RosNodeError> {
            node.subscription::<M>(topic, message_type_name(M::TYPE_NAME), &watch_qos())
        }
        let topic = watch.topic.as_str();
        Ok(match watch.kind {
            WatchKind::Diagnostics { .. } => Self::Diagnostics(sub(node, topic)?),
            WatchKind::Bool { .. } => Self::Bool(sub(node, topic)?),
            WatchKind::Float64 { .. } => Self::Float64(sub(node, topic)?),
            WatchKind::Features { .. } => Self::Features(sub(node, topic)?),
        })
    }

    /// The messages, tagged with `index` (read errors are skipped: a sample that does not
    /// decode is not a report).
    pub fn stream(&self, index: usize) -> LocalBoxStream<'_, (usize, WatchedMessage)> {
        macro_rules! tagged {
            ($sub:expr, $wrap:expr) => {
                $sub.async_stream()
                    .filter_map(
                        move |item| async move { item.ok().map(|(m, _)| (index, $wrap(m))) },
                    )
                    .boxed_local()
            };
        }
        match self {
            Self::Diagnostics(s) => tagged!(s, WatchedMessage::Diagnostics),
            Self::Bool(s) => tagged!(s, WatchedMessage::Bool),
            Self::Float64(s) => tagged!(s, WatchedMessage::Float64),
            Self::Features(s) => {
                tagged!(s, |m| WatchedMessage::Features(Box::new(m)))
            }
        }
    }
}

/// Why a watched topic cannot go into the bench's bag.
#[derive(Debug, thiserror::Error)]
pub enum WatchError {
    /// The bench itself publishes the topic, with another type.
    #[error("watched topic {topic}: the bench publishes it as {bench_type}, not {watched_type}")]
    TypeClash {
        /// The topic.
        topic: String,
        /// The bench's type.
        bench_type: String,
        /// The watched type.
        watched_type: &'static str,
    },
    /// The bag refused the topic.
    #[error(transparent)]
    Bag(#[from] BagError),
}

/// The bag topic of `watch`: the bench's own topic of that name when it has one of the same
/// type (`/diagnostics`), else a new topic recorded with the QoS the bench subscribed with.
pub fn bag_topic(bag: &mut BagWriter, watch: &Watch) -> Result<RawTopicId, WatchError> {
    let name = watch.topic.as_str();
    let watched_type = watch.kind.type_name();
    if let Some((id, bench_type)) = bag.find_topic(name) {
        return if bench_type == watched_type {
            Ok(id)
        } else {
            Err(WatchError::TypeClash {
                topic: name.to_string(),
                bench_type: bench_type.to_string(),
                watched_type,
            })
        };
    }
    let qos = QosProfile::sensor_data();
    Ok(match watch.kind {
        WatchKind::Diagnostics { .. } => bag.add_topic::<DiagnosticArray>(name, &qos)?.raw(),
        WatchKind::Bool { .. } => bag.add_topic::<Bool>(name, &qos)?.raw(),
        WatchKind::Float64 { .. } => bag.add_topic::<Float64>(name, &qos)?.raw(),
        WatchKind::Features { .. } => bag.add_topic::<GearFaultFeatures>(name, &qos)?.raw(),
    })
}

/// Writes one watched message on `topic` at `time_ns`.
pub fn write_to_bag(
    bag: &mut BagWriter,
    topic: RawTopicId,
    message: &WatchedMessage,
    time_ns: u64,
) -> Result<(), BagError> {
    match message {
        WatchedMessage::Diagnostics(m) => bag.write_message(topic, m, time_ns),
        WatchedMessage::Bool(m) => bag.write_message(topic, m, time_ns),
        WatchedMessage::Float64(m) => bag.write_message(topic, m, time_ns),
        WatchedMessage::Features(m) => bag.write_message(topic, m.as_ref(), time_ns),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::diagnostic_msgs::DiagnosticStatus;

    fn array(statuses: &[(&str, u8)]) -> WatchedMessage {
        WatchedMessage::Diagnostics(DiagnosticArray {
            status: statuses
                .iter()
                .map(|(name, level)| DiagnosticStatus {
                    level: *level,
                    name: name.to_string(),
                    ..DiagnosticStatus::default()
                })
                .collect(),
            ..DiagnosticArray::default()
        })
    }

    #[test]
    fn levels_of_each_kind() {
        let worst = WatchKind::Diagnostics { status: None };
        let named = WatchKind::Diagnostics {
            status: Some("mon: gear".into()),
        };
        let m = array(&[
            ("gearbox_sim: gear mesh", 2),
            ("mon: gear", 1),
            ("mon: x", 0),
        ]);
        // The bench's own ERROR does not count; the worst of the others is WARN.
        assert_eq!(m.level(&worst, "gearbox_sim"), Some(Level::Warn));
        assert_eq!(m.level(&named, "gearbox_sim"), Some(Level::Warn));
        assert_eq!(array(&[("mon: x", 0)]).level(&named, "gearbox_sim"), None);
        assert!(array(&[("gearbox_sim: simulator", 0)]).is_bench_echo("gearbox_sim"));
        assert!(!m.is_bench_echo("gearbox_sim"));
        let b = WatchKind::Bool {
            alarm_level: Level::Warn,
        };
        assert_eq!(
            WatchedMessage::Bool(Bool { data: true }).level(&b, ""),
            Some(Level::Warn)
        );
        assert_eq!(
            WatchedMessage::Bool(Bool { data: false }).level(&b, ""),
            Some(Level::Ok)
        );
        let f = WatchKind::Float64 {
            warn: 0.5,
            error: Some(0.8),
        };
        for (value, level) in [(0.49, Level::Ok), (0.5, Level::Warn), (0.9, Level::Error)] {
            assert_eq!(
                WatchedMessage::Float64(Float64 { data: value }).level(&f, ""),
                Some(level)
            );
        }
        let features = WatchKind::Features {
            field: "fm4".into(),
            warn: 3.0,
            error: None,
        };
        let msg = WatchedMessage::Features(Box::new(GearFaultFeatures {
            fm4: 3.5,
            ..GearFaultFeatures::default()
        }));
        assert_eq!(msg.level(&features, ""), Some(Level::Warn));
        for field in gearbox_sim_core::scenario::bench::FEATURE_FIELDS {
            assert!(
                feature_value(&GearFaultFeatures::default(), field).is_some(),
                "{field}"
            );
        }
    }
}
