//! The node's live-viewer and bag options, and the node without DDS (`--no-dds`): the same
//! engine, topic catalogue, pacing and sinks (the Foxglove server, the bag), without a ROS
//! node, so a laptop with no ROS 2 install watches the simulator in Foxglove alone.
//!
//! Without DDS there are no parameter services and no input topics: the configuration is the
//! start-up one (params files, `-p`), and the run stops on SIGINT/SIGTERM or `--duration-s`.

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use super::foxglove::{FoxgloveConfig, FoxgloveSink};
use crate::node::pacing::{LatenessStats, Pacer};
use crate::node::params::{NODE_NAME, NodeParams, NodeSetup};
use crate::node::{NodeParamError, NodeRunError, RunOptions, RunSummary};
use crate::recording::{BagConfig, ChunkCompression, SplitConfig, TopicBag, TopicBagLayout};
use crate::ros::{RosArgs, ShutdownSignal};
use crate::topics::{Delivery, SimulatorStatus, TopicBuilder, TopicId, sample_time_ns};
use gearbox_sim_core::config::ValueSource;
use gearbox_sim_core::physics::GearSide;
use gearbox_sim_core::sim::{Block, Gearbox, ModelOutputs};

fn param_error(name: &str, reason: String) -> NodeRunError {
    NodeRunError::Params(NodeParamError::Invalid {
        name: name.to_string(),
        origin: ValueSource::Configuration,
        reason,
    })
}

/// The `record` bag's options: `--bag-*` flags over the `bag.*` parameters.
pub fn record_bag_config(
    node: &NodeParams,
    options: &RunOptions,
) -> Result<BagConfig, NodeRunError> {
    let compression = match options.bag_compression {
        Some(c) => c,
        None => ChunkCompression::parse(&node.bag_compression)
            .map_err(|e| param_error("bag.compression", e.to_string()))?,
    };
    let split = match options.bag_split {
        Some(s) => s,
        None => SplitConfig::from_limits(node.bag_max_duration_s, node.bag_max_size_mib)
            .map_err(|e| param_error("bag", e.to_string()))?,
    };
    Ok(BagConfig {
        compression,
        split,
        ..BagConfig::default()
    })
}

/// The Foxglove server of a run, if `--foxglove` or the `foxglove` parameter asks for one,
/// with the catalogue's topics present for `fitted` and `with_clock`.
pub fn open_foxglove(
    node: &NodeParams,
    options: &RunOptions,
    fitted: [bool; 2],
    with_clock: bool,
    epoch_ns: i64,
    resolve: impl Fn(&str) -> String,
) -> Result<Option<FoxgloveSink>, NodeRunError> {
    let config = match &options.foxglove {
        Some(config) => config.clone(),
        None if node.foxglove.is_empty() => return Ok(None),
        None => FoxgloveConfig::parse_address(&node.foxglove)
            .map_err(|e| param_error("foxglove", e.to_string()))?,
    };
    let topics = TopicId::present(fitted, with_clock);
    Ok(Some(FoxgloveSink::start(
        &config, topics, resolve, epoch_ns,
    )?))
}

