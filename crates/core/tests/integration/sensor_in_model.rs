//! The sensors' analog anti-alias filters in the model state (docs/design/physics.md section
//! 8.3) and the engine that samples them at each sensor's own clock (issue 10).
//!
//! Checked against things the filter code does not compute itself: the band-limiting filter
//! (the same Butterworth realised with its sections in the other order), finite differences of
//! the filtered signal for its jerk and snap, a dynamics run whose output instants are the
//! sensor's (for the interpolated off-grid clock), and the reference integrator.

use crate::dynamics_common;

use dynamics_common::*;
use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::{
    DynamicsParams, DynamicsSample, GearSide, IntegratorMode, SensorFilterParams, SensorLocation,
    SimulationParams, quintic_hermite,
};
use gearbox_sim_core::sensor::SensorPreset;
use gearbox_sim_core::sim::{Block, Gearbox};

fn with_sensor_filter(location: SensorLocation, cutoff_hz: f64, order: u32) -> DynamicsParams {
    let mut dynamics = DynamicsParams::with_housing();
    dynamics.sensor_filters = vec![SensorFilterParams {
        location,
        cutoff_hz,
        order,
        rates: true,
    }];
    dynamics
}

fn sensor_axis(samples: &[DynamicsSample], axis: usize, derivative: usize) -> Vec<f64> {
    samples
        .iter()
        .map(|s| s.sensor_filtered_accel[0][axis][derivative])
        .collect()
}

/// With the band-limiting filter's corner and order, a sensor filter at a bearing passes on
/// exactly the band-limited housing acceleration there: the same Butterworth (sections
/// cascaded in the other order), integrated with the model.
#[test]
fn sensor_filter_is_the_butterworth_of_the_band_limit() {
    for location in [SensorLocation::DriverBearing, SensorLocation::DrivenBearing] {
        let dynamics = with_sensor_filter(location, 5000.0, 8);
        let samples = run(
            &dynamics,
            at_rate(20_000.0, 16, IntegratorMode::Fast),
            1.2e-3,
            1000,
        );
        let index = location.housing_index().unwrap();
        for axis in 0..2 {
            let sensor = sensor_axis(&samples, axis, 0);
            let band: Vec<f64> = samples
                .iter()
                .map(|s| s.band_limited_housing_accel_mps2[index][axis])
                .collect();
            let error = relative_error(&sensor, &band);
            eprintln!("{location:?} axis {axis}: {error:e}");
            assert!(error < 1e-6, "{location:?} axis {axis}: {error:e}");
        }
    }
    // On a gear body the sensor filter is the band limit of that gear's acceleration.
    let dynamics = with_sensor_filter(SensorLocation::DrivenGearBody, 5000.0, 8);
    let samples = run(
        &dynamics,
        at_rate(20_000.0, 16, IntegratorMode::Fast),
        1.2e-3,
        1000,
    );
    let sensor = sensor_axis(&samples, 1, 0);
    let band: Vec<f64> = samples
        .iter()
        .map(|s| s.band_limited_driven_accel_mps2[1])
        .collect();
    assert!(relative_error(&sensor, &band) < 1e-6);
}

/// The rate and second rate the filter states give are the time derivatives of the filtered
/// acceleration: central differences on a 320 kHz output (second order in the step) agree.
#[test]
fn filtered_jerk_and_snap_are_the_derivatives() {
    let dynamics = with_sensor_filter(SensorLocation::DriverBearing, 6300.0, 4);
    let rate = 320_000.0;
    let samples = run(
        &dynamics,
        at_rate(rate, 1, IntegratorMode::Fast),
        1.2e-3,
        8000,
    );
    for (derivative, name) in [(1, "jerk"), (2, "snap")] {
        let lower = sensor_axis(&samples, 1, derivative - 1);
        let exact = sensor_axis(&samples, 1, derivative);
        let differences: Vec<f64> = (1..lower.len() - 1)
            .map(|k| (lower[k + 1] - lower[k - 1]) * rate / 2.0)
            .collect();
        let error = relative_error(&differences, &exact[1..exact.len() - 1]);
        eprintln!("{name}: {error:e}");
        // Central difference error (w h)^2 / 6 at the 6.3 kHz corner: 2e-3.
        assert!(error < 5e-3, "{name}: {error:e}");
    }
}

