//! The node's ROS publishers: one per catalogue topic ([`TopicId`]) that the run has, each
//! offering the catalogue's QoS for the run's [`Delivery`].
//!
//! A message of a topic that no subscription has matched is not handed to DDS: every topic is
//! volatile, so a subscriber that comes later would not get it anyway, and RustDDS's cost per
//! write (a wake-up of its event loop thread) made the 5 kHz IMU topic most of the node's CPU
//! even with nobody listening (issue 10).

use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::{Message, MessageTypeName, Publisher};

use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::gearbox_sim::{GearFaultFeatures, GearSpectrum, GearboxState, VibrationBatch};
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::sensor_msgs::Imu;
use crate::recording;
use crate::ros::{RosNode, RosNodeError};
use crate::topics::{Delivery, TopicId, TopicMessage, TopicPayload};

/// The ros2-client type name of `pkg/msg/Type`.
pub fn message_type_name(type_name: &str) -> MessageTypeName {
    let mut parts = type_name.split('/');
    let package = parts.next().unwrap_or_default();
    let name = parts.nth(1).unwrap_or_default();
    MessageTypeName::new(package, name)
}

/// The ros2-client profile of a catalogue QoS: the policies it names, the others from
/// ros2-client's defaults (as `crate::ros::qos` builds its profiles).
pub fn ros_qos(profile: &recording::QosProfile) -> ros2_client::QosProfile {
    let reliability = match profile.reliability {
        recording::Reliability::BestEffort => Reliability::BestEffort,
        _ => Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        },
    };
    let durability = match profile.durability {
        recording::Durability::TransientLocal => Durability::TransientLocal,
        _ => Durability::Volatile,
    };
    let history = match profile.history {
        recording::History::KeepAll => History::KeepAll,
        _ => History::KeepLast {
            depth: profile.depth as usize,
        },
    };
    ros2_client::QosProfile::subscription_default()
        .reliability(reliability)
        .durability(durability)
        .history(history)
}

/// How long a paced reliable publisher's send window lasts at its topic's rate, s: what a
/// reliable subscriber that stopped reading makes the node hold (docs/node.md "Soak").
pub const RELIABLE_WINDOW_S: f64 = 10.0;

/// The smallest send window of a paced reliable publisher, samples (slow topics: about two
/// minutes of `/diagnostics` at 1 Hz, a few hundred kB). Each full window renews the writer,
/// which its healthy subscribers must discover anew: a 16-sample window renewed
/// `fault_features` every 13 s and once left a subscriber without a fresh sample for 15 s after
/// a SIGSTOP (CI, December 2026).
pub const MIN_RELIABLE_WINDOW: usize = 128;

/// RustDDS's window when none is set, samples (`DEFAULT_WRITER_MAX_SAMPLES`).
pub const MAX_RELIABLE_WINDOW: usize = 8192;

/// The send window of a paced reliable publisher whose topic has one message every
/// `period_s` (`None`: not known, e.g. features at a speed-dependent window rate):
/// [`RELIABLE_WINDOW_S`] of messages within [`MIN_RELIABLE_WINDOW`]..=[`MAX_RELIABLE_WINDOW`].
pub fn reliable_window(period_s: Option<f64>) -> usize {
    match period_s {
        Some(p) if p.is_finite() && p > 0.0 => ((RELIABLE_WINDOW_S / p).ceil() as usize)
            .clamp(MIN_RELIABLE_WINDOW, MAX_RELIABLE_WINDOW),
        _ => MIN_RELIABLE_WINDOW,
    }
}

/// The profile a publisher gets for `delivery`: paced runs never wait for a full reliable send
/// window (`WhenFull::Fail`), so a reliable subscriber that stops acknowledging cannot hold up
/// the publishing loop; the message is dropped and counted instead, and the window is
/// `window` samples. (ros2-client's default waits 100 ms per publication, and RustDDS retains
/// every unacknowledged sample of a reliable writer, whatever its keep-last depth, up to a
/// window of 8192 by default: a subscriber that stops reading then stalls every publication
/// on its topic, and its samples pile up for 8192 messages, over two hours of `/diagnostics`,
/// docs/node.md "Soak".) Unpaced runs await the back-pressure (`async_publish`), their pace
/// being the subscribers', with RustDDS's window.
pub fn never_waits_when_paced(
    qos: ros2_client::QosProfile,
    delivery: Delivery,
    window: usize,
) -> ros2_client::QosProfile {
    match (qos.reliability, delivery) {
        (Reliability::Reliable { .. }, Delivery::Paced) => qos
            .reliability(Reliability::Reliable {
                when_full: WhenFull::Fail,
            })
            .max_samples(Some(window)),
        _ => qos,
    }
}

