//! A rosbag2 holding every topic the node publishes ([`crate::topics`]): the one recorder
//! behind the node's `--record`, `simulate --bag` and dataset bags. Its topics, their types
//! and offered QoS come from the topic catalogue ([`TopicId`]), so a bag records what the
//! publisher offers.

use std::path::Path;

use super::{BagConfig, BagError, BagSummary, BagWriter, RawTopicId};
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::gearbox_sim::{GearFaultFeatures, GearSpectrum, GearboxState, VibrationBatch};
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::sensor_msgs::Imu;
use crate::topics::{Delivery, TopicId, TopicMessage, TopicPayload};
use gearbox_sim_core::sim::sink::Sink;

/// Which topics a [`TopicBag`] holds and how they are named.
#[derive(Debug, Clone, Copy)]
pub struct TopicBagLayout {
    /// Fitted sensors, `[driver, driven]`: a sensor's topics only when it is fitted.
    pub fitted: [bool; 2],
    /// Record `/clock`.
    pub with_clock: bool,
    /// How the publisher delivers (decides the sensor topics' offered QoS).
    pub delivery: Delivery,
    /// Header stamp of simulated `t = 0`, ns: a message's log time is `epoch_ns + due_ns`
    /// (clamped at 0).
    pub epoch_ns: i64,
}

/// The bag and the id of each catalogue topic in it.
pub struct TopicBag {
    bag: BagWriter,
    topics: [Option<RawTopicId>; TopicId::ALL.len()],
    epoch_ns: i64,
}

impl TopicBag {
    /// Creates the bag in `dir` with the topics of `layout`. `resolve` gives the full name of a
    /// relative topic (absolute ones are kept).
    pub fn create<E: From<BagError>>(
        dir: &Path,
        config: BagConfig,
        layout: &TopicBagLayout,
        resolve: impl Fn(&str) -> Result<String, E>,
    ) -> Result<Self, E> {
        let mut bag = BagWriter::create(dir, config)?;
        let mut topics = [None; TopicId::ALL.len()];
        for id in TopicId::present(layout.fitted, layout.with_clock) {
            let name = match id.name() {
                absolute if absolute.starts_with('/') => absolute.to_string(),
                relative => resolve(relative)?,
            };
            let qos = id.offered_qos(layout.delivery);
            let raw = match id {
                TopicId::DriverImu | TopicId::DrivenImu => bag.add_topic::<Imu>(&name, &qos)?.raw(),
                TopicId::DriverVibration | TopicId::DrivenVibration => {
                    bag.add_topic::<VibrationBatch>(&name, &qos)?.raw()
                }
                TopicId::Features => bag.add_topic::<GearFaultFeatures>(&name, &qos)?.raw(),
                TopicId::GroundTruth => bag.add_topic::<GearboxState>(&name, &qos)?.raw(),
                TopicId::Diagnostics => bag.add_topic::<DiagnosticArray>(&name, &qos)?.raw(),
                TopicId::Clock => bag.add_topic::<Clock>(&name, &qos)?.raw(),
                TopicId::Spectrum => bag.add_topic::<GearSpectrum>(&name, &qos)?.raw(),
            };
            topics[id.index()] = Some(raw);
        }
        Ok(Self {
            bag,
            topics,
            epoch_ns: layout.epoch_ns,
        })
    }

    /// Sets the stamp of simulated `t = 0` (for a publisher whose epoch is fixed after the bag
    /// is created); call it before the first message.
    pub fn set_epoch_ns(&mut self, epoch_ns: i64) {
        self.epoch_ns = epoch_ns;
    }

    /// The stamp of simulated `t = 0`, ns.
    pub fn epoch_ns(&self) -> i64 {
        self.epoch_ns
    }

    /// The writer, for topics outside the catalogue (the test bench's watched outputs).
    pub fn writer_mut(&mut self) -> &mut BagWriter {
        &mut self.bag
    }

    /// Writes one message at log time `epoch_ns + due_ns` (messages of topics not in the bag
    /// are skipped).
    pub fn write(&mut self, message: &TopicMessage) -> Result<(), BagError> {
        let Some(topic) = self.topics[message.id().index()] else {
            return Ok(());
        };
        let time_ns = (self.epoch_ns + message.due_ns).max(0) as u64;
        let bag = &mut self.bag;
        // The topic was added with the type of its catalogue entry, which the payload matches.
        match &message.payload {
            TopicPayload::Imu(_, m) => bag.write_message(topic, m, time_ns),
            TopicPayload::Vibration(_, m) => bag.write_message(topic, m, time_ns),
            TopicPayload::Features(m) => bag.write_message(topic, m, time_ns),
            TopicPayload::GroundTruth(m) => bag.write_message(topic, m, time_ns),
            TopicPayload::Diagnostics(m) => bag.write_message(topic, m, time_ns),
            TopicPayload::Clock(m) => bag.write_message(topic, m, time_ns),
            TopicPayload::Spectrum(m) => bag.write_message(topic, m, time_ns),
        }
    }

    /// Closes the bag (summary, metadata.yaml).
    pub fn finish(self) -> Result<BagSummary, BagError> {
        self.bag.finish()
    }
}

impl Sink<TopicMessage> for TopicBag {
    type Summary = BagSummary;
    type Error = BagError;

    async fn send(&mut self, message: &TopicMessage) -> Result<(), BagError> {
        self.write(message)
    }

    fn finish(self) -> Result<BagSummary, BagError> {
        TopicBag::finish(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::{BagMetadata, MetadataVersion};

    fn metadata(delivery: Delivery) -> BagMetadata {
        let dir = std::env::temp_dir().join(format!(
            "gearbox_sim-topic-bag-{}-{delivery:?}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        let layout = TopicBagLayout {
            fitted: [true, false],
            with_clock: true,
            delivery,
            epoch_ns: 0,
        };
        let config = BagConfig {
            metadata_version: MetadataVersion::V8,
            ..BagConfig::default()
        };
        let bag = TopicBag::create(&dir, config, &layout, |r| {
            Ok::<_, BagError>(format!("/gearbox/{r}"))
        })
        .unwrap();
        let metadata = bag.bag.metadata();
        let _ = TopicBag::finish(bag);
        let _ = std::fs::remove_dir_all(&dir);
        metadata
    }

    /// Issue 11: an unpaced node offers reliable keep-all on its sensor topics, and its bag
    /// recorded keep-last 10; the bag now records the catalogue's offered QoS.
    #[test]
    fn bag_records_the_offered_qos_of_each_delivery() {
        for delivery in [Delivery::Paced, Delivery::Unpaced] {
            let metadata = metadata(delivery);
            let names: Vec<&str> = metadata.topics.iter().map(|t| t.name.as_str()).collect();
            assert_eq!(
                names,
                [
                    "/gearbox/imu/data_raw",
                    "/gearbox/vibration",
                    "/gearbox/fault_features",
                    "/gearbox/ground_truth",
                    "/diagnostics",
                    "/clock",
                    "/gearbox/spectrum"
                ]
            );
            for (topic, id) in metadata
                .topics
                .iter()
                .zip(TopicId::present([true, false], true))
            {
                assert_eq!(topic.type_name, id.type_name());
                assert_eq!(
                    topic.offered_qos,
                    [id.offered_qos(delivery)],
                    "{}",
                    topic.name
                );
            }
        }
        let unpaced = metadata(Delivery::Unpaced);
        let yaml = crate::recording::qos::qos_profiles_yaml(&unpaced.topics[0].offered_qos, false);
        assert!(
            yaml.starts_with("- history: 2\n  depth: 0\n  reliability: 1\n"),
            "{yaml}"
        );
    }
}
