//! The node's I/O loop: the engine simulated ahead in batch-sized chunks, each message
//! published at its wall-clock deadline, inputs and parameter changes applied at the next
//! chunk boundary, rejections counted and logged, the optional bag written alongside.
//!
//! [`run`] goes in steps: the node and its parameter validator, the publishers and the bag
//! from the topic catalogue ([`super::publishers`], [`crate::recording::TopicBag`]), the input
//! subscriptions, the simulation thread, the publishing loop ([`Publishing`]), shutdown and
//! the summary.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use futures::{FutureExt, StreamExt};
use ros2_client::ParameterValue;

use super::inputs::{InputTopic, LogRateLimit, screen_input};
use super::pacing::{LatenessStats, Pacer};
use super::params::{NODE_NAME, NodeParamError, NodeSetup, RuntimeChange, check_runtime_change};
use super::publishers::{RosPublishers, message_type_name};
use crate::msgs::RosType;
use crate::msgs::std_msgs::Float64;
use crate::recording::{BagError, RawTopicId, TopicBag, TopicBagLayout};
use crate::ros::ParameterChange;
use crate::ros::node::USE_SIM_TIME;
use crate::ros::{
    NodeConfig, RosArgs, RosLogger, RosNode, RosNodeError, ShutdownError, ShutdownSignal, qos,
};
use crate::scenario::watch::{WatchedMessage, WatchedSubscription, bag_topic, write_to_bag};
use crate::topics::{
    Delivery, SimulatorStatus, TopicBuilder, TopicDemand, TopicError, TopicId, TopicMessage,
    sample_time_ns,
};
use gearbox_sim_core::physics::GearSide;
use gearbox_sim_core::sim::{Block, Gearbox, ModelOutputs, SimError};

