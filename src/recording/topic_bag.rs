//! A rosbag2 holding every topic the node publishes ([`crate::topics`]): the one recorder
//! behind the node's `--record` and `simulate --bag`, so both write the same topics with the
//! same QoS metadata.

use std::path::Path;

use super::{BagConfig, BagError, BagSummary, BagWriter, QosProfile, Topic};
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::gearbox_sim::{GearFaultFeatures, GearboxState, VibrationBatch};
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::sensor_msgs::Imu;
use crate::physics::GearSide;
use crate::topics::{self as t, TopicMessage, TopicPayload, side_index};

/// The bag and its topics, by message type (a sensor's topics only when it is fitted).
pub struct TopicBag {
    bag: BagWriter,
    imu: [Option<Topic<Imu>>; 2],
    vibration: [Option<Topic<VibrationBatch>>; 2],
    features: Topic<GearFaultFeatures>,
    ground_truth: Topic<GearboxState>,
    diagnostics: Topic<DiagnosticArray>,
    clock: Option<Topic<Clock>>,
}

impl TopicBag {
    /// Creates the bag in `dir`. `resolve` gives the full name of a relative topic (absolute
    /// ones are kept); `fitted` = [driver, driven] sensors; `sensor_qos` is offered by the IMU
    /// and vibration topics (the others: reliable keep-last 10, `/clock` best effort keep 1).
    pub fn create<E: From<BagError>>(
        dir: &Path,
        config: BagConfig,
        fitted: [bool; 2],
        sensor_qos: &QosProfile,
        with_clock: bool,
        resolve: impl Fn(&str) -> Result<String, E>,
    ) -> Result<Self, E> {
        let mut bag = BagWriter::create(dir, config)?;
        let name = |topic: &str| {
            if topic.starts_with('/') {
                Ok(topic.to_string())
            } else {
                resolve(topic)
            }
        };
        let mut imu = [None, None];
        let mut vibration = [None, None];
        for side in [GearSide::Driver, GearSide::Driven] {
            let i = side_index(side);
            if !fitted[i] {
                continue;
            }
            let (imu_topic, vibration_topic) = match side {
                GearSide::Driver => (t::IMU_TOPIC, t::VIBRATION_TOPIC),
                GearSide::Driven => (t::DRIVEN_IMU_TOPIC, t::DRIVEN_VIBRATION_TOPIC),
            };
            imu[i] = Some(bag.add_topic(&name(imu_topic)?, sensor_qos)?);
            vibration[i] = Some(bag.add_topic(&name(vibration_topic)?, sensor_qos)?);
        }
        let reliable = QosProfile::reliable(10);
        let features = bag.add_topic(&name(t::FEATURES_TOPIC)?, &reliable)?;
        let ground_truth = bag.add_topic(&name(t::GROUND_TRUTH_TOPIC)?, &reliable)?;
        let diagnostics = bag.add_topic(&name(t::DIAGNOSTICS_TOPIC)?, &reliable)?;
        let clock = match with_clock {
            true => Some(bag.add_topic(&name(t::CLOCK_TOPIC)?, &QosProfile::clock())?),
            false => None,
        };
        Ok(Self {
            bag,
            imu,
            vibration,
            features,
            ground_truth,
            diagnostics,
            clock,
        })
    }

    /// Writes one message at log time `time_ns` (messages of topics not in the bag are skipped).
    pub fn write(&mut self, message: &TopicMessage, time_ns: u64) -> Result<(), BagError> {
        match &message.payload {
            TopicPayload::Imu(s, m) => match self.imu[side_index(*s)] {
                Some(topic) => self.bag.write(topic, m, time_ns),
                None => Ok(()),
            },
            TopicPayload::Vibration(s, m) => match self.vibration[side_index(*s)] {
                Some(topic) => self.bag.write(topic, m, time_ns),
                None => Ok(()),
            },
            TopicPayload::Features(m) => self.bag.write(self.features, m, time_ns),
            TopicPayload::GroundTruth(m) => self.bag.write(self.ground_truth, m, time_ns),
            TopicPayload::Diagnostics(m) => self.bag.write(self.diagnostics, m, time_ns),
            TopicPayload::Clock(m) => match self.clock {
                Some(topic) => self.bag.write(topic, m, time_ns),
                None => Ok(()),
            },
        }
    }

    /// Closes the bag (summary, metadata.yaml).
    pub fn finish(self) -> Result<BagSummary, BagError> {
        self.bag.finish()
    }
}