/// A publisher could not take a message.
#[derive(Debug, thiserror::Error)]
#[error("publishing on {topic} failed")]
pub struct PublishError {
    /// The topic (relative name).
    pub topic: &'static str,
}

/// The publishers of every output topic the run has.
pub struct RosPublishers {
    imu: [Option<Publisher<Imu>>; 2],
    vibration: [Option<Publisher<VibrationBatch>>; 2],
    features: Option<Publisher<GearFaultFeatures>>,
    ground_truth: Option<Publisher<GearboxState>>,
    diagnostics: Option<Publisher<DiagnosticArray>>,
    clock: Option<Publisher<Clock>>,
    spectrum: Option<Publisher<GearSpectrum>>,
    delivery: Delivery,
    /// Period of `ground_truth` and of `/diagnostics`, s (their paced send windows).
    periods_s: MessagePeriods,
}

/// The periods of the topics whose rate the node sets, s (the paced send windows,
/// [`reliable_window`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MessagePeriods {
    /// `ground_truth`'s period, s.
    pub ground_truth_s: f64,
    /// `/diagnostics`' period, s.
    pub diagnostics_s: f64,
}

impl MessagePeriods {
    /// Of the topic settings.
    pub fn of(settings: &crate::topics::TopicSettings) -> Self {
        Self {
            ground_truth_s: settings.ground_truth_period_s,
            diagnostics_s: settings.diagnostics_period_s,
        }
    }

    fn period_s(&self, id: TopicId) -> Option<f64> {
        match id {
            TopicId::GroundTruth => Some(self.ground_truth_s),
            TopicId::Diagnostics => Some(self.diagnostics_s),
            _ => None,
        }
    }
}

impl RosPublishers {
    /// Creates a publisher for each catalogue topic present for `fitted` (`[driver, driven]`)
    /// and `with_clock`, with the QoS the catalogue gives for `delivery`. The topics other
    /// than the sensors' are created first (the order the node always had).
    pub fn create(
        node: &mut RosNode,
        fitted: [bool; 2],
        with_clock: bool,
        delivery: Delivery,
        periods_s: MessagePeriods,
    ) -> Result<Self, RosNodeError> {
        let mut publishers = Self {
            imu: [None, None],
            vibration: [None, None],
            features: None,
            ground_truth: None,
            diagnostics: None,
            clock: None,
            spectrum: None,
            delivery,
            periods_s,
        };
        let present: Vec<TopicId> = TopicId::present(fitted, with_clock).collect();
        let (sensor_topics, others): (Vec<TopicId>, Vec<TopicId>) =
            present.into_iter().partition(|t| t.side().is_some());
        for id in others.into_iter().chain(sensor_topics) {
            publishers.open(node, id)?;
        }
        Ok(publishers)
    }

    /// Whether a subscription has matched `topic` (false for a topic the run does not have).
    pub fn has_subscriber(&self, topic: TopicId, node: &RosNode) -> bool {
        fn matched<M: Message>(publisher: &Option<Publisher<M>>, node: &RosNode) -> bool {
            publisher
                .as_ref()
                .is_some_and(|p| node.subscription_count(p) > 0)
        }
        match topic {
            TopicId::DriverImu | TopicId::DrivenImu => {
                let side = topic.side().expect("a sensor topic").index();
                matched(&self.imu[side], node)
            }
            TopicId::DriverVibration | TopicId::DrivenVibration => {
                let side = topic.side().expect("a sensor topic").index();
                matched(&self.vibration[side], node)
            }
            TopicId::Features => matched(&self.features, node),
            TopicId::GroundTruth => matched(&self.ground_truth, node),
            TopicId::Diagnostics => matched(&self.diagnostics, node),
            TopicId::Clock => matched(&self.clock, node),
            TopicId::Spectrum => matched(&self.spectrum, node),
        }
    }