/// Runs the node without DDS: messages go, at their deadlines, to the Foxglove server and
/// the bag. Needs one of them (a usage error otherwise).
pub fn run_without_dds(args: &RosArgs, options: &RunOptions) -> Result<RunSummary, NodeRunError> {
    let setup = NodeSetup::from_ros_args(args)?;
    let record_dir = setup.record_dir(options.record.as_ref());
    if options.foxglove.is_none() && setup.node.foxglove.is_empty() && record_dir.is_none() {
        return Err(NodeRunError::Params(NodeParamError::Flag {
            flag: "--no-dds",
            value: String::new(),
            reason: "needs --foxglove (or the foxglove parameter) or --record: with DDS off \
                     nothing else would see the topics"
                .into(),
        }));
    }
    let node_name = args.node_name(NODE_NAME).map_err(NodeParamError::from)?;
    let namespace = args
        .namespace(NODE_NAME, "/")
        .map_err(NodeParamError::from)?;
    let resolve = |relative: &str| {
        args.resolve_topic_name(relative, &node_name, &namespace)
            .map_err(|e| NodeRunError::Params(NodeParamError::from(e)))
    };
    let shutdown = ShutdownSignal::install()?;
    let realtime_factor = setup.node.realtime_factor;
    let pacer = Pacer::new(realtime_factor).expect("validated realtime_factor");
    let publish_period = Duration::from_secs_f64(setup.node.publish_period_s);
    let sim_time = realtime_factor != 1.0 || setup.gearbox.node.use_sim_time;
    let mut engine = Gearbox::with_outputs(
        &setup.gearbox,
        setup.node.schedule(&setup.gearbox)?,
        ModelOutputs::GroundTruth,
    )?;
    let mut settings = setup.node.topics.clone();
    settings.node_name = node_name.clone();
    settings.publish_clock = sim_time;
    let fitted = [GearSide::Driver, GearSide::Driven].map(|side| engine.sensor(side).is_some());
    let delivery = if pacer.is_unpaced() {
        Delivery::Unpaced
    } else {
        Delivery::Paced
    };
    let start = Instant::now() + Duration::from_millis(50);
    let epoch_ns = if sim_time {
        0
    } else {
        (SystemTime::now() + Duration::from_millis(50))
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as i64)
    };
    let mut bag = match &record_dir {
        None => None,
        Some(dir) => {
            let layout = TopicBagLayout {
                fitted,
                with_clock: sim_time,
                delivery,
                epoch_ns,
            };
            let config = record_bag_config(&setup.node, options)?;
            Some(TopicBag::create(dir, config, &layout, resolve)?)
        }
    };
    let mut live = open_foxglove(&setup.node, options, fitted, sim_time, epoch_ns, |r| {
        resolve(r).unwrap_or_else(|_| r.to_string())
    })?;
    if let Some(server) = &live {
        eprintln!(
            "[INFO] [{node_name}]: DDS off; serving every topic over the Foxglove WebSocket \
             protocol on port {}",
            server.port()
        );
    }
    let mut builder = TopicBuilder::new(&setup.gearbox, &settings, &engine, epoch_ns)?;
    let model_rate_hz = engine.model_rate_hz();
    let chunk_samples = ((settings.vibration_batch_s * model_rate_hz).round() as usize).max(1);
    let chunk_ns = sample_time_ns(chunk_samples as u64, model_rate_hz);
    let duration_ns = options.duration_s.map(|d| (d * 1e9).round() as i64);
    let mut status = SimulatorStatus {
        realtime_factor_target: realtime_factor,
        ..SimulatorStatus::default()
    };
    let (mut block, mut messages) = (Block::default(), Vec::new());
    let (mut simulated_ns, mut published, mut last_due_ns) = (0i64, 0u64, 0i64);
    let mut lateness = LatenessStats::default();
    let (mut compute, mut max_chunk) = (Duration::ZERO, Duration::ZERO);
    while !shutdown.is_requested() && duration_ns.is_none_or(|d| simulated_ns < d) {
        let began = Instant::now();
        block.clear();
        messages.clear();
        engine.advance(chunk_samples, &mut block)?;
        builder.push(&block, &engine, &status, &mut messages);
        simulated_ns += chunk_ns;
        let spent = began.elapsed();
        compute += spent;
        max_chunk = max_chunk.max(spent);
        for message in &messages {
            let deadline =
                start + Pacer::wake_offset(pacer.deadline(message.due_ns), publish_period);
            let now = Instant::now();
            if deadline > now {
                std::thread::sleep(deadline - now);
            }
            if !pacer.is_unpaced() {
                let late = pacer.lateness(message.due_ns, start.elapsed());
                lateness.record(late);
                status.max_lateness_s = status.max_lateness_s.max(late.as_secs_f64());
            }
            if let Some(bag) = &mut bag {
                bag.write(message)?;
            }
            if let Some(server) = &mut live {
                server.offer(message);
                status.dropped_messages = server.dropped();
            }
            published += 1;
            last_due_ns = last_due_ns.max(message.due_ns);
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    if let Some(server) = live {
        let fx = server.close();
        eprintln!(
            "[INFO] [{node_name}]: Foxglove server stopped: {} messages forwarded, {} dropped",
            fx.forwarded, fx.dropped
        );
    }
    if let Some(bag) = bag {
        let summary = bag.finish()?;
        eprintln!(
            "[INFO] [{node_name}]: bag finished: {} messages in {}",
            summary.message_count,
            summary.dir.display()
        );
    }
    let summary = RunSummary {
        simulated_s: last_due_ns as f64 * 1e-9,
        wall_s,
        published,
        unsubscribed: 0,
        lateness,
        status,
        compute_s: compute.as_secs_f64(),
        max_chunk_compute_s: max_chunk.as_secs_f64(),
        epoch_ns,
        node_name: node_name.clone(),
    };
    eprintln!("[INFO] [{node_name}]: stopping: {summary}");
    Ok(summary)
}