fn engine_config(preset: SensorPreset, integrator: IntegratorMode) -> GearboxConfig {
    let mut c = GearboxConfig {
        dynamics: DynamicsParams::with_housing(),
        ..GearboxConfig::default()
    };
    c.crack.depth_m = 1.2e-3;
    c.simulation.settling_time_s = 0.05;
    c.simulation.integrator = integrator;
    c.sensors.driver.preset = preset;
    c.sensors.driver.location = Some(SensorLocation::DriverBearing);
    c.sensors.driven.enabled = true;
    c.sensors.driven.preset = preset;
    c.sensors.driven.location = Some(SensorLocation::DrivenBearing);
    c.features.window_revolutions = 4;
    c
}

fn engine_run(config: &GearboxConfig, model_samples: usize) -> Block {
    let mut engine = Gearbox::new(config, config.constant_inputs()).unwrap();
    let mut all = Block::default();
    let mut block = Block::default();
    for _ in 0..model_samples / 250 {
        block.clear();
        engine.advance(250, &mut block).unwrap();
        for i in 0..2 {
            all.sensors[i].extend_from_slice(&block.sensors[i]);
            all.sensor_inputs[i].extend_from_slice(&block.sensor_inputs[i]);
        }
    }
    all
}

/// Both sensors' inputs of `fast` have those of `reference`'s length, and every axis agrees
/// within `tolerance` (max relative error, bench's measure).
fn assert_sensor_inputs_agree(fast: &Block, reference: &Block, tolerance: f64, case: &str) {
    for side in 0..2 {
        assert_eq!(
            fast.sensor_inputs[side].len(),
            reference.sensor_inputs[side].len()
        );
        for axis in 0..2 {
            let f: Vec<f64> = fast.sensor_inputs[side].iter().map(|a| a[axis]).collect();
            let r: Vec<f64> = reference.sensor_inputs[side]
                .iter()
                .map(|a| a[axis])
                .collect();
            let error = relative_error(&f, &r);
            eprintln!("{case} side {side} axis {axis}: {error:e}");
            assert!(
                error <= tolerance,
                "{case} side {side} axis {axis}: {error:e}"
            );
        }
    }
}

/// The fast mode reproduces the reference integrator on what the sensors take, on the model's
/// grid (ADXL1002, 20 kHz) and off it (IIS3DWB, 80/3 kHz, between the model samples): within
/// 1e-6 (issue 10 item 4; bench's measure).
#[test]
fn sensor_inputs_fast_match_reference() {
    for preset in [SensorPreset::Adxl1002, SensorPreset::Iis3dwb] {
        let fast = engine_run(&engine_config(preset, IntegratorMode::Fast), 2000);
        let reference = engine_run(&engine_config(preset, IntegratorMode::Reference), 2000);
        for side in 0..2 {
            assert!(fast.sensor_inputs[side].len() >= 2000);
        }
        assert_sensor_inputs_agree(&fast, &reference, 1e-6, &format!("{preset:?}"));
    }
}

/// An IIS3DWB at the driven gear beside an ADXL1002 at the driver (one clock off the grid, one
/// on it), the crack deepened while running: the output maps of the cracked samples are
/// rebuilt with the mechanical ones, so the fast mode still follows the reference (1e-8 on the
/// model grid, issue 10 item 4); healthy mesh cycles share their output maps.
#[test]
fn off_grid_clock_follows_a_crack_change_beside_an_on_grid_sensor() {
    let run = |mode| {
        let mut config = engine_config(SensorPreset::Adxl1002, mode);
        config.sensors.driven.preset = SensorPreset::Iis3dwb;
        let mut engine = Gearbox::new(&config, config.constant_inputs()).unwrap();
        let mut all = Block::default();
        let mut block = Block::default();
        for i in 0..6 {
            if i == 3 {
                engine.set_crack_depth_m(2.0e-3).unwrap();
            }
            block.clear();
            engine.advance(200, &mut block).unwrap();
            for side in 0..2 {
                all.sensor_inputs[side].extend_from_slice(&block.sensor_inputs[side]);
            }
        }
        let table = engine
            .dynamics()
            .table()
            .map(|t| (t.len(), t.off_grid_map_count(), t.cracked_samples()));
        (all, table)
    };
    let (fast, table) = run(IntegratorMode::Fast);
    let (reference, _) = run(IntegratorMode::Reference);
    // 1200 model samples: 1200 ADXL1002 samples and 1600 IIS3DWB ones.
    assert_eq!(fast.sensor_inputs[0].len(), 1200);
    assert_eq!(fast.sensor_inputs[1].len(), 1600);
    assert_sensor_inputs_agree(&fast, &reference, 1e-8, "IIS3DWB beside ADXL1002");
    // Three fractions per sample; the healthy ones of a mesh cycle's positions shared.
    let (samples, maps, cracked) = table.expect("a fast-mode table");
    eprintln!("{samples} samples, {cracked} cracked, {maps} output maps");
    assert!(maps >= 3 * cracked && maps < 3 * samples / 4, "{maps} maps");
}