/// Errors that stop the node.
#[derive(Debug, thiserror::Error)]
pub enum NodeRunError {
    /// A parameter value is wrong at start-up (names the key and the file).
    #[error(transparent)]
    Params(#[from] NodeParamError),
    /// The topic settings do not fit the sensors.
    #[error(transparent)]
    Topics(#[from] TopicError),
    /// The engine rejected the configuration or failed.
    #[error("simulation: {0}")]
    Sim(#[from] SimError),
    /// The ROS node or an endpoint could not be created.
    #[error(transparent)]
    Ros(#[from] RosNodeError),
    /// The signal handlers could not be installed.
    #[error(transparent)]
    Shutdown(#[from] ShutdownError),
    /// The bag could not be written.
    #[error("recording: {0}")]
    Bag(#[from] BagError),
    /// The live viewer server could not start.
    #[error(transparent)]
    Live(#[from] crate::live::LiveError),
    /// The simulation thread could not start or failed.
    #[error("simulation thread: {0}")]
    Thread(String),
    /// The test bench's scenario does not fit the configuration (names the key).
    #[error(transparent)]
    Scenario(#[from] gearbox_sim_core::scenario::bench::ScenarioFileError),
    /// A watched topic of the test bench cannot be recorded.
    #[error(transparent)]
    Watch(#[from] crate::scenario::watch::WatchError),
}

impl NodeRunError {
    /// Whether the user's configuration is at fault (exit code 2).
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            NodeRunError::Params(_)
                | NodeRunError::Topics(_)
                | NodeRunError::Ros(RosNodeError::Args(_) | RosNodeError::Security(_))
                | NodeRunError::Scenario(_)
                | NodeRunError::Watch(_)
        ) || matches!(
            self,
            NodeRunError::Sim(SimError::Physics(_) | SimError::Sensor { .. })
        )
    }
}

/// Options that are not parameters.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// `--record DIR` (overrides the `record` parameter).
    pub record: Option<PathBuf>,
    /// Stop after this much simulated time, s (default: run until SIGINT/SIGTERM).
    pub duration_s: Option<f64>,
    /// `--foxglove [ADDR:]PORT` (overrides the `foxglove` parameter) (default: None).
    pub foxglove: Option<crate::live::FoxgloveConfig>,
    /// `--bag-compression` (overrides `bag.compression`) (default: None).
    pub bag_compression: Option<crate::recording::ChunkCompression>,
    /// `--bag-max-duration-s` / `--bag-max-size-mib` (override `bag.*`) (default: None).
    pub bag_split: Option<crate::recording::SplitConfig>,
    /// `--no-dds`: no ROS node, no DDS socket; the topics go to the Foxglove server and the
    /// bag only ([`crate::live::run_without_dds`]) (default: false).
    pub no_dds: bool,
    /// A test-bench run: the scenario's timeline replaces the parameters' schedule, and the
    /// watched outputs are subscribed to and recorded into the bag ([`crate::scenario`])
    /// (default: None).
    pub bench: Option<crate::scenario::BenchRun>,
}

/// What a run did, printed when the node stops.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall-clock time from the start instant, s.
    pub wall_s: f64,
    /// Messages published.
    pub published: u64,
    /// Messages not written because no subscription had matched their topic.
    pub unsubscribed: u64,
    /// Publication lateness against the deadlines.
    pub lateness: LatenessStats,
    /// The final status.
    pub status: SimulatorStatus,
    /// Wall time spent simulating and building messages, s.
    pub compute_s: f64,
    /// Longest time one chunk took to simulate, s.
    pub max_chunk_compute_s: f64,
    /// Header stamp of simulated t = 0, ns (0 with sim time).
    pub epoch_ns: i64,
    /// The node's name (after remapping).
    pub node_name: String,
}

impl std::fmt::Display for RunSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let us = |d: Option<Duration>| d.map_or(f64::NAN, |d| d.as_secs_f64() * 1e6);
        write!(
            f,
            "simulated {:.3} s in {:.3} s wall (factor {:.3}); {} messages published ({} more had no subscriber), {} late, {} dropped; \
             lateness median {:.0} us, p99 {:.0} us, max {:.0} us; simulation compute {:.1} % of wall time, longest chunk {:.2} ms; {} inputs rejected",
            self.simulated_s,
            self.wall_s,
            if self.wall_s > 0.0 {
                self.simulated_s / self.wall_s
            } else {
                f64::NAN
            },
            self.published,
            self.unsubscribed,
            self.status.late_messages,
            self.status.dropped_messages,
            us(self.lateness.quantile(0.5)),
            us(self.lateness.quantile(0.99)),
            self.lateness.max().as_secs_f64() * 1e6,
            100.0 * self.compute_s / self.wall_s.max(1e-9),
            self.max_chunk_compute_s * 1e3,
            self.status.rejected_inputs,
        )
    }
}

/// Rejections reported by the parameter validator (which runs inside ros2-client).
struct Rejection {
    name: String,
    value: String,
    reason: String,
}

/// Counts and logs rejected inputs, rate-limited.
struct RejectionBook {
    status_count: u64,
    last: String,
    limit: LogRateLimit,
}

impl RejectionBook {
    fn reject(&mut self, logger: &RosLogger, now_s: f64, what: &str) {
        self.status_count += 1;
        self.last = what.to_string();
        if let Some(suppressed) = self.limit.admit(now_s) {
            if suppressed > 0 {
                logger.warn(&format!(
                    "rejected: {what} ({suppressed} more rejections not logged)"
                ));
            } else {
                logger.warn(&format!("rejected: {what}"));
            }
        }
    }
}

fn ros_args_without_params(args: &RosArgs) -> RosArgs {
    // The start-up values were resolved (and typed per declaration) by NodeSetup; RosNode
    // would re-apply `-p` with a strict type check that refuses an integer for a double.
    RosArgs {
        params: Vec::new(),
        ..args.clone()
    }
}

/// The ROS node and what its parameter validator shares with the loop.
struct StartedNode {
    node: RosNode,
    logger: RosLogger,
    /// The parameters as last accepted by the validator.
    accepted: Arc<Mutex<NodeSetup>>,
    rejections: smol::channel::Receiver<Rejection>,
}

/// Step 1: the node, with a validator that judges run-time parameter changes.
fn start_node(args: &RosArgs, setup: &NodeSetup) -> Result<StartedNode, NodeRunError> {
    // Shared with the validator, which runs inside ros2-client's parameter services.
    let accepted = Arc::new(Mutex::new(setup.clone()));
    let started = Arc::new(AtomicBool::new(false));
    let (rejections_tx, rejections_rx) = smol::channel::bounded::<Rejection>(1024);
    let validator = {
        let accepted = Arc::clone(&accepted);
        let started = Arc::clone(&started);
        move |name: &str, value: &ParameterValue| {
            if !started.load(Ordering::SeqCst) {
                // Start-up values were validated by NodeSetup::from_ros_args.
                return Ok(());
            }
            let mut setup = accepted.lock().unwrap_or_else(|e| e.into_inner());
            check_runtime_change(&mut setup, name, value)
                .map(|_| ())
                .inspect_err(|reason| {
                    // Full: the flood is counted by the loop's own rejections anyway.
                    let _ = rejections_tx.try_send(Rejection {
                        name: name.to_string(),
                        value: format!("{value:?}"),
                        reason: reason.clone(),
                    });
                })
        }
    };
    let node_config = NodeConfig {
        node_name: NODE_NAME.to_string(),
        parameter_overrides: vec![(
            USE_SIM_TIME.to_string(),
            ParameterValue::Boolean(setup.gearbox.node.use_sim_time),
        )],
        ..NodeConfig::default()
    };
    let node = RosNode::new(
        &node_config,
        &ros_args_without_params(args),
        setup.parameter_specs(),
        Box::new(validator),
    )?;
    started.store(true, Ordering::SeqCst);
    let logger = node.logger().clone();
    Ok(StartedNode {
        node,
        logger,
        accepted,
        rejections: rejections_rx,
    })
}

/// Step 2b: the bag of `--record`, if asked for, with the catalogue's topics and the QoS the
/// publishers offer.
fn open_recorder(
    setup: &NodeSetup,
    options: &RunOptions,
    node: &RosNode,
    logger: &RosLogger,
    layout: &TopicBagLayout,
) -> Result<Option<TopicBag>, NodeRunError> {
    let Some(dir) = setup.record_dir(options.record.as_ref()) else {
        return Ok(None);
    };
    let config = crate::live::record_bag_config(&setup.node, options)?;
    let bag = TopicBag::create(&dir, config, layout, |relative| {
        node.resolve_topic(relative).map_err(NodeRunError::from)
    })?;
    logger.info(&format!("recording every topic into {}", dir.display()));
    Ok(Some(bag))
}

/// Step 3: the input topics, in [`InputTopic::ALL`] order.
fn subscribe_inputs(
    node: &mut RosNode,
) -> Result<Vec<ros2_client::Subscription<Float64>>, NodeRunError> {
    let float64 = message_type_name(<Float64 as RosType>::TYPE_NAME);
    InputTopic::ALL
        .iter()
        .map(|topic| {
            node.subscription::<Float64>(topic.topic(), float64.clone(), &qos::RELIABLE_DEFAULT)
                .map_err(NodeRunError::from)
        })
        .collect()
}

/// Step 3b: the watched outputs of a bench run, each with its topic in the bag.
fn subscribe_watched(
    node: &mut RosNode,
    options: &RunOptions,
    mut recorder: Option<&mut TopicBag>,
) -> Result<Vec<(WatchedSubscription, Option<RawTopicId>)>, NodeRunError> {
    let Some(bench) = &options.bench else {
        return Ok(Vec::new());
    };
    bench
        .watch
        .iter()
        .map(|watch| {
            let topic = match recorder.as_deref_mut() {
                Some(bag) => Some(bag_topic(bag.writer_mut(), watch)?),
                None => None,
            };
            Ok((WatchedSubscription::create(node, watch)?, topic))
        })
        .collect()
}

/// Runs the node until SIGINT/SIGTERM (or `options.duration_s` of simulated time).
pub fn run(args: &RosArgs, options: &RunOptions) -> Result<RunSummary, NodeRunError> {
    if options.no_dds {
        return crate::live::run_without_dds(args, options);
    }
    let setup = NodeSetup::from_ros_args(args)?;
    let shutdown = ShutdownSignal::install()?;
    let StartedNode {
        mut node,
        logger,
        accepted,
        rejections,
    } = start_node(args, &setup)?;

    let realtime_factor = setup.node.realtime_factor;
    let pacer = Pacer::new(realtime_factor).expect("validated realtime_factor");
    let sim_time = realtime_factor != 1.0 || setup.gearbox.node.use_sim_time;
    let schedule = match &options.bench {
        Some(bench) => bench.timeline.schedule(
            &setup.gearbox,
            &gearbox_sim_core::config::ValueSource::Configuration,
        )?,
        None => setup.node.schedule(&setup.gearbox)?,
    };
    let engine = Gearbox::with_outputs(&setup.gearbox, schedule, ModelOutputs::GroundTruth)?;
    let noise = options
        .bench
        .as_ref()
        .and_then(|bench| NoiseSchedule::new(&bench.timeline, &setup.gearbox, &engine));
    let mut settings = setup.node.topics.clone();
    settings.node_name = node.name().to_string();
    settings.publish_clock = sim_time;

    // Step 2: publishers and bag from the topic catalogue, with one offered QoS each.
    let delivery = if pacer.is_unpaced() {
        Delivery::Unpaced
    } else {
        Delivery::Paced
    };
    let fitted = [GearSide::Driver, GearSide::Driven].map(|side| engine.sensor(side).is_some());
    let mut publishers = RosPublishers::create(
        &mut node,
        fitted,
        sim_time,
        delivery,
        super::publishers::MessagePeriods::of(&settings),
    )?;
    let layout = TopicBagLayout {
        fitted,
        with_clock: sim_time,
        delivery,
        // Set below, once t = 0 is fixed.
        epoch_ns: 0,
    };
    let mut recorder = open_recorder(&setup, options, &node, &logger, &layout)?;
    let inputs = subscribe_inputs(&mut node)?;
    let watched = subscribe_watched(&mut node, options, recorder.as_mut())?;
    let changes = node.parameter_changes();
    let spinner = node.spinner()?;

    // Simulated t = 0 is a little in the future, so the first chunks exist by then.
    let start = Instant::now() + START_LEAD;
    let epoch_ns = if sim_time {
        0
    } else {
        (SystemTime::now() + START_LEAD)
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as i64)
    };
    if let Some(bag) = &mut recorder {
        bag.set_epoch_ns(epoch_ns);
    }
    let mut live =
        crate::live::open_foxglove(&setup.node, options, fitted, sim_time, epoch_ns, |r| {
            node.resolve_topic(r).unwrap_or_else(|_| r.to_string())
        })?;
    if let Some(server) = &live {
        logger.info(&format!(
            "serving every topic over the Foxglove WebSocket protocol on port {}",
            server.port()
        ));
    }
    let mut builder = TopicBuilder::new(&setup.gearbox, &settings, &engine, epoch_ns)?;
    let demand = TopicDemand::default();
    builder.set_demand(demand.clone());
    let model_rate_hz = engine.model_rate_hz();
    let batch_samples = ((settings.vibration_batch_s * model_rate_hz).round() as usize).max(1);
    let batch_ns = sample_time_ns(batch_samples as u64, model_rate_hz);
    // The engine runs in quarter batches, so that an input takes effect within one batch of
    // its arrival while the lookahead still covers the slowest chunk.
    let chunk_samples = batch_samples.div_ceil(CHUNKS_PER_BATCH).max(1);
    let chunk_ns = sample_time_ns(chunk_samples as u64, model_rate_hz);
    let duration_ns = options.duration_s.map(|d| (d * 1e9).round() as i64);

    logger.info(&format!(
        "{} started in domain {}: {} Hz IMU, {} s batches, realtime factor {}{}",
        node.fully_qualified_name(),
        node.domain_id(),
        settings.imu_rate_hz,
        settings.vibration_batch_s,
        realtime_factor,
        if sim_time { ", sim time on /clock" } else { "" }
    ));

    let executor = smol::LocalExecutor::new();
    let spin_logger = logger.clone();
    executor
        .spawn(async move {
            if let Err(e) = spinner.spin().await {
                spin_logger.error(&format!("spinner stopped: {e:?}"));
            }
        })
        .detach();

    let status = Arc::new(Mutex::new(SimulatorStatus {
        realtime_factor_target: realtime_factor,
        ..SimulatorStatus::default()
    }));

    // Freed heap back to the system while the node runs (floods would otherwise leave RSS
    // at their high-water mark, docs/node.md "Soak"), and the heap in use into the status.
    // Stops when dropped at the end of `run`.
    let trimmer_status = Arc::clone(&status);
    let _heap_trimmer = super::heap::HeapTrimmer::start(super::heap::TRIM_PERIOD, move |bytes| {
        trimmer_status
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .heap_in_use_bytes = bytes;
    })
    .map_err(|e| NodeRunError::Thread(e.to_string()))?;

    // Step 4: the simulation on its own thread.
    let (chunks_tx, chunks_rx) = smol::channel::bounded::<Chunk>(CHUNK_QUEUE);
    let (changes_tx, changes_rx) = smol::channel::unbounded::<RuntimeChange>();
    let (refusals_tx, refusals_rx) = smol::channel::unbounded::<String>();
    let stop_flag = Arc::new(AtomicBool::new(false));
    let simulation = Simulation {
        engine,
        builder,
        pacer,
        start,
        chunk_samples,
        chunk_ns,
        duration_ns,
        status: Arc::clone(&status),
        changes: changes_rx,
        refusals: refusals_tx,
        chunks: chunks_tx,
        stop: Arc::clone(&stop_flag),
        noise,
    };
    let sim_thread = std::thread::Builder::new()
        .name("gearbox-sim".into())
        .spawn(move || simulation.run())
        .map_err(|e| NodeRunError::Thread(e.to_string()))?;

    // Step 5: the publishing loop until shutdown or the end of the simulation.
    let node_name = node.name().to_string();
    let mut publishing = Publishing {
        node: &mut node,
        logger: &logger,
        pacer,
        publish_period: Duration::from_secs_f64(setup.node.publish_period_s),
        start,
        batch_ns,
        status: &status,
        accepted: &accepted,
        rejections: &rejections,
        refusals: &refusals_rx,
        changes: &changes,
        engine_changes: &changes_tx,
        chunks: &chunks_rx,
        publishers: &mut publishers,
        demand,
        recorder: recorder.as_mut(),
        live: live.as_mut(),
        book: RejectionBook {
            status_count: 0,
            last: String::new(),
            limit: LogRateLimit::new(10, 1.0),
        },
        renewal_log: LogRateLimit::new(1, 60.0),
        lateness: LatenessStats::default(),
        published: 0,
        unsubscribed: 0,
        window: (start, 0),
        last_due_ns: 0,
        bench_node: node_name.clone(),
        epoch_ns,
    };
    let result = smol::block_on(executor.run(publishing.run(&shutdown, inputs, watched)));
    let (lateness, published, unsubscribed, last_due_ns) = {
        let p = publishing;
        (p.lateness, p.published, p.unsubscribed, p.last_due_ns)
    };

    // Step 6: shutdown and the summary.
    stop_flag.store(true, Ordering::SeqCst);
    chunks_rx.close();
    let outcome = sim_thread
        .join()
        .map_err(|_| NodeRunError::Thread("the simulation thread panicked".into()))?;
    let wall_s = start.elapsed().as_secs_f64();
    let final_status = status.lock().unwrap_or_else(|e| e.into_inner()).clone();
    let summary = RunSummary {
        simulated_s: last_due_ns as f64 * 1e-9,
        wall_s,
        published,
        unsubscribed,
        lateness,
        status: final_status,
        compute_s: outcome.compute.as_secs_f64(),
        max_chunk_compute_s: outcome.max_chunk.as_secs_f64(),
        epoch_ns,
        node_name,
    };
    if let Some(server) = live {
        let fx = server.close();
        logger.info(&format!(
            "Foxglove server stopped: {} messages forwarded, {} dropped",
            fx.forwarded, fx.dropped
        ));
    }
    if let Some(rec) = recorder {
        let bag = rec.finish()?;
        logger.info(&format!(
            "bag finished: {} messages in {}",
            bag.message_count,
            bag.dir.display()
        ));
    }
    match shutdown.received_signal() {
        Some(signal) => logger.info(&format!("stopping on signal {signal}: {summary}")),
        None => logger.info(&format!("stopping: {summary}")),
    }
    result?;
    outcome.result?;
    drop(executor);
    drop(node);
    Ok(summary)
}

/// The publishing side of the loop: inputs and parameter changes taken in, every due message
/// recorded and published, the status kept.
struct Publishing<'a> {
    node: &'a mut RosNode,
    logger: &'a RosLogger,
    pacer: Pacer,
    publish_period: Duration,
    start: Instant,
    batch_ns: i64,
    status: &'a Mutex<SimulatorStatus>,
    accepted: &'a Mutex<NodeSetup>,
    rejections: &'a smol::channel::Receiver<Rejection>,
    refusals: &'a smol::channel::Receiver<String>,
    changes: &'a smol::channel::Receiver<ParameterChange>,
    engine_changes: &'a smol::channel::Sender<RuntimeChange>,
    chunks: &'a smol::channel::Receiver<Chunk>,
    publishers: &'a mut RosPublishers,
    /// What the simulation thread builds messages for, kept up to date here.
    demand: TopicDemand,
    recorder: Option<&'a mut TopicBag>,
    live: Option<&'a mut crate::live::FoxgloveSink>,
    book: RejectionBook,
    /// At most one log line a minute about renewed publishers.
    renewal_log: LogRateLimit,
    lateness: LatenessStats,
    published: u64,
    unsubscribed: u64,
    /// Start of the current window of the achieved factor: (wall instant, due time).
    window: (Instant, i64),
    last_due_ns: i64,
    /// The node's name: the bench's own statuses on a watched `/diagnostics`.
    bench_node: String,
    epoch_ns: i64,
}

impl Publishing<'_> {
    async fn run(
        &mut self,
        shutdown: &ShutdownSignal,
        inputs: Vec<ros2_client::Subscription<Float64>>,
        watched: Vec<(WatchedSubscription, Option<RawTopicId>)>,
    ) -> Result<(), NodeRunError> {
        let mut pending: VecDeque<TopicMessage> = VecDeque::new();
        // Empty without a bench run: it ends at once and select! skips it from then on.
        let mut watched_stream = futures::stream::select_all(
            watched
                .iter()
                .enumerate()
                .map(|(i, (subscription, _))| subscription.stream(i)),
        );
        let mut input_stream = futures::stream::select_all(
            inputs
                .iter()
                .zip(InputTopic::ALL)
                .map(|(s, topic)| Box::pin(s.async_stream().map(move |item| (topic, item)))),
        );
        let mut stop = Box::pin(shutdown.wait().fuse());
        let mut simulation_done = false;
        // Newest screened value of each input topic, set at the next turn of the loop.
        let mut requested = [None; InputTopic::ALL.len()];
        let start = self.start;
        loop {
            if shutdown.is_requested() || (simulation_done && pending.is_empty()) {
                break;
            }
            self.take_inputs(&mut requested);
            self.update_demand();
            while let Ok(chunk) = self.chunks.try_recv() {
                self.take_chunk(chunk, &mut pending);
            }
            self.publish_due(&mut pending).await?;

            let wake = pending
                .front()
                .map(|m| {
                    start + Pacer::wake_offset(self.pacer.deadline(m.due_ns), self.publish_period)
                })
                .unwrap_or_else(|| Instant::now() + IDLE_WAKE);
            // A chunk that arrives while messages are pending holds none due before them (chunks
            // come in time order), so it waits for the next wake-up: one wake-up per due
            // message instead of one per chunk as well.
            let chunks = self.chunks;
            let mut next_chunk = std::pin::pin!(if pending.is_empty() {
                chunks.recv().fuse()
            } else {
                futures::future::Fuse::terminated()
            });
            futures::select! {
                _ = stop => break,
                _ = FutureExt::fuse(smol::Timer::at(wake)) => {},
                chunk = next_chunk => match chunk {
                    Ok(chunk) => self.take_chunk(chunk, &mut pending),
                    Err(_) => simulation_done = true,
                },
                item = input_stream.next() => if let Some((topic, Ok((msg, _)))) = item {
                    match screen_input(topic, msg.data) {
                        Ok(v) => requested[topic as usize] = Some(v),
                        Err(why) => self.book.reject(self.logger, start.elapsed().as_secs_f64(), &why),
                    }
                },
                item = watched_stream.next() => if let Some((index, message)) = item {
                    self.record_watched(watched[index].1, &message)?;
                },
            }
        }
        Ok(())
    }

