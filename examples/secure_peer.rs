//! A second DDS participant for the SROS2 tests (tests/peers/test_security.py) and for users
//! who want to see their keystore work: it subscribes to the node's `imu/data_raw` and
//! `ground_truth`, optionally publishes `crack_depth`, and prints one JSON line of what it
//! saw. Built on ros2-client/RustDDS directly (not on this crate's node wrapper), with DDS
//! Security from an enclave directory or without security.
//!
//! ```text
//! secure_peer [--enclave-dir DIR] [--namespace /gb] [--duration-s 6] [--publish-crack-depth M]
//! ```
//!
//! Output (stdout, one line at the end): `{"participant": "ok" | "error: ...", "publisher":
//! null | "ok" | "refused: ...", "imu": N, "imu_frame_ids": [...], "ground_truth": N,
//! "crack_depths_m": [...], "published": N}`. Exit code 0 whenever the participant could be
//! judged (a refused participant or publisher is a result, not a failure), 2 for bad flags.
//! RUST_LOG (env_logger's syntax) prints RustDDS's log on stderr.

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Parser;
use gearbox_sim_ros::msgs::RosType;
use gearbox_sim_ros::msgs::gearbox_sim::GearboxState;
use gearbox_sim_ros::msgs::sensor_msgs::Imu;
use gearbox_sim_ros::msgs::std_msgs::Float64;
use gearbox_sim_ros::node::publishers::message_type_name;
use gearbox_sim_ros::ros::qos;
use ros2_client::{Context, ContextOptions, Name, NodeName, NodeOptions};
use serde_json::{Value, json};

#[derive(Parser)]
#[command(about = "SROS2 test peer: subscribes to the node's topics, may publish crack_depth")]
struct Flags {
    /// Enclave directory (identity_ca.cert.pem, cert.pem, key.pem, permissions_ca.cert.pem,
    /// governance.p7s, permissions.p7s); without it the peer has no security.
    #[arg(long)]
    enclave_dir: Option<PathBuf>,
    /// The node's namespace.
    #[arg(long, default_value = "/")]
    namespace: String,
    /// How long to listen, s.
    #[arg(long, default_value_t = 6.0)]
    duration_s: f64,
    /// Publish this crack depth, m, every 100 ms.
    #[arg(long)]
    publish_crack_depth: Option<f64>,
    /// Read `ground_truth` best effort instead of reliable (the node offers reliable; a best
    /// effort reader matches it and needs no repair traffic).
    #[arg(long)]
    best_effort_ground_truth: bool,
    /// Also count the samples of TOPIC (relative to the namespace, or absolute) of ROS type
    /// TYPE (`pkg/msg/Type`), read reliable or best_effort: `TOPIC,TYPE,reliable`. Repeatable.
    #[arg(long = "count")]
    counts: Vec<String>,
    /// Subscribe to the `--count` topics only (not to imu/data_raw and ground_truth).
    #[arg(long)]
    only_counts: bool,
}

/// Any message: reads nothing of the payload, so every sample of any type counts.
#[derive(serde::Serialize, serde::Deserialize)]
struct AnyMessage {}
impl ros2_client::Message for AnyMessage {}

#[derive(Default)]
struct Seen {
    imu: u64,
    imu_frame_ids: BTreeSet<String>,
    ground_truth: u64,
    crack_depths_m: BTreeSet<u64>,
    published: u64,
    /// Samples that arrived but could not be read, with the first reason.
    errors: u64,
    first_error: Option<String>,
}

impl Seen {
    fn error(&mut self, what: &str, e: impl std::fmt::Debug) {
        self.errors += 1;
        self.first_error
            .get_or_insert_with(|| format!("{what}: {e:?}"));
    }
}

fn topic_name(namespace: &str, relative: &str) -> Result<Name, String> {
    let full = format!("{}/{relative}", namespace.trim_end_matches('/'));
    Name::parse(&full).map_err(|e| format!("topic {full}: {e:?}"))
}