/// Largest relative error, per axis, of the driver sensor's filtered input from `config`'s
/// engine against a dynamics run whose output instants are the sensor's own (`odr`, the
/// reference integrator with an RK4 step of 1/320 kHz as the engine's).
fn own_clock_error(config: &GearboxConfig, odr: f64) -> [f64; 2] {
    // Both runs start from the static state at the same instant: a settling time that is a
    // whole number of samples of both (150 us x 334).
    let settling_time_s = 0.0501;
    let mut config = config.clone();
    config.simulation.settling_time_s = settling_time_s;
    let engine = engine_run(&config, 1000);
    let mut dynamics = config.dynamics.clone();
    dynamics.sensor_filters = vec![SensorFilterParams {
        location: SensorLocation::DriverBearing,
        cutoff_hz: 6300.0,
        order: 4,
        rates: false,
    }];
    let direct_settings = SimulationParams {
        sample_rate_hz: odr,
        oversampling: (320_000.0 / odr).round() as u32,
        integrator: IntegratorMode::Reference,
        settling_time_s,
        ..SimulationParams::default()
    };
    let mut sim = config.clone();
    sim.dynamics = dynamics;
    sim.simulation = direct_settings;
    let mut simulator = sim.dynamics_simulator(sim.constant_inputs()).unwrap();
    simulator.settle().unwrap();
    let count = engine.sensor_inputs[0].len();
    let mut direct = vec![DynamicsSample::default(); count];
    simulator.fill(&mut direct).unwrap();
    std::array::from_fn(|axis| {
        let engine_axis: Vec<f64> = engine.sensor_inputs[0].iter().map(|a| a[axis]).collect();
        relative_error(&engine_axis, &sensor_axis(&direct, axis, 0))
    })
}

/// The IIS3DWB's clock (80/3 kHz: 4 samples every 3 of the 20 kHz grid) is sampled between the
/// model samples by the partial spans' RK4 (physics::off_grid), whose nodes are the model
/// steps' own (12, 8 and 4 of a sample's 16 steps of 1/320 kHz). A dynamics run at 80/3 kHz
/// with 12 steps per sample has the very same nodes, so both modes agree with it to rounding
/// (measured: 3e-11 to 5e-11 in both modes, where the 40 kHz interpolation gave 1e-5).
#[test]
fn commensurate_sensor_clock_is_sampled_exactly_between_model_samples() {
    for mode in [IntegratorMode::Fast, IntegratorMode::Reference] {
        let config = engine_config(SensorPreset::Iis3dwb, mode);
        for (axis, error) in own_clock_error(&config, 80_000.0 / 3.0).iter().enumerate() {
            eprintln!("{mode:?} axis {axis}: {error:e}");
            assert!(*error < 1e-9, "{mode:?} axis {axis}: {error:e}");
        }
    }
}

/// The same at 3000 rpm, where a revolution of the cracked gear holds 333.33 samples and the
/// fast mode's table spans 3 of them (1000 samples, physics::transition): its output maps
/// between the model samples, shared by position in the mesh cycle as its transition maps are,
/// give what the direct run gives (the settling's 1002 samples put the table's end inside the
/// 1000 compared).
#[test]
fn commensurate_sensor_clock_on_a_table_over_several_revolutions() {
    let mut config = engine_config(SensorPreset::Iis3dwb, IntegratorMode::Fast);
    config.operating.driver_speed_rpm = 3000.0;
    let mut simulator = config.dynamics_simulator(config.constant_inputs()).unwrap();
    simulator.settle().unwrap();
    let table = simulator.table().expect("a table");
    assert_eq!((table.len(), table.periods()), (1000, 3));
    for (axis, error) in own_clock_error(&config, 80_000.0 / 3.0).iter().enumerate() {
        eprintln!("3000 rpm axis {axis}: {error:e}");
        assert!(*error < 1e-9, "axis {axis}: {error:e}");
    }
}