    /// Queues a chunk's messages; those it did not build (nobody took their topic) count as
    /// not written.
    fn take_chunk(&mut self, chunk: Chunk, pending: &mut VecDeque<TopicMessage>) {
        pending.extend(chunk.messages);
        self.unsubscribed += chunk.skipped;
    }

    /// Tells the simulation thread which topics somebody takes now.
    fn update_demand(&mut self) {
        let always = self.recorder.is_some() || self.live.is_some();
        for topic in TopicId::ALL {
            let taken = always || self.publishers.has_subscriber(topic, self.node);
            self.demand.set(topic, taken);
        }
    }

    /// Records a message of a watched topic at the simulated time it arrived (the bench's
    /// own `/diagnostics` coming back is in the bag already).
    fn record_watched(
        &mut self,
        topic: Option<RawTopicId>,
        message: &WatchedMessage,
    ) -> Result<(), NodeRunError> {
        let (Some(topic), Some(bag)) = (topic, self.recorder.as_mut()) else {
            return Ok(());
        };
        if message.is_bench_echo(&self.bench_node) {
            return Ok(());
        }
        let now_ns = if self.pacer.is_unpaced() {
            self.last_due_ns
        } else {
            self.pacer.simulated_now_ns(self.start.elapsed())
        };
        let time_ns = (self.epoch_ns + now_ns).max(0) as u64;
        write_to_bag(bag.writer_mut(), topic, message, time_ns)?;
        Ok(())
    }

