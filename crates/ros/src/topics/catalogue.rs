//! The topic catalogue: every topic the node publishes, defined once (name, ROS type, offered
//! QoS, sensor side). The node's publishers, the rosbag writer and any other topic sink derive
//! their topics from [`TopicId`], so a topic cannot be published under one name or QoS and
//! recorded under another.
//!
//! Order: [`TopicId::ALL`] is the order in which a bag adds its topics (the MCAP channel ids
//! follow it, so it is part of the bag's bytes).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::msgs::RosType;
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::gearbox_sim::{GearFaultFeatures, GearSpectrum, GearboxState, VibrationBatch};
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::sensor_msgs::Imu;
use crate::recording::QosProfile;
use gearbox_sim_core::physics::GearSide;

/// How a publisher delivers the data topics, which decides the QoS they offer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// Each message at its deadline (a real-time factor above 0, or an offline recording of
    /// such a run): sensor topics offer the ROS sensor-data profile.
    Paced,
    /// As fast as the subscribers take the data (real-time factor 0): sensor topics offer
    /// reliable keep-all, so a full send window blocks the writer instead of overwriting
    /// unacknowledged samples.
    Unpaced,
}

/// Which topics somebody takes (a matched subscription, a bag, a live view): shared between
/// the publishing loop, which knows, and the topic builder on the simulation thread, which
/// then does not build the messages of a topic nobody takes (the 5 kHz IMU topic above all).
/// Every topic is taken until told otherwise.
#[derive(Debug, Clone)]
pub struct TopicDemand(Arc<[AtomicBool; TopicId::ALL.len()]>);

impl Default for TopicDemand {
    fn default() -> Self {
        Self(Arc::new(std::array::from_fn(|_| AtomicBool::new(true))))
    }
}

impl TopicDemand {
    /// Whether somebody takes `topic`. A change becomes visible to the other thread within a
    /// chunk or two; what is lost meanwhile is what a subscriber matching a little later
    /// would miss.
    #[inline]
    pub fn wants(&self, topic: TopicId) -> bool {
        self.0[topic as usize].load(Ordering::Relaxed)
    }

    /// Records whether somebody takes `topic`.
    pub fn set(&self, topic: TopicId, taken: bool) {
        self.0[topic as usize].store(taken, Ordering::Relaxed);
    }
}

/// One topic of the catalogue.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TopicId {
    /// `imu/data_raw`: the driver accelerometer as `sensor_msgs/Imu` (REP-145).
    DriverImu,
    /// `vibration`: every driver sensor sample, in batches.
    DriverVibration,
    /// `driven/imu/data_raw`.
    DrivenImu,
    /// `driven/vibration`.
    DrivenVibration,
    /// `fault_features`: one message per feature window and channel.
    Features,
    /// `ground_truth`: the model state.
    GroundTruth,
    /// `/diagnostics` (REP-107).
    Diagnostics,
    /// `/clock` (sim time only).
    Clock,
    /// `spectrum`: the amplitude and envelope spectra of every feature window and channel.
    Spectrum,
}

impl TopicId {
    /// Every topic, in the order a bag adds them.
    pub const ALL: [TopicId; 9] = [
        TopicId::DriverImu,
        TopicId::DriverVibration,
        TopicId::DrivenImu,
        TopicId::DrivenVibration,
        TopicId::Features,
        TopicId::GroundTruth,
        TopicId::Diagnostics,
        TopicId::Clock,
        TopicId::Spectrum,
    ];

    /// The `imu/data_raw` topic of a side.
    pub fn imu(side: GearSide) -> Self {
        match side {
            GearSide::Driver => TopicId::DriverImu,
            GearSide::Driven => TopicId::DrivenImu,
        }
    }

    /// The `vibration` topic of a side.
    pub fn vibration(side: GearSide) -> Self {
        match side {
            GearSide::Driver => TopicId::DriverVibration,
            GearSide::Driven => TopicId::DrivenVibration,
        }
    }