    /// Creates (or replaces) the publisher of `id`.
    /// Opens the publisher of `id`; returns the DDS writer it replaced, if any.
    fn open(
        &mut self,
        node: &mut RosNode,
        id: TopicId,
    ) -> Result<Option<ros2_client::dds::rustdds::GUID>, RosNodeError> {
        fn set<M: Message>(
            slot: &mut Option<Publisher<M>>,
            publisher: Publisher<M>,
        ) -> Option<ros2_client::dds::rustdds::GUID> {
            slot.replace(publisher).as_ref().map(Publisher::guid)
        }
        let qos = never_waits_when_paced(
            ros_qos(&id.offered_qos(self.delivery)),
            self.delivery,
            reliable_window(self.periods_s.period_s(id)),
        );
        let name = id.name();
        let type_name = message_type_name(id.type_name());
        Ok(match id {
            TopicId::DriverImu | TopicId::DrivenImu => {
                let side = id.side().expect("a sensor topic").index();
                set(&mut self.imu[side], node.publisher(name, type_name, &qos)?)
            }
            TopicId::DriverVibration | TopicId::DrivenVibration => {
                let side = id.side().expect("a sensor topic").index();
                set(
                    &mut self.vibration[side],
                    node.publisher(name, type_name, &qos)?,
                )
            }
            TopicId::Features => set(&mut self.features, node.publisher(name, type_name, &qos)?),
            TopicId::GroundTruth => set(
                &mut self.ground_truth,
                node.publisher(name, type_name, &qos)?,
            ),
            TopicId::Diagnostics => set(
                &mut self.diagnostics,
                node.publisher(name, type_name, &qos)?,
            ),
            TopicId::Clock => set(&mut self.clock, node.publisher(name, type_name, &qos)?),
            TopicId::Spectrum => set(&mut self.spectrum, node.publisher(name, type_name, &qos)?),
        })
    }

    /// Whether a failed publication on `id` means a full reliable send window: a paced run's
    /// reliable publisher (which fails at once instead of waiting, [`never_waits_when_paced`]).
    pub fn fails_when_window_full(&self, id: TopicId) -> bool {
        self.delivery == Delivery::Paced
            && id.offered_qos(self.delivery).reliability != recording::Reliability::BestEffort
    }

    /// Replaces the publisher of `id` by a new DDS writer on the same topic. RustDDS keeps
    /// every sample a matched reliable reader has not acknowledged (up to the window,
    /// [`reliable_window`]), whatever the keep-last depth, and refuses new ones when that
    /// window is full: one subscriber that stopped reading would silence the topic for every
    /// other subscriber. A new writer starts with an empty window (the stalled reader matches
    /// it too, and fills it again after another window); the old one, with the samples it
    /// held, is dropped, and the node forgets it (its GID in `ros_discovery_info`).
    pub fn renew(&mut self, node: &mut RosNode, id: TopicId) -> Result<(), RosNodeError> {
        if let Some(old) = self.open(node, id)? {
            node.forget_publisher(old);
        }
        Ok(())
    }

    /// Publishes one message, by value (the caller skips topics no subscription matched,
    /// [`RosPublishers::has_subscriber`]). Unpaced runs await reliable back-pressure; paced
    /// ones never wait (a message that cannot go out is an error, counted by the caller as
    /// dropped).
    pub async fn publish(&mut self, message: TopicMessage) -> Result<(), PublishError> {
        let topic = message.topic();
        let wait = self.delivery == Delivery::Unpaced;
        let ok = match message.payload {
            TopicPayload::Imu(s, m) => send(&self.imu[s.index()], m, wait).await,
            TopicPayload::Vibration(s, m) => send(&self.vibration[s.index()], m, wait).await,
            TopicPayload::Features(m) => send(&self.features, m, wait).await,
            TopicPayload::GroundTruth(m) => send(&self.ground_truth, m, wait).await,
            TopicPayload::Diagnostics(m) => send(&self.diagnostics, m, wait).await,
            TopicPayload::Clock(m) => send(&self.clock, m, wait).await,
            TopicPayload::Spectrum(m) => send(&self.spectrum, m, wait).await,
        };
        if ok {
            Ok(())
        } else {
            Err(PublishError { topic })
        }
    }
}