    /// Applies the screened topic inputs, logs rejections, forwards accepted parameter
    /// changes to the engine and updates the status's rejection counts.
    fn take_inputs(&mut self, requested: &mut [Option<f64>; InputTopic::ALL.len()]) {
        let now_s = self.start.elapsed().as_secs_f64();
        // Topic inputs go through the parameters, so `ros2 param get` shows them and one
        // validator judges every source (it queues its own rejections).
        for (slot, topic) in InputTopic::ALL.iter().enumerate() {
            if let Some(value) = requested[slot].take() {
                let _ = self
                    .node
                    .inner()
                    .set_parameter(topic.parameter(), ParameterValue::Double(value));
            }
        }
        while let Ok(r) = self.rejections.try_recv() {
            self.book.reject(
                self.logger,
                now_s,
                &format!("parameter {} = {}: {}", r.name, r.value, r.reason),
            );
        }
        while let Ok(why) = self.refusals.try_recv() {
            self.book.reject(self.logger, now_s, &why);
        }
        if let Some(suppressed) = self.book.limit.flush(now_s) {
            self.logger.warn(&format!(
                "{suppressed} more rejections not logged (last: {})",
                self.book.last
            ));
        }
        while let Ok(change) = self.changes.try_recv() {
            // The validator accepted the value; derive the engine's change from it.
            let mut probe = self
                .accepted
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .clone();
            if let Ok(c) = check_runtime_change(&mut probe, &change.name, &change.value) {
                self.logger.info(&format!(
                    "parameter {} set to {:?}",
                    change.name, change.value
                ));
                let _ = self.engine_changes.try_send(c);
            }
        }
        let mut s = self.status.lock().unwrap_or_else(|e| e.into_inner());
        s.rejected_inputs = self.book.status_count;
        s.last_rejection = self.book.last.clone();
    }