/// A clock that is no ratio of small numbers to the model's (80/3 kHz against a 21 kHz model:
/// 63/80) is interpolated (quintic Hermite on a 42 kHz grid): it matches direct sampling at its
/// own instants to the interpolation error documented in `sim` (2e-5 of a line at the 6.3 kHz
/// corner) plus the two grids' RK4 error.
#[test]
fn incommensurate_sensor_clock_matches_direct_sampling() {
    let mut config = engine_config(SensorPreset::Iis3dwb, IntegratorMode::Fast);
    config.simulation.sample_rate_hz = 21_000.0;
    for (axis, error) in own_clock_error(&config, 80_000.0 / 3.0).iter().enumerate() {
        eprintln!("axis {axis}: {error:e}");
        assert!(*error < 1e-4, "axis {axis}: {error:e}");
    }
    // The interpolation itself: halfway between two grid points of a 5 kHz sine.
    let w = std::f64::consts::TAU * 5000.0;
    let h = 1.0 / 40_000.0;
    let end = |t: f64| [(w * t).sin(), w * (w * t).cos(), -w * w * (w * t).sin()];
    let mid = quintic_hermite(end(0.0), end(h), h, 0.5);
    assert!((mid - (w * h / 2.0).sin()).abs() < (w * h).powi(6) / 46080.0 * 2.0);
}

/// The engine's sensor is fed what the filter passes on at its location: the ideal sensor
/// (no noise, no offsets) reads the mounted filtered acceleration.
#[test]
fn ideal_sensor_reads_its_input() {
    let block = engine_run(
        &engine_config(SensorPreset::Ideal, IntegratorMode::Fast),
        1000,
    );
    let side = GearSide::Driver.index();
    assert_eq!(block.sensors[side].len(), block.sensor_inputs[side].len());
    for (sample, input) in block.sensors[side].iter().zip(&block.sensor_inputs[side]) {
        // Default mounting: sensor x, y, z = model x, y, z.
        for (read, took) in sample.accel_mps2.iter().zip(input) {
            assert!((read - took).abs() <= 1e-12 * took.abs().max(1.0));
        }
    }
}

/// Two sensors with the same filter on the housing share its states; each still reads its own
/// location, exactly as a model with that sensor alone does.
#[test]
fn sensors_with_the_same_filter_share_states_and_read_their_own_location() {
    let filter = |location| SensorFilterParams {
        location,
        cutoff_hz: 11_000.0,
        order: 4,
        rates: true,
    };
    let mut both = DynamicsParams::with_housing();
    both.sensor_filters = vec![
        filter(SensorLocation::DriverBearing),
        filter(SensorLocation::DrivenBearing),
    ];
    let settings = at_rate(20_000.0, 16, IntegratorMode::Fast);
    let shared = run(&both, settings.clone(), 1.2e-3, 600);
    let alone_driven = run(
        &with_sensor_filter(SensorLocation::DrivenBearing, 11_000.0, 4),
        settings.clone(),
        1.2e-3,
        600,
    );
    let alone_driver = run(
        &with_sensor_filter(SensorLocation::DriverBearing, 11_000.0, 4),
        settings,
        1.2e-3,
        600,
    );
    assert_eq!(
        model(&both).state_len(),
        model(&with_sensor_filter(
            SensorLocation::DriverBearing,
            11_000.0,
            4
        ))
        .state_len()
    );
    for axis in 0..2 {
        let driven: Vec<f64> = shared
            .iter()
            .map(|s| s.sensor_filtered_accel[1][axis][0])
            .collect();
        let driver: Vec<f64> = shared
            .iter()
            .map(|s| s.sensor_filtered_accel[0][axis][0])
            .collect();
        assert!(relative_error(&driven, &sensor_axis(&alone_driven, axis, 0)) < 1e-12);
        assert!(relative_error(&driver, &sensor_axis(&alone_driver, axis, 0)) < 1e-12);
        assert!(
            relative_error(&driver, &driven) > 1e-3,
            "the locations differ"
        );
    }
}

/// Without rates the filter passes on the same filtered acceleration (and zero rates).
#[test]
fn the_value_does_not_depend_on_whether_rates_are_computed() {
    let with_rates = with_sensor_filter(SensorLocation::DrivenBearing, 6300.0, 4);
    let mut without = with_rates.clone();
    without.sensor_filters[0].rates = false;
    let settings = at_rate(20_000.0, 16, IntegratorMode::Fast);
    let a = run(&with_rates, settings.clone(), 1.2e-3, 400);
    let b = run(&without, settings, 1.2e-3, 400);
    for (x, y) in a.iter().zip(&b) {
        for axis in 0..2 {
            assert_eq!(
                x.sensor_filtered_accel[0][axis][0],
                y.sensor_filtered_accel[0][axis][0]
            );
            assert_eq!(y.sensor_filtered_accel[0][axis][1..], [0.0, 0.0]);
        }
    }
}
