//! Exercises the ROS plumbing end to end; `tests/peers/test_ros_plumbing.py` drives it.
//!
//! Publishes `std_msgs/Float64` counter values on the relative topic `counter` at `rate_hz`
//! (best effort, sensor-data QoS) and `rosgraph_msgs/Clock` on `/clock` (one sim-time tick per
//! counter value, `k / rate_hz` seconds); echoes each `std_msgs/Float64` received on `input`,
//! multiplied by the `gain` parameter, on `echo` (reliable); logs accepted parameter changes to
//! `/rosout`. Parameters: `rate_hz` (double, read-only, in (0, 1000]), `gain` (double, finite
//! and >= 0), `label` (string), `use_sim_time`. Stops cleanly on SIGINT/SIGTERM.
//!
//! ```text
//! cargo run --example ros_plumbing_demo -- --ros-args -r __ns:=/demo -p gain:=2.0
//! ```
//! Run it only inside a loopback-only network namespace: `tests/peers/netns.sh <command>`
//! (how to run the peer tests is in `tests/peers/conftest.py`).

use std::error::Error;
use std::process::ExitCode;
use std::time::Duration;

use futures::{FutureExt, StreamExt};
use gearbox_sim_ros::ros::{
    NodeConfig, ParameterSpec, ParameterValidator, RosArgs, RosNode, ShutdownSignal, qos,
};
use ros2_client::builtin_interfaces::Time;
use ros2_client::{Message, MessageTypeName, ParameterValue};
use serde::{Deserialize, Serialize};

// std_msgs/Float64 (private here; the crate's wire types live in src/msgs).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Float64 {
    data: f64,
}
impl Message for Float64 {}

// rosgraph_msgs/Clock
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Clock {
    clock: Time,
}
impl Message for Clock {}

fn float64_type() -> MessageTypeName {
    MessageTypeName::new("std_msgs", "Float64")
}

fn parameter_specs() -> Vec<ParameterSpec> {
    vec![
        ParameterSpec {
            name: "rate_hz".into(),
            initial: ParameterValue::Double(100.0),
            read_only: true,
            refused_after_start: false,
            description: "Rate of the counter and /clock, Hz".into(),
        },
        ParameterSpec {
            name: "gain".into(),
            initial: ParameterValue::Double(1.0),
            read_only: false,
            refused_after_start: false,
            description: "Factor applied to echoed values".into(),
        },
        ParameterSpec {
            name: "label".into(),
            initial: ParameterValue::String("demo".into()),
            read_only: false,
            refused_after_start: false,
            description: "Free text".into(),
        },
    ]
}

fn validator() -> ParameterValidator {
    Box::new(|name, value| match (name, value) {
        ("rate_hz", ParameterValue::Double(r)) if !(*r > 0.0 && *r <= 1000.0) => {
            Err(format!("rate_hz must be in (0, 1000], got {r}"))
        }
        ("gain", ParameterValue::Double(g)) if !(g.is_finite() && *g >= 0.0) => {
            Err(format!("gain must be finite and >= 0, got {g}"))
        }
        _ => Ok(()),
    })
}

fn double_param(node: &RosNode, name: &str) -> Result<f64, Box<dyn Error>> {
    match node.parameter(name) {
        Some(ParameterValue::Double(v)) => Ok(v),
        other => Err(format!("parameter {name} is {other:?}, expected a double").into()),
    }
}

fn run() -> Result<(), Box<dyn Error>> {
    let parsed = RosArgs::parse(std::env::args())?;
    if parsed.remaining.len() > 1 {
        return Err(format!("unexpected arguments {:?}", &parsed.remaining[1..]).into());
    }
    let shutdown = ShutdownSignal::install()?;
    let config = NodeConfig {
        node_name: "ros_plumbing_demo".into(),
        ..NodeConfig::default()
    };
    let mut node = RosNode::new(&config, &parsed.ros, parameter_specs(), validator())?;
    let counter = node.publisher::<Float64>("counter", float64_type(), &qos::SENSOR_DATA)?;
    let echo = node.publisher::<Float64>("echo", float64_type(), &qos::RELIABLE_DEFAULT)?;
    let clock = node.clock_publisher::<Clock>()?;
    let input = node.subscription::<Float64>("input", float64_type(), &qos::RELIABLE_DEFAULT)?;
    let changes = node.parameter_changes();
    let logger = node.logger().clone();
    let rate_hz = double_param(&node, "rate_hz")?;
    let mut gain = double_param(&node, "gain")?;
    let spinner = node.spinner()?;

    logger.info(&format!(
        "started {} in domain {}, counter on {} at {rate_hz} Hz",
        node.fully_qualified_name(),
        node.domain_id(),
        node.resolve_topic("counter")?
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

    smol::block_on(executor.run(async {
        let mut ticks = StreamExt::fuse(smol::Timer::interval(Duration::from_secs_f64(
            1.0 / rate_hz,
        )));
        let mut inputs = Box::pin(input.async_stream());
        let mut stop = Box::pin(shutdown.wait().fuse());
        let mut tick: u64 = 0;
        loop {
            futures::select! {
                _ = stop => break,
                _ = ticks.next() => {
                    let sim_nanos = (tick as f64 / rate_hz * 1e9) as i64;
                    // Clock first, so sim time covers the sample published after it.
                    let _ = clock.publish(Clock { clock: Time::from_nanos(sim_nanos) });
                    let _ = counter.publish(Float64 { data: tick as f64 });
                    tick += 1;
                }
                received = inputs.next() => match received {
                    Some(Ok((msg, _info))) => {
                        let _ = echo.publish(Float64 { data: msg.data * gain });
                    }
                    Some(Err(e)) => logger.warn(&format!("input: {e:?}")),
                    None => {}
                },
                change = changes.recv().fuse() => if let Ok(change) = change {
                    if let ("gain", ParameterValue::Double(g)) = (change.name.as_str(), &change.value) {
                        gain = *g;
                    }
                    logger.info(&format!("parameter {} set to {:?}", change.name, change.value));
                },
            }
        }
    }));
    logger.info(&format!(
        "shutting down on signal {}",
        shutdown.received_signal().unwrap_or(0)
    ));
    drop(executor);
    drop(node);
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ros_plumbing_demo: {e}");
            ExitCode::FAILURE
        }
    }
}