    /// A paced reliable publication failed: its send window is full of samples a subscriber
    /// does not acknowledge. A new writer keeps the topic going for the other subscribers
    /// ([`RosPublishers::renew`]); the message that failed is counted as dropped.
    fn renew_publisher(&mut self, id: crate::topics::TopicId) {
        let now_s = self.start.elapsed().as_secs_f64();
        let outcome = self.publishers.renew(self.node, id);
        if self.renewal_log.admit(now_s).is_some() {
            match outcome {
                Ok(()) => self.logger.warn(&format!(
                    "{}: a reliable subscriber stopped acknowledging (send window full); \
                     message dropped, publisher renewed",
                    id.name()
                )),
                Err(e) => self.logger.error(&format!(
                    "{}: renewing the publisher failed: {e}",
                    id.name()
                )),
            }
        }
    }

    /// Records and publishes every pending message that is due.
    async fn publish_due(
        &mut self,
        pending: &mut VecDeque<TopicMessage>,
    ) -> Result<(), NodeRunError> {
        while let Some(front) = pending.front() {
            let now = self.start.elapsed();
            // A message nobody takes (no subscription matched its topic, no bag, no live
            // view) is let go at once: waiting for its deadline would cost the loop a wake-up
            // per message (5000 a second for the IMU topic) for nothing.
            let subscribed = self.publishers.has_subscriber(front.id(), self.node);
            let taken = subscribed || self.recorder.is_some() || self.live.is_some();
            if taken && now < self.pacer.deadline(front.due_ns) {
                break;
            }
            let message = pending.pop_front().expect("front exists");
            if !taken {
                self.unsubscribed += 1;
                self.last_due_ns = self.last_due_ns.max(message.due_ns);
                continue;
            }
            let late = self.pacer.lateness(message.due_ns, now);
            if !self.pacer.is_unpaced() {
                self.lateness.record(late);
                let mut s = self.status.lock().unwrap_or_else(|e| e.into_inner());
                s.max_lateness_s = s.max_lateness_s.max(late.as_secs_f64());
                if late.as_nanos() > self.batch_ns as u128 {
                    s.late_messages += 1;
                }
            }
            if let Some(rec) = &mut self.recorder {
                rec.write(&message)?;
            }
            if let Some(live) = &mut self.live {
                let before = live.dropped();
                live.offer(&message);
                if live.dropped() > before {
                    self.status
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .dropped_messages += 1;
                }
            }
            let due_ns = message.due_ns;
            self.last_due_ns = self.last_due_ns.max(due_ns);
            let id = message.id();
            // Recorded or served live, but nobody subscribed: not written to DDS.
            let sent = if subscribed {
                Some(self.publishers.publish(message).await.is_ok())
            } else {
                None
            };
            if sent == Some(false) && self.publishers.fails_when_window_full(id) {
                self.renew_publisher(id);
            }
            let mut s = self.status.lock().unwrap_or_else(|e| e.into_inner());
            match sent {
                Some(true) => self.published += 1,
                Some(false) => s.dropped_messages += 1,
                None => self.unsubscribed += 1,
            }
            // Achieved factor over windows of about one wall second.
            let wall = self.window.0.elapsed();
            if wall >= Duration::from_secs(1) {
                s.realtime_factor_achieved =
                    (due_ns - self.window.1) as f64 * 1e-9 / wall.as_secs_f64();
                self.window = (Instant::now(), due_ns);
            }
        }
        Ok(())
    }
}