    /// Position in [`TopicId::ALL`], for per-topic arrays.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The name: relative (a namespace moves it) except `/diagnostics` and `/clock`.
    pub fn name(self) -> &'static str {
        match self {
            TopicId::DriverImu => "imu/data_raw",
            TopicId::DriverVibration => "vibration",
            TopicId::DrivenImu => "driven/imu/data_raw",
            TopicId::DrivenVibration => "driven/vibration",
            TopicId::Features => "fault_features",
            TopicId::GroundTruth => "ground_truth",
            TopicId::Diagnostics => "/diagnostics",
            TopicId::Clock => "/clock",
            TopicId::Spectrum => "spectrum",
        }
    }

    /// The ROS type, `pkg/msg/Type`.
    pub fn type_name(self) -> &'static str {
        match self {
            TopicId::DriverImu | TopicId::DrivenImu => Imu::TYPE_NAME,
            TopicId::DriverVibration | TopicId::DrivenVibration => VibrationBatch::TYPE_NAME,
            TopicId::Features => GearFaultFeatures::TYPE_NAME,
            TopicId::GroundTruth => GearboxState::TYPE_NAME,
            TopicId::Diagnostics => DiagnosticArray::TYPE_NAME,
            TopicId::Clock => Clock::TYPE_NAME,
            TopicId::Spectrum => GearSpectrum::TYPE_NAME,
        }
    }

    /// The accelerometer whose samples the topic carries, `None` for the others.
    pub fn side(self) -> Option<GearSide> {
        match self {
            TopicId::DriverImu | TopicId::DriverVibration => Some(GearSide::Driver),
            TopicId::DrivenImu | TopicId::DrivenVibration => Some(GearSide::Driven),
            _ => None,
        }
    }

    /// The QoS the publisher offers (and a bag records): sensor topics per `delivery`,
    /// features, ground truth and diagnostics reliable keep-last 10 (ROS default;
    /// diagnostic_updater's), `/clock` best effort keep-last 1 (rclcpp's `ClockQoS`).
    pub fn offered_qos(self, delivery: Delivery) -> QosProfile {
        match (self, self.side()) {
            (TopicId::Clock, _) => QosProfile::clock(),
            (_, Some(_)) => match delivery {
                Delivery::Paced => QosProfile::sensor_data(),
                Delivery::Unpaced => QosProfile::reliable_keep_all(),
            },
            (_, None) => QosProfile::reliable(10),
        }
    }

    /// Whether the topic exists for these fitted sensors (`[driver, driven]`) and clock.
    pub fn is_present(self, fitted: [bool; 2], with_clock: bool) -> bool {
        match (self, self.side()) {
            (TopicId::Clock, _) => with_clock,
            (_, Some(side)) => fitted[side.index()],
            (_, None) => true,
        }
    }

    /// The topics present for these fitted sensors and clock, in catalogue order.
    pub fn present(fitted: [bool; 2], with_clock: bool) -> impl Iterator<Item = TopicId> {
        Self::ALL
            .into_iter()
            .filter(move |t| t.is_present(fitted, with_clock))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::{History, Reliability};

    #[test]
    fn names_and_sides_follow_the_catalogue() {
        for (i, id) in TopicId::ALL.into_iter().enumerate() {
            assert_eq!(id.index(), i);
            if let Some(side) = id.side() {
                assert!(id == TopicId::imu(side) || id == TopicId::vibration(side));
                // Driven topics live under `driven/`; the driver's at the top.
                assert_eq!(id.name().starts_with("driven/"), side == GearSide::Driven);
            }
        }
        let absolute: Vec<_> = TopicId::ALL
            .into_iter()
            .filter(|t| t.name().starts_with('/'))
            .collect();
        assert_eq!(absolute, [TopicId::Diagnostics, TopicId::Clock]);
    }

    #[test]
    fn unpaced_sensor_topics_offer_reliable_keep_all() {
        for id in [TopicId::DriverImu, TopicId::DrivenVibration] {
            let qos = id.offered_qos(Delivery::Unpaced);
            assert_eq!(qos.history, History::KeepAll);
            assert_eq!(qos.reliability, Reliability::Reliable);
            assert_eq!(id.offered_qos(Delivery::Paced), QosProfile::sensor_data());
        }
        // Delivery changes only the sensor topics.
        for id in [TopicId::Features, TopicId::Diagnostics, TopicId::Clock] {
            assert_eq!(
                id.offered_qos(Delivery::Paced),
                id.offered_qos(Delivery::Unpaced)
            );
        }
    }

    #[test]
    fn present_topics_follow_the_fitted_sensors() {
        let driven_only: Vec<_> = TopicId::present([false, true], false).collect();
        assert_eq!(
            driven_only,
            [
                TopicId::DrivenImu,
                TopicId::DrivenVibration,
                TopicId::Features,
                TopicId::GroundTruth,
                TopicId::Diagnostics,
                TopicId::Spectrum
            ]
        );
        assert_eq!(TopicId::present([true, true], true).count(), 9);
    }
}
