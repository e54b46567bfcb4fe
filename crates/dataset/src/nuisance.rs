//! The nuisances of dataset runs (docs/design/nuisances.md): each run's nuisance seed, derived
//! from its run seed unless the spec fixes `nuisance.seed`, and the labels that record what
//! was drawn (the `nuisance_*` and `sensor_*` columns).

use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::GearSide;

use super::spec::DatasetSpec;
use super::sweep::RunPlan;

/// What a run's nuisances were: the realised fluctuation over the run and the sensors' drawn
/// installation.
#[derive(Debug, Clone, PartialEq)]
pub struct NuisanceLabels {
    /// The nuisance seed of the run.
    pub seed: u64,
    /// Mean of the speed deviation (drift + jitter) over the run, rpm: the operating point's
    /// shift.
    pub speed_mean_offset_rpm: f64,
    /// RMS of the drift over the run, rpm.
    pub speed_drift_rms_rpm: f64,
    /// RMS of the jitter over the run, rpm.
    pub speed_jitter_rms_rpm: f64,
    /// RMS of the load noise over the run, N m.
    pub load_noise_rms_nm: f64,
    /// Sum of the ripple amplitudes, N m.
    pub load_ripple_amplitude_nm: f64,
    /// Drawn gain of each sensor `[driver, driven]`.
    pub sensor_gain: [f64; 2],
    /// Drawn misalignment rotation vector of each sensor `[driver, driven]`, rad.
    pub sensor_misalignment_rad: [[f64; 3]; 2],
}

/// Whether the spec names any `nuisance.*` parameter (in `parameters` or any group's axes):
/// then every run's tables carry the nuisance columns, so that they share one schema.
pub fn spec_has_nuisances(spec: &DatasetSpec) -> bool {
    let is_nuisance = |name: &str| name.starts_with("nuisance.");
    spec.parameters.iter().any(|(name, _)| is_nuisance(name))
        || spec.groups.iter().any(|g| {
            g.grid.iter().any(|(axis, _)| is_nuisance(axis))
                || g.random.iter().any(|(axis, _)| is_nuisance(axis))
        })
}

/// Whether the spec fixes `nuisance.seed` (a parameter or an axis).
fn spec_fixes_nuisance_seed(spec: &DatasetSpec) -> bool {
    let seed = "nuisance.seed";
    spec.parameters.iter().any(|(name, _)| name == seed)
        || spec.groups.iter().any(|g| {
            g.grid.iter().any(|(axis, _)| axis == seed)
                || g.random.iter().any(|(axis, _)| axis == seed)
        })
}

/// Sets the run's nuisance seed: derived from its run seed (so runs differ and a rerun is
/// identical) unless the spec fixes it. The sensors' noise seed is another draw of the run's
/// stream, and the nuisances use other ChaCha8 streams, so the two stay independent.
pub fn seed_run(spec: &DatasetSpec, plan: &RunPlan, config: &mut GearboxConfig) {
    if !spec_fixes_nuisance_seed(spec) {
        // Below 2^63, so that the seed round-trips through the integer parameter.
        config.nuisance.seed = plan.run_seed >> 1;
    }
}

/// The labels of a run of `duration_s` with `config`'s nuisances.
pub fn labels(config: &GearboxConfig, duration_s: f64) -> NuisanceLabels {
    let nuisance = &config.nuisance;
    let fluctuation = nuisance.fluctuation();
    // Four points per cycle of the fastest band, at least 1 kHz: the RMS of a band-limited
    // signal is estimated without bias on any grid finer than its Nyquist rate.
    let fastest_hz = [
        nuisance.speed_drift.bandwidth_hz,
        nuisance.speed_jitter.bandwidth_hz,
        nuisance.load_noise.bandwidth_hz,
    ]
    .into_iter()
    .fold(0.0, f64::max);
    let rate_hz = (4.0 * fastest_hz).max(1000.0);
    let n = ((duration_s * rate_hz).round() as usize).max(1);
    let times = (0..n).map(|i| i as f64 / rate_hz);
    let rms = |f: &dyn Fn(f64) -> f64| {
        (times.clone().map(|t| f(t).powi(2)).sum::<f64>() / n as f64).sqrt()
    };
    let speed_rpm = config.operating.driver_speed_rpm;
    let load_nm = config.operating.load_torque_nm;
    let mean_offset = times
        .clone()
        .map(|t| fluctuation.speed_deviation_at(t))
        .sum::<f64>()
        / n as f64;
    let installations = [GearSide::Driver, GearSide::Driven].map(|s| nuisance.installation(s));
    NuisanceLabels {
        seed: nuisance.seed,
        speed_mean_offset_rpm: mean_offset * speed_rpm,
        speed_drift_rms_rpm: rms(&|t| fluctuation.speed_drift.value_at(t)) * speed_rpm,
        speed_jitter_rms_rpm: rms(&|t| fluctuation.speed_jitter.value_at(t)) * speed_rpm,
        load_noise_rms_nm: rms(&|t| fluctuation.load_noise.value_at(t)) * load_nm,
        load_ripple_amplitude_nm: fluctuation
            .load_ripple
            .iter()
            .map(|r| r.amplitude_fraction)
            .sum::<f64>()
            * load_nm,
        sensor_gain: installations.map(|i| i.gain),
        sensor_misalignment_rad: installations.map(|i| i.misalignment_rad),
    }
}