/// Wall time between start-up and simulated t = 0.
const START_LEAD: Duration = Duration::from_millis(50);

/// Simulation chunks per published batch.
const CHUNKS_PER_BATCH: usize = 4;

/// How many chunks ahead of the wall clock a paced simulation runs (3/4 of a batch: 7.5 ms at
/// the defaults, above the slowest chunk measured, 4.7 ms with a feature window and a crack
/// change): an input takes effect at most LOOKAHEAD_CHUNKS + 1 chunks, one batch, after it
/// arrives.
const LOOKAHEAD_CHUNKS: i64 = 3;

/// One simulated chunk's messages, in due order, and how many it did not build.
struct Chunk {
    messages: Vec<TopicMessage>,
    skipped: u64,
}

/// Longest sleep of the publishing loop with nothing pending: the chunks that hold no message
/// are not sent, so this is how soon a new subscriber's topic is built for.
const IDLE_WAKE: Duration = Duration::from_millis(25);

/// Chunks the simulation may run ahead of publication (bounded: flat memory, and the
/// back-pressure of an unpaced run).
const CHUNK_QUEUE: usize = 8;

/// The engine and the topic layer on their own thread, so that a slow chunk (a feature
/// window's FFTs, a crack change's map rebuild) never delays a publication that is due.
struct Simulation {
    engine: Gearbox,
    builder: TopicBuilder,
    pacer: Pacer,
    start: Instant,
    chunk_samples: usize,
    chunk_ns: i64,
    duration_ns: Option<i64>,
    status: Arc<Mutex<SimulatorStatus>>,
    changes: smol::channel::Receiver<RuntimeChange>,
    refusals: smol::channel::Sender<String>,
    chunks: smol::channel::Sender<Chunk>,
    stop: Arc<AtomicBool>,
    noise: Option<NoiseSchedule>,
}