/// Sends on `publisher` if the run has it (a message of an absent topic counts as sent, as a
/// topic nobody created has nobody to miss it).
async fn send<M: Message>(publisher: &Option<Publisher<M>>, message: M, wait: bool) -> bool {
    match publisher {
        None => true,
        Some(p) if wait => p.async_publish(message).await.is_ok(),
        Some(p) => p.publish(message).is_ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::QosProfile;
    use crate::ros::qos;

    /// The catalogue's profiles are, policy for policy, the ones the node always offered.
    #[test]
    fn catalogue_qos_maps_to_the_ros_profiles() {
        let paced = |id: TopicId| ros_qos(&id.offered_qos(Delivery::Paced));
        assert_eq!(paced(TopicId::DriverImu), qos::SENSOR_DATA);
        assert_eq!(paced(TopicId::DrivenVibration), qos::SENSOR_DATA);
        assert_eq!(paced(TopicId::Features), qos::RELIABLE_DEFAULT);
        assert_eq!(paced(TopicId::GroundTruth), qos::RELIABLE_DEFAULT);
        assert_eq!(paced(TopicId::Diagnostics), qos::DIAGNOSTICS);
        assert_eq!(paced(TopicId::Clock), qos::CLOCK);
    }

    /// Issue 11: unpaced runs publish reliable keep-all; the bag's metadata must say so
    /// (it said keep-last 10). Publisher and bag now both take the catalogue's profile.
    #[test]
    fn unpaced_publishers_offer_what_the_bag_records() {
        let offered = TopicId::DriverVibration.offered_qos(Delivery::Unpaced);
        assert_eq!(
            ros_qos(&offered),
            qos::RELIABLE_DEFAULT.history(History::KeepAll)
        );
        assert_eq!(offered, QosProfile::reliable_keep_all());
        let yaml = recording::qos::qos_profiles_yaml(&[offered], true);
        assert!(yaml.starts_with("- history: keep_all\n"), "{yaml}");
        assert!(yaml.contains("reliability: reliable\n"), "{yaml}");
    }

    /// A paced run's reliable publishers fail at once on a full send window instead of
    /// waiting (a stalled subscriber must not stall the loop); best effort and unpaced
    /// publishers keep their profile.
    #[test]
    fn paced_reliable_publishers_never_wait() {
        let paced = |id: TopicId| {
            never_waits_when_paced(
                ros_qos(&id.offered_qos(Delivery::Paced)),
                Delivery::Paced,
                100,
            )
        };
        for id in [
            TopicId::GroundTruth,
            TopicId::Diagnostics,
            TopicId::Features,
        ] {
            assert_eq!(
                paced(id).reliability,
                Reliability::Reliable {
                    when_full: WhenFull::Fail
                },
                "{id:?}"
            );
            assert_eq!(paced(id).history, qos::RELIABLE_DEFAULT.history);
            assert_eq!(paced(id).max_samples, Some(100), "{id:?}");
        }
        assert_eq!(paced(TopicId::DriverImu), qos::SENSOR_DATA);
        let unpaced = ros_qos(&TopicId::GroundTruth.offered_qos(Delivery::Unpaced));
        assert_eq!(
            never_waits_when_paced(unpaced.clone(), Delivery::Unpaced, 100),
            unpaced
        );
    }

    /// A stalled reliable reader holds at most the window: 10 s of messages at the topic's
    /// rate, at least 128, at most RustDDS's default 8192; the window reaches RustDDS's writer
    /// as ResourceLimits `max_samples` (vendor/README.md, ros2-client patch).
    #[test]
    fn paced_send_windows_last_ten_seconds_of_messages() {
        assert_eq!(reliable_window(Some(0.01)), 1000); // ground_truth at its default
        assert_eq!(reliable_window(Some(1.0)), MIN_RELIABLE_WINDOW); // /diagnostics
        assert_eq!(reliable_window(Some(0.05)), 200);
        assert_eq!(reliable_window(Some(1e-4)), MAX_RELIABLE_WINDOW);
        assert_eq!(reliable_window(None), MIN_RELIABLE_WINDOW);
        assert_eq!(reliable_window(Some(f64::NAN)), MIN_RELIABLE_WINDOW);
        let periods = MessagePeriods::of(&crate::topics::TopicSettings::default());
        assert_eq!(periods.period_s(TopicId::GroundTruth), Some(0.01));
        assert_eq!(periods.period_s(TopicId::Features), None);
        let dds: ros2_client::ros2::QosPolicies =
            (&never_waits_when_paced(qos::RELIABLE_DEFAULT, Delivery::Paced, 1000)).into();
        assert_eq!(dds.resource_limits().map(|rl| rl.max_samples), Some(1000));
    }

    #[test]
    fn type_names_split_into_package_and_name() {
        let name = message_type_name(TopicId::Diagnostics.type_name());
        let expected = MessageTypeName::new("diagnostic_msgs", "DiagnosticArray");
        assert_eq!(format!("{name:?}"), format!("{expected:?}"));
    }
}
