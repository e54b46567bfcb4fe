//! The engine (dynamics -> accelerometers -> features) as a whole.

use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::GearSide;
use gearbox_sim_core::sensor::SensorPreset;
use gearbox_sim_core::sim::{Block, Gearbox};

fn config(depth_m: f64, seed: u64) -> GearboxConfig {
    let mut c = GearboxConfig::default();
    c.crack.depth_m = depth_m;
    c.sensors.seed = seed;
    c.simulation.settling_time_s = 0.05;
    // 8 revolutions of the z = 25 gear (0.2 s) per window keeps the test quick.
    c.features.window_revolutions = 8;
    c
}

fn run(config: &GearboxConfig, model_samples: usize) -> Block {
    let mut engine = Gearbox::new(config, config.constant_inputs()).unwrap();
    let mut all = Block::default();
    let mut block = Block::default();
    for _ in 0..model_samples / 200 {
        block.clear();
        engine.advance(200, &mut block).unwrap();
        all.model.extend_from_slice(&block.model);
        for i in 0..2 {
            all.sensors[i].extend_from_slice(&block.sensors[i]);
        }
        all.features.append(&mut block.features);
    }
    all
}

/// Same seed, same samples (bit for bit); another seed, other noise.
#[test]
fn deterministic_by_seed() {
    let a = run(&config(1.2e-3, 7), 2000);
    let b = run(&config(1.2e-3, 7), 2000);
    let c = run(&config(1.2e-3, 8), 2000);
    assert_eq!(a.sensors[0], b.sensors[0]);
    assert_ne!(a.sensors[0], c.sensors[0]);
    assert_eq!(a.model, c.model, "the seed must not change the physics");
}

/// The ADXL1002 preset keeps the 20 kHz output rate: one sensor sample per model sample, on
/// the same instants; the IIS3DWB samples at its own 26.667 kHz with exact stamps.
#[test]
fn sensor_clock() {
    let block = run(&config(0.0, 1), 4000);
    assert_eq!(block.sensors[0].len(), block.model.len());
    for (s, m) in block.sensors[0].iter().zip(&block.model) {
        assert!((s.time_s - m.time_s).abs() < 1e-12);
    }
    let mut c = config(0.0, 1);
    c.sensors.driver.preset = SensorPreset::Iis3dwb;
    c.sensors.driven.enabled = true;
    c.sensors.driven.preset = SensorPreset::Iis3dwb;
    let block = run(&c, 4000);
    let odr = 80_000.0 / 3.0;
    let expected = (4000.0 / 20_000.0 * odr) as usize;
    for side in [0, 1] {
        let n = block.sensors[side].len();
        assert!(
            n.abs_diff(expected) <= 1,
            "{n} samples, expected {expected}"
        );
        for (i, s) in block.sensors[side].iter().enumerate() {
            assert!((s.time_s - i as f64 / odr).abs() < 1e-12);
        }
    }
    assert_ne!(
        block.sensors[0][100].accel_mps2,
        block.sensors[1][100].accel_mps2
    );
}

/// A disabled sensor produces nothing, and without sensors the engine runs the dynamics at the
/// model rate (no fine grid).
#[test]
fn no_sensors() {
    let mut c = config(0.0, 1);
    c.sensors.driver.enabled = false;
    let engine = Gearbox::new(&c, c.constant_inputs()).unwrap();
    assert_eq!(engine.fine_rate_hz(), 20_000.0);
    assert!(engine.sensor(GearSide::Driver).is_none());
    let block = run(&c, 400);
    assert_eq!(block.model.len(), 400);
    assert!(block.sensors[0].is_empty() && block.features.is_empty());
}

/// The condition indicators rise with crack depth on the simulated, noisy sensor signal, as the
/// literature says of a localised tooth fault (Lebold et al. 2000; Samuel & Pines 2005): FM4,
/// M6A, M8A and NA4 (peakedness of the residual/difference signals), the energy ratio, and the
/// sideband energy around the mesh frequency.
#[test]
fn indicators_rise_with_crack_depth() {
    indicators_rise(false);
}

/// The same through the housing (the default sensor location): every indicator but the
/// sideband level factor rises monotonically; that one measured 1.4e-4, 6.7e-5, 6.3e-4 at
/// 0, 1.2, 2.4 mm (issue 9 item 7 re-checks the claims on the housing signal).
#[test]
fn indicators_rise_with_crack_depth_on_the_housing() {
    indicators_rise(true);
}

/// On the gear body (the seed model, `housing = false`) or on the housing.
fn indicators_rise(housing: bool) {
    let depths = [0.0, 1.2e-3, 2.4e-3];
    let features: Vec<_> = depths
        .iter()
        .map(|&q| {
            let mut c = config(q, 3);
            if !housing {
                c.dynamics = gearbox_sim_core::physics::DynamicsParams::seed_model();
            }
            let block = run(&c, 8400);
            let windows: Vec<_> = block
                .features
                .iter()
                .filter(|(s, _)| *s == GearSide::Driver)
                .collect();
            assert_eq!(windows.len(), 2, "0.42 s holds two 0.2 s windows");
            windows[1].1.clone()
        })
        .collect();
    let rising = |name: &str, f: &dyn Fn(&gearbox_sim_core::signal::FeatureSet) -> f64| {
        let v: Vec<f64> = features.iter().map(f).collect();
        assert!(v[0] < v[1] && v[1] < v[2], "{name} does not rise: {v:?}");
    };
    rising("fm4", &|f| f.fm4);
    rising("m6a", &|f| f.m6a);
    rising("m8a", &|f| f.m8a);
    rising("na4", &|f| f.na4);
    rising("energy_ratio", &|f| f.energy_ratio);
    rising("sideband_energy_ratio", &|f| f.sideband_energy_ratio);
    if !housing {
        rising("sideband_level_factor", &|f| f.sideband_level_factor);
    }
}