/// A bench timeline's noise factor, applied to every fitted sensor at chunk boundaries.
struct NoiseSchedule {
    scale: gearbox_sim_core::physics::Profile,
    /// Each fitted sensor and its configured noise density, m/s^2/sqrt(Hz).
    base: Vec<(GearSide, f64)>,
    applied: f64,
}

impl NoiseSchedule {
    /// None when the timeline leaves the noise alone.
    fn new(
        timeline: &gearbox_sim_core::scenario::bench::Timeline,
        config: &gearbox_sim_core::config::GearboxConfig,
        engine: &Gearbox,
    ) -> Option<Self> {
        if timeline.noise_scale.is_empty() {
            return None;
        }
        let base = [GearSide::Driver, GearSide::Driven]
            .into_iter()
            .filter(|&side| engine.sensor(side).is_some())
            .map(|side| {
                let density = config
                    .sensors
                    .side(side)
                    .accelerometer_config()
                    .noise_density_mps2_per_sqrt_hz;
                (side, density)
            })
            .collect();
        Some(Self {
            scale: timeline.noise_scale_profile(),
            base,
            applied: 1.0,
        })
    }

    /// Sets the noise for the chunk starting at `time_s`.
    fn apply(&mut self, engine: &mut Gearbox, time_s: f64) -> Result<(), SimError> {
        let scale = self.scale.value_at(time_s);
        if scale != self.applied {
            for &(side, density) in &self.base {
                engine.set_noise_density(side, density * scale)?;
            }
            self.applied = scale;
        }
        Ok(())
    }
}