fn run(flags: &Flags) -> Result<Value, String> {
    let domain_id: u16 = std::env::var("ROS_DOMAIN_ID")
        .ok()
        .filter(|v| !v.is_empty())
        .map(|v| v.parse().map_err(|e| format!("ROS_DOMAIN_ID {v}: {e}")))
        .transpose()?
        .unwrap_or(0);
    let mut options = ContextOptions::new().domain_id(domain_id);
    if let Some(dir) = &flags.enclave_dir {
        options = options.enable_security(dir, String::new());
    }
    let context = match Context::with_options(options) {
        Ok(c) => c,
        Err(e) => {
            return Ok(json!({ "participant": format!("error: {e:?}") }));
        }
    };
    let mut node = context
        .new_node(
            NodeName::new("/", "secure_peer").map_err(|e| format!("{e:?}"))?,
            NodeOptions::new().enable_rosout(false),
        )
        .map_err(|e| format!("node: {e:?}"))?;

    let imu_topic = node
        .create_topic(
            &topic_name(&flags.namespace, "imu/data_raw")?,
            message_type_name(Imu::TYPE_NAME),
            &qos::SENSOR_DATA,
        )
        .map_err(|e| format!("imu topic: {e:?}"))?;
    let imu = if flags.only_counts {
        None
    } else {
        Some(
            node.create_subscription::<Imu>(&imu_topic, Some(qos::SENSOR_DATA))
                .map_err(|e| format!("imu subscription: {e:?}"))?,
        )
    };
    let truth_topic = node
        .create_topic(
            &topic_name(&flags.namespace, "ground_truth")?,
            message_type_name(GearboxState::TYPE_NAME),
            &qos::RELIABLE_DEFAULT,
        )
        .map_err(|e| format!("ground_truth topic: {e:?}"))?;
    let truth_qos = if flags.best_effort_ground_truth {
        qos::SENSOR_DATA
    } else {
        qos::RELIABLE_DEFAULT
    };
    let truth = if flags.only_counts {
        None
    } else {
        Some(
            node.create_subscription::<GearboxState>(&truth_topic, Some(truth_qos))
                .map_err(|e| format!("ground_truth subscription: {e:?}"))?,
        )
    };

    let mut publisher_status = Value::Null;
    let crack = match flags.publish_crack_depth {
        None => None,
        Some(_) => {
            let topic = node
                .create_topic(
                    &topic_name(&flags.namespace, "crack_depth")?,
                    message_type_name(Float64::TYPE_NAME),
                    &qos::RELIABLE_DEFAULT,
                )
                .map_err(|e| format!("crack_depth topic: {e:?}"))?;
            match node.create_publisher::<Float64>(&topic, Some(qos::RELIABLE_DEFAULT)) {
                Ok(p) => {
                    publisher_status = json!("ok");
                    Some(p)
                }
                Err(e) => {
                    publisher_status = json!(format!("refused: {e:?}"));
                    None
                }
            }
        }
    };

    let mut counted = Vec::new();
    for spec in &flags.counts {
        let parts: Vec<&str> = spec.split(',').collect();
        let [topic, type_name, reliability] = parts[..] else {
            return Err(format!(
                "--count {spec}: expected TOPIC,TYPE,reliable|best_effort"
            ));
        };
        let qos = match reliability {
            "reliable" => qos::RELIABLE_DEFAULT,
            "best_effort" => qos::SENSOR_DATA,
            other => {
                return Err(format!(
                    "--count {spec}: `{other}` is not reliable|best_effort"
                ));
            }
        };
        let name = if topic.starts_with('/') {
            Name::parse(topic).map_err(|e| format!("topic {topic}: {e:?}"))?
        } else {
            topic_name(&flags.namespace, topic)?
        };
        let t = node
            .create_topic(&name, message_type_name(type_name), &qos)
            .map_err(|e| format!("{topic} topic: {e:?}"))?;
        let sub = node
            .create_subscription::<AnyMessage>(&t, Some(qos))
            .map_err(|e| format!("{topic} subscription: {e:?}"))?;
        counted.push((topic.to_string(), sub, 0u64));
    }

    let mut seen = Seen::default();
    let start = Instant::now();
    let mut next_publish = start;
    while start.elapsed().as_secs_f64() < flags.duration_s {
        while let Some(imu) = &imu {
            match imu.take() {
                Ok(Some((m, _))) => {
                    seen.imu += 1;
                    seen.imu_frame_ids.insert(m.header.frame_id);
                }
                Ok(None) => break,
                Err(e) => seen.error("imu/data_raw", e),
            }
        }
        while let Some(truth) = &truth {
            match truth.take() {
                Ok(Some((m, _))) => {
                    seen.ground_truth += 1;
                    seen.crack_depths_m.insert(m.crack_depth_m.to_bits());
                }
                Ok(None) => break,
                Err(e) => seen.error("ground_truth", e),
            }
        }
        for (_, sub, n) in &mut counted {
            while let Ok(Some(_)) = sub.take() {
                *n += 1;
            }
        }
        if let (Some(p), Some(depth)) = (&crack, flags.publish_crack_depth)
            && Instant::now() >= next_publish
        {
            if p.publish(Float64 { data: depth }).is_ok() {
                seen.published += 1;
            }
            next_publish += Duration::from_millis(100);
        }
        std::thread::sleep(Duration::from_millis(5));
    }

    let depths: Vec<f64> = seen
        .crack_depths_m
        .iter()
        .map(|b| f64::from_bits(*b))
        .collect();
    Ok(json!({
        "participant": "ok",
        "publisher": publisher_status,
        "imu": seen.imu,
        "imu_frame_ids": seen.imu_frame_ids,
        "ground_truth": seen.ground_truth,
        "crack_depths_m": depths,
        "published": seen.published,
        "counts": counted.iter().map(|(t, _, n)| (t.clone(), json!(n))).collect::<serde_json::Map<_, _>>(),
        "errors": seen.errors,
        "first_error": seen.first_error,
    }))
}

fn main() -> ExitCode {
    // RustDDS's own log (its security handshake, step by step) on stderr, filtered by
    // RUST_LOG, e.g. `RUST_LOG=rustdds::security=debug`; nothing when it is unset.
    env_logger::init();
    let flags = Flags::parse();
    match run(&flags) {
        Ok(line) => {
            println!("{line}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("secure_peer: {e}");
            ExitCode::FAILURE
        }
    }
}
