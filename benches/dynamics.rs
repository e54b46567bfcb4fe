//! Criterion benches of the dynamics: per-sample cost of each integrator mode, table set-up and
//! crack-change rebuild (seed pair, 1.2 mm crack, 20 kHz output); and of the whole engine as the
//! node and the dataset runs build it (both sensors, features, ground-truth outputs), one
//! 10 ms batch per iteration, with and without the sensors (`gearbox_sim bench`'s
//! `engine_node_model` stage, here to profile). Names: group/case/size.

use criterion::{Criterion, criterion_group, criterion_main};
use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::{DynamicsSample, IntegratorMode};
use gearbox_sim_core::sensor::SensorPreset;
use gearbox_sim_core::sim::{Block, Gearbox, ModelOutputs};
use std::hint::black_box;

fn config(mode: IntegratorMode) -> GearboxConfig {
    let mut c = GearboxConfig::default();
    c.crack.depth_m = 1.2e-3;
    c.simulation.integrator = mode;
    c
}

fn bench_dynamics(c: &mut Criterion) {
    let mut group = c.benchmark_group("dynamics");
    for (name, mode, batch) in [
        ("fast", IntegratorMode::Fast, 200usize),
        ("reference", IntegratorMode::Reference, 20usize),
    ] {
        let cfg = config(mode);
        let mut sim = cfg
            .dynamics_simulator(cfg.constant_inputs())
            .expect("builds");
        sim.settle().expect("settles");
        let mut buffer = vec![DynamicsSample::default(); batch];
        group.bench_function(format!("samples/{name}/{batch}"), |b| {
            b.iter(|| {
                sim.fill(&mut buffer).expect("runs");
                black_box(buffer[batch - 1].driver_accel_mps2[1])
            })
        });
    }
    let cfg = config(IntegratorMode::Fast);
    group.sample_size(20);
    group.bench_function("setup/fast/500", |b| {
        b.iter(|| {
            black_box(
                cfg.dynamics_simulator(cfg.constant_inputs())
                    .expect("builds"),
            )
        })
    });
    let mut sim = cfg
        .dynamics_simulator(cfg.constant_inputs())
        .expect("builds");
    sim.settle().expect("settles");
    let mut one = [DynamicsSample::default()];
    let mut deeper = false;
    group.bench_function("crack_change/fast/500", |b| {
        b.iter(|| {
            deeper = !deeper;
            sim.set_crack_depth_m(if deeper { 1.3e-3 } else { 1.2e-3 })
                .expect("valid");
            sim.fill(&mut one).expect("runs");
            black_box(one[0].mesh_force_n)
        })
    });
    group.finish();
}

fn bench_engine(c: &mut Criterion) {
    let mut group = c.benchmark_group("engine");
    for (name, sensors, preset) in [
        ("node_model", true, None),
        ("node_model_no_sensors", false, None),
        // Off the model grid (80/3 kHz): sampled between the model samples (output maps).
        ("own_clock", true, Some(SensorPreset::Iis3dwb)),
    ] {
        let mut cfg = config(IntegratorMode::Fast);
        cfg.sensors.driver.enabled = sensors;
        cfg.sensors.driven.enabled = sensors;
        if let Some(preset) = preset {
            cfg.sensors.driver.preset = preset;
            cfg.sensors.driven.preset = preset;
        }
        let mut engine =
            Gearbox::with_outputs(&cfg, cfg.constant_inputs(), ModelOutputs::GroundTruth)
                .expect("builds");
        let batch = (0.01 * engine.model_rate_hz()).round() as usize;
        let mut block = Block::default();
        group.bench_function(format!("{name}/{batch}"), |b| {
            b.iter(|| {
                block.clear();
                engine.advance(batch, &mut block).expect("runs");
                black_box(block.model.len())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_dynamics, bench_engine);
criterion_main!(benches);