struct SimulationOutcome {
    result: Result<(), NodeRunError>,
    compute: Duration,
    max_chunk: Duration,
}

impl Simulation {
    fn run(mut self) -> SimulationOutcome {
        let mut compute = Duration::ZERO;
        let mut max_chunk = Duration::ZERO;
        let mut block = Block::default();
        let mut simulated_ns: i64 = 0;
        let mut unsent_skipped = 0;
        let result = loop {
            if self.stop.load(Ordering::SeqCst)
                || self.duration_ns.is_some_and(|d| simulated_ns >= d)
            {
                break Ok(());
            }
            // Paced: simulate the chunk starting at `simulated_ns` LOOKAHEAD_CHUNKS chunks
            // before it is due, so its messages exist when their deadlines come even when the
            // chunk is slow (a feature window costs about one chunk of compute).
            if !self.pacer.is_unpaced() {
                let lead_ns = LOOKAHEAD_CHUNKS * self.chunk_ns;
                let wake = self.start + self.pacer.deadline(simulated_ns - lead_ns);
                let now = Instant::now();
                if wake > now {
                    // Short sleeps keep shutdown prompt.
                    std::thread::sleep((wake - now).min(Duration::from_millis(50)));
                    continue;
                }
            }
            while let Ok(change) = self.changes.try_recv() {
                if let Err(why) = self.apply(change) {
                    let _ = self.refusals.try_send(why);
                }
            }
            if let Some(noise) = &mut self.noise
                && let Err(e) = noise.apply(&mut self.engine, simulated_ns as f64 * 1e-9)
            {
                break Err(e.into());
            }
            let began = Instant::now();
            block.clear();
            if let Err(e) = self.engine.advance(self.chunk_samples, &mut block) {
                break Err(e.into());
            }
            let status = self
                .status
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .clone();
            let mut messages = Vec::new();
            self.builder
                .push(&block, &self.engine, &status, &mut messages);
            unsent_skipped += self.builder.take_skipped();
            simulated_ns += self.chunk_ns;
            let spent = began.elapsed();
            compute += spent;
            max_chunk = max_chunk.max(spent);
            // A chunk without messages (nobody takes the topics it holds) is not sent: it would
            // only wake the publishing loop (400 times a second at the defaults); what it did
            // not build is counted with the next chunk that is sent.
            if messages.is_empty() {
                continue;
            }
            let chunk = Chunk {
                messages,
                skipped: std::mem::take(&mut unsent_skipped),
            };
            if self.chunks.send_blocking(chunk).is_err() {
                break Ok(());
            }
        };
        if unsent_skipped > 0 {
            // The count of the last chunks, for the stop summary (the loop may be gone).
            let _ = self.chunks.send_blocking(Chunk {
                messages: Vec::new(),
                skipped: unsent_skipped,
            });
        }
        SimulationOutcome {
            result,
            compute,
            max_chunk,
        }
    }

    fn apply(&mut self, change: RuntimeChange) -> Result<(), String> {
        let refused = |what: &str, e: SimError| format!("{what}: the engine refused it: {e}");
        match change {
            RuntimeChange::CrackDepth(d) => self
                .engine
                .set_crack_depth_m(d)
                .map_err(|e| refused("crack_depth_m", e)),
            RuntimeChange::LoadTorque(t) => self
                .engine
                .set_load_torque_nm(t)
                .map_err(|e| refused("load_torque_nm", e)),
            RuntimeChange::DriverSpeed(n) => self
                .engine
                .set_driver_speed_rpm(n)
                .map_err(|e| refused("driver_speed_rpm", e)),
            RuntimeChange::NoiseDensity(side, d) => self
                .engine
                .set_noise_density(side, d)
                .map_err(|e| refused("noise density", e)),
            RuntimeChange::Faults(faults) => self
                .engine
                .set_faults(&faults.to_faults())
                .map_err(|e| refused("faults", e)),
            RuntimeChange::Thresholds(t) => {
                self.builder.set_thresholds(t);
                Ok(())
            }
        }
    }
}
