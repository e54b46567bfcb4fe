//! The housing study (issue 9 item 7): the seed's claims re-checked on what a monitoring
//! accelerometer on the gearbox housing measures, with its noise.
//!
//! Pure, like [`super::reproduction`]. Each crack depth is one run of the engine
//! ([`gearbox_sim_core::sim::Gearbox`]) with the configured housing (`housing.*`, switched on
//! whatever `housing.enabled` says) and the configured driver sensor (preset, noise, seed), at
//! the driver bearing. The signal is that sensor's y axis (the line of action with the default
//! mounting), noise and ADC included; the gear body's point-sampled y acceleration of the same
//! run is the comparison (the paper's method, now with the gear riding on the housing).
//!
//! Per depth:
//! - RMS, kurtosis, FM4, NA4: mean, minimum and maximum over the engine's feature windows
//!   (`features.window_revolutions` revolutions of the cracked gear each); NA4 is the engine's,
//!   normalised by the run's mean residual variance (each depth is its own run, so a constant
//!   crack normalises by itself; a crack that grows in a run is normalised by the healthy
//!   windows before it and reads higher).
//! - Mesh-harmonic and sideband amplitudes: the spectrum of the first
//!   [`super::reproduction::ReproductionParams::duration_s`] of the record, exactly as the
//!   paper figures' spectra (2|X|/N, rectangular window, mean removed).
//! - One impulse per revolution: the time-synchronous average (TSA) of the housing signal over
//!   the cracked gear's revolutions (one TSA point per sensor sample of a revolution), its
//!   residual (TSA minus its mean, shaft orders 1..=3 and the mesh harmonics, as for NA4) and,
//!   in every single revolution, the residual of that revolution (its samples minus the TSA's
//!   regular part). The angle of the largest |residual| is compared with the cracked tooth's
//!   meshing window: from half a mesh period before its pair enters contact to one mesh period
//!   after it leaves (the housing's response rings on after the pair's passage).
//! - A long healthy run ([`HousingStudyParams::healthy_run_s`]) for the window-to-window spread
//!   of FM4 and NA4 that the sensor noise gives, and thresholds proposed from it.

use serde::Serialize;

use super::reproduction::{
    ReproductionError, SignalIndicators, cracked_gear_frequency_hz, indicators, mean_removed,
};
use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::{GearSide, SensorLocation};
use gearbox_sim_core::signal::spectrum::{AmplitudeSpectrum, SpectralWindow, SpectrumAnalyzer};
use gearbox_sim_core::signal::tsa::{decompose, time_synchronous_average};
use gearbox_sim_core::signal::{FeatureSet, SignalError};
use gearbox_sim_core::sim::{Block, Gearbox, ModelOutputs};

/// Shaft orders of the cracked gear counted as regular in the TSA residual (as the engine's
/// features do: `FeatureConfig::tsa_shaft_harmonic_orders`).
pub const RESIDUAL_SHAFT_ORDERS: usize = 3;

/// Condition-indicator thresholds of a monitor (the node's `diagnostics.*`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IndicatorThresholds {
    /// FM4 for WARN.
    pub fm4_warn: f64,
    /// FM4 for ERROR.
    pub fm4_error: f64,
    /// NA4 for WARN.
    pub na4_warn: f64,
    /// NA4 for ERROR.
    pub na4_error: f64,
}

/// Settings of the housing study.
#[derive(Debug, Clone, PartialEq)]
pub struct HousingStudyParams {
    /// Feature windows per crack depth (default: 4, i.e. 3.2 s at the defaults).
    pub windows: usize,
    /// Length of the healthy run whose windows give the spread of FM4 and NA4, s; 0 skips it
    /// (default: 60).
    pub healthy_run_s: f64,
    /// Depth at which the proposed WARN thresholds are set, m (default: 1e-3).
    pub warn_depth_m: f64,
    /// Depth at which the proposed ERROR thresholds are set, m (default: 2e-3).
    pub error_depth_m: f64,
    /// The monitor's thresholds to check on the housing signal (the node's defaults, passed in
    /// by the caller: this crate does not depend on the node's), if any (default: none).
    pub node_thresholds: Option<IndicatorThresholds>,
}

impl Default for HousingStudyParams {
    fn default() -> Self {
        Self {
            windows: 4,
            healthy_run_s: 60.0,
            warn_depth_m: 1e-3,
            error_depth_m: 2e-3,
            node_thresholds: None,
        }
    }
}

/// Mean, minimum and maximum of one indicator over feature windows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowStats {
    /// Mean over the windows.
    pub mean: f64,
    /// Smallest window value.
    pub min: f64,
    /// Largest window value.
    pub max: f64,
}

impl WindowStats {
    fn of(values: impl Iterator<Item = f64> + Clone) -> Self {
        let count = values.clone().count().max(1) as f64;
        Self {
            mean: values.clone().sum::<f64>() / count,
            min: values.clone().fold(f64::INFINITY, f64::min),
            max: values.fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// The impulse-per-revolution measure of one depth (angles in degrees of the cracked gear,
/// 0 = the TSA's first point).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImpulseMeasure {
    /// TSA points (= sensor samples) per revolution.
    pub points_per_revolution: usize,
    /// Whole revolutions in the record.
    pub revolutions: usize,
    /// Where the cracked tooth's pair enters contact.
    pub cracked_entry_deg: f64,
    /// Where it leaves contact.
    pub cracked_exit_deg: f64,
    /// Angle of the largest |residual| of the TSA.
    pub tsa_peak_deg: f64,
    /// That peak over the RMS of the TSA residual.
    pub tsa_peak_over_residual_rms: f64,
    /// Whether it lies in the cracked tooth's meshing window.
    pub tsa_peak_in_window: bool,
    /// Revolutions whose largest |residual| lies in the window.
    pub revolutions_peak_in_window: usize,
    /// Share of the window in a revolution: the fraction a peak at a random angle would hit.
    pub window_fraction: f64,
}

/// The housing results of one crack depth.
#[derive(Debug, Clone, PartialEq)]
pub struct HousingDepth {
    /// Crack depth, m.
    pub depth_m: f64,
    /// Sensor output rate, Hz.
    pub sample_rate_hz: f64,
    /// Housing sensor y over the spectrum record: RMS, kurtosis, lines (m/s^2).
    pub housing: SignalIndicators,
    /// Gear body (driver) point-sampled y acceleration of the same run, same record.
    pub gear_body: SignalIndicators,
    /// Spectrum of the housing sensor's y.
    pub housing_spectrum: AmplitudeSpectrum,
    /// Spectrum of the gear body's y acceleration.
    pub gear_body_spectrum: AmplitudeSpectrum,
    /// Feature windows completed.
    pub windows: usize,
    /// RMS of the windows (m/s^2).
    pub rms: WindowStats,
    /// Kurtosis of the windows.
    pub kurtosis: WindowStats,
    /// FM4 of the windows.
    pub fm4: WindowStats,
    /// NA4 of the windows.
    pub na4: WindowStats,
    /// Impulse per revolution.
    pub impulse: ImpulseMeasure,
}

/// FM4 and NA4 over the windows of the long healthy run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HealthySpread {
    /// Simulated time after settling, s.
    pub duration_s: f64,
    /// Windows completed.
    pub windows: usize,
    /// FM4 of the windows.
    pub fm4: WindowStats,
    /// NA4 of the windows.
    pub na4: WindowStats,
}

/// Proposed thresholds for one indicator and how they were set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProposedThreshold {
    /// WARN value.
    pub warn: f64,
    /// ERROR value.
    pub error: f64,
    /// Largest value of any healthy window (the long run and the healthy depth).
    pub healthy_max: f64,
    /// Mean at the WARN depth (interpolated between the simulated depths).
    pub mean_at_warn_depth: f64,
    /// Mean at the ERROR depth.
    pub mean_at_error_depth: f64,
    /// Shallowest depth whose mean reaches `warn` (interpolated), mm; None if none does.
    pub warn_from_mm: Option<f64>,
    /// Shallowest depth whose mean reaches `error`, mm.
    pub error_from_mm: Option<f64>,
    /// How the values were set, in words.
    pub rule: String,
}

/// The whole housing study.
#[derive(Debug, Clone)]
pub struct HousingStudy {
    /// Settings.
    pub params: HousingStudyParams,
    /// Sensor preset name.
    pub sensor: &'static str,
    /// One per simulated depth, ascending.
    pub depths: Vec<HousingDepth>,
    /// The long healthy run, unless skipped.
    pub healthy: Option<HealthySpread>,
    /// Proposed FM4 thresholds.
    pub fm4_proposed: ProposedThreshold,
    /// Proposed NA4 thresholds.
    pub na4_proposed: ProposedThreshold,
}

/// `config` with its crack at `depth_m`, the housing on and the driver sensor at the driver
/// bearing (the driven sensor off: it is not analysed).
pub fn housing_config_at(config: &GearboxConfig, depth_m: f64) -> GearboxConfig {
    let mut at = config.clone();
    at.crack.depth_m = depth_m;
    at.dynamics.housing.enabled = true;
    at.sensors.driver.enabled = true;
    at.sensors.driver.location = Some(SensorLocation::DriverBearing);
    at.sensors.driven.enabled = false;
    at
}

fn engine_error(depth_m: f64, e: impl std::fmt::Display) -> ReproductionError {
    ReproductionError::Engine {
        depth_m,
        message: e.to_string(),
    }
}

/// What one engine run gave: the sensor's y, the gear body's y at the sensor's instants, the
/// cracked gear's angle and contact flag there, and the feature windows.
struct Run {
    sensor_y: Vec<f64>,
    gear_body_y: Vec<f64>,
    cracked_angle_rad: Vec<f64>,
    cracked_in_contact: Vec<bool>,
    features: Vec<FeatureSet>,
    rate_hz: f64,
}

/// Runs the engine at `depth_m` until `samples` sensor samples and `windows` feature windows
/// are in.
fn run_engine(
    config: &GearboxConfig,
    depth_m: f64,
    samples: usize,
    windows: usize,
) -> Result<Run, ReproductionError> {
    let at = housing_config_at(config, depth_m);
    let err = |e: gearbox_sim_core::sim::SimError| engine_error(depth_m, e);
    let mut gearbox =
        Gearbox::with_outputs(&at, at.constant_inputs(), ModelOutputs::GroundTruth).map_err(err)?;
    let rate_hz = gearbox
        .sensor_rate_hz(GearSide::Driver)
        .ok_or_else(|| engine_error(depth_m, "the driver sensor is not fitted"))?;
    let per_sensor = gearbox.model_rate_hz() / rate_hz;
    if (per_sensor - per_sensor.round()).abs() > 1e-9 || per_sensor < 0.5 {
        return Err(ReproductionError::Invalid {
            field: "sensor.driver.preset",
            value: format!("{rate_hz} Hz"),
            reason: format!(
                "the housing study needs a sensor rate that divides the model rate {} Hz",
                gearbox.model_rate_hz()
            ),
        });
    }
    let per_sensor = per_sensor.round() as usize;
    let cracked = at.crack.gear;
    let mut run = Run {
        sensor_y: Vec::with_capacity(samples),
        gear_body_y: Vec::with_capacity(samples),
        cracked_angle_rad: Vec::with_capacity(samples),
        cracked_in_contact: Vec::with_capacity(samples),
        features: Vec::new(),
        rate_hz,
    };
    let mut block = Block::default();
    let chunk = (rate_hz * 0.2).round() as usize * per_sensor;
    let mut model_index = 0usize;
    while run.sensor_y.len() < samples || run.features.len() < windows {
        block.clear();
        gearbox.advance(chunk, &mut block).map_err(err)?;
        for s in &block.sensors[GearSide::Driver.index()] {
            run.sensor_y.push(s.accel_mps2[1]);
        }
        for m in &block.model {
            if model_index.is_multiple_of(per_sensor) {
                run.gear_body_y.push(m.driver_accel_mps2[1]);
                run.cracked_angle_rad.push(match cracked {
                    GearSide::Driver => m.driver_angle_rad,
                    GearSide::Driven => m.driven_angle_rad,
                });
                run.cracked_in_contact.push(m.cracked_pair_in_contact);
            }
            model_index += 1;
        }
        run.features.extend(
            block
                .features
                .drain(..)
                .filter(|(side, _)| *side == GearSide::Driver)
                .map(|(_, f)| f),
        );
    }
    let n = run
        .sensor_y
        .len()
        .min(run.gear_body_y.len())
        .min(run.cracked_angle_rad.len());
    run.sensor_y.truncate(n);
    run.gear_body_y.truncate(n);
    run.cracked_angle_rad.truncate(n);
    run.cracked_in_contact.truncate(n);
    run.features.truncate(windows);
    Ok(run)
}

/// Whether TSA point `j` lies in the circular window `[from, from + len)` of `period` points.
fn in_window(j: usize, from: usize, len: usize, period: usize) -> bool {
    (j + period - from) % period < len
}

/// The impulse-per-revolution measure of `run` (see the module docs).
fn impulse_measure(
    run: &Run,
    teeth: usize,
    points: usize,
    mesh_points: f64,
    depth_m: f64,
) -> Result<ImpulseMeasure, ReproductionError> {
    let signal = |source| ReproductionError::Signal { depth_m, source };
    let revolutions = run.sensor_y.len() / points;
    let len = revolutions * points;
    let tsa = time_synchronous_average(&run.sensor_y[..len], &run.cracked_angle_rad[..len], points)
        .map_err(signal)?;
    let mut analyzer = SpectrumAnalyzer::new();
    let parts =
        decompose(&tsa.average, teeth, RESIDUAL_SHAFT_ORDERS, &mut analyzer).map_err(signal)?;
    // The cracked pair's first entry and exit in the record, as TSA points.
    let theta0 = run.cracked_angle_rad[0];
    let point_of = |i: usize| -> usize {
        let turns = (run.cracked_angle_rad[i] - theta0) / std::f64::consts::TAU;
        ((turns - turns.floor()) * points as f64).round() as usize % points
    };
    let entry = (1..len)
        .find(|&i| run.cracked_in_contact[i] && !run.cracked_in_contact[i - 1])
        .ok_or_else(|| engine_error(depth_m, "the cracked pair never entered contact"))?;
    let exit = (entry..len)
        .find(|&i| !run.cracked_in_contact[i])
        .unwrap_or(len - 1);
    let (entry_point, exit_point) = (point_of(entry), point_of(exit));
    let before = (0.5 * mesh_points).round() as usize;
    let after = mesh_points.round() as usize;
    let from = (entry_point + points - before) % points;
    let contact = (exit_point + points - entry_point) % points;
    let window_len = before + contact + after;
    let argmax = |x: &[f64]| -> (usize, f64) {
        x.iter().enumerate().fold(
            (0, 0.0),
            |best, (j, v)| if v.abs() > best.1 { (j, v.abs()) } else { best },
        )
    };
    let (tsa_peak, tsa_peak_value) = argmax(&parts.residual);
    let residual_rms = gearbox_sim_core::signal::stats::rms(&parts.residual);
    // The TSA's regular part: what a revolution shares with every other one, but its residual.
    let regular: Vec<f64> = tsa
        .average
        .iter()
        .zip(&parts.residual)
        .map(|(t, r)| t - r)
        .collect();
    let mut hits = 0;
    let mut per_revolution = vec![0.0; points];
    for r in 0..revolutions {
        // Sample i of the record is at the cracked gear's angle theta0 + 2 pi i / points (the
        // speed is constant; the TSA resamples by angle, the difference is the vibration's).
        for (j, value) in per_revolution.iter_mut().enumerate() {
            *value = run.sensor_y[r * points + j] - regular[j];
        }
        if in_window(argmax(&per_revolution).0, from, window_len, points) {
            hits += 1;
        }
    }
    let degrees = |p: usize| 360.0 * p as f64 / points as f64;
    Ok(ImpulseMeasure {
        points_per_revolution: points,
        revolutions,
        cracked_entry_deg: degrees(entry_point),
        cracked_exit_deg: degrees(exit_point),
        tsa_peak_deg: degrees(tsa_peak),
        tsa_peak_over_residual_rms: tsa_peak_value / residual_rms,
        tsa_peak_in_window: in_window(tsa_peak, from, window_len, points),
        revolutions_peak_in_window: hits,
        window_fraction: window_len as f64 / points as f64,
    })
}

fn spectrum(
    samples: &[f64],
    fs: f64,
    depth_m: f64,
) -> Result<AmplitudeSpectrum, ReproductionError> {
    SpectrumAnalyzer::new()
        .amplitude_spectrum(&mean_removed(samples), fs, SpectralWindow::Rectangular)
        .map_err(|source| ReproductionError::Signal { depth_m, source })
}

/// The housing results of `config` at crack depth `depth_m`.
pub fn housing_depth(
    config: &GearboxConfig,
    depth_m: f64,
    study: &super::reproduction::ReproductionParams,
    params: &HousingStudyParams,
) -> Result<HousingDepth, ReproductionError> {
    let shaft_hz = cracked_gear_frequency_hz(config);
    let mesh_hz = config.operating.mesh_frequency_hz(&config.gears);
    let window_s = f64::from(config.features.window_revolutions) / shaft_hz;
    let rate_guess = config.sensors.driver.accelerometer_config().output_rate_hz;
    let record_s = study.duration_s.max(params.windows as f64 * window_s);
    let run = run_engine(
        config,
        depth_m,
        (record_s * rate_guess).round() as usize,
        params.windows,
    )?;
    let fs = run.rate_hz;
    let spectrum_len = (study.duration_s * fs).round() as usize;
    let points = (fs / shaft_hz).round() as usize;
    if spectrum_len > run.sensor_y.len() || (fs / shaft_hz - points as f64).abs() > 1e-6 {
        return Err(ReproductionError::Invalid {
            field: "duration_s",
            value: format!("{} s at {fs} Hz", study.duration_s),
            reason: "the housing study needs whole sensor samples per revolution and per record"
                .into(),
        });
    }
    let housing_spectrum = spectrum(&run.sensor_y[..spectrum_len], fs, depth_m)?;
    let gear_body_spectrum = spectrum(&run.gear_body_y[..spectrum_len], fs, depth_m)?;
    let signal = |source: SignalError| ReproductionError::Signal { depth_m, source };
    let housing = indicators(
        &run.sensor_y[..spectrum_len],
        &housing_spectrum,
        mesh_hz,
        shaft_hz,
        study,
    )
    .map_err(signal)?;
    let gear_body = indicators(
        &run.gear_body_y[..spectrum_len],
        &gear_body_spectrum,
        mesh_hz,
        shaft_hz,
        study,
    )
    .map_err(signal)?;
    let teeth = config.gears.teeth(config.crack.gear) as usize;
    let impulse = impulse_measure(&run, teeth, points, points as f64 / teeth as f64, depth_m)?;
    let f = &run.features;
    Ok(HousingDepth {
        depth_m,
        sample_rate_hz: fs,
        housing,
        gear_body,
        housing_spectrum,
        gear_body_spectrum,
        windows: f.len(),
        rms: WindowStats::of(f.iter().map(|w| w.rms)),
        kurtosis: WindowStats::of(f.iter().map(|w| w.kurtosis)),
        fm4: WindowStats::of(f.iter().map(|w| w.fm4)),
        na4: WindowStats::of(f.iter().map(|w| w.na4)),
        impulse,
    })
}

/// FM4 and NA4 over the windows of a healthy run of `duration_s`.
pub fn healthy_spread(
    config: &GearboxConfig,
    duration_s: f64,
) -> Result<HealthySpread, ReproductionError> {
    let shaft_hz = cracked_gear_frequency_hz(config);
    let window_s = f64::from(config.features.window_revolutions) / shaft_hz;
    let windows = (duration_s / window_s + 1e-9).floor() as usize;
    let run = run_engine(config, 0.0, 0, windows.max(1))?;
    let f = &run.features;
    Ok(HealthySpread {
        duration_s: f.len() as f64 * window_s,
        windows: f.len(),
        fm4: WindowStats::of(f.iter().map(|w| w.fm4)),
        na4: WindowStats::of(f.iter().map(|w| w.na4)),
    })
}

/// `y` at `x` by linear interpolation over ascending `xs` (clamped at the ends).
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    match xs.iter().position(|&v| v >= x) {
        Some(0) => ys[0],
        Some(i) => {
            let w = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
            ys[i - 1] + w * (ys[i] - ys[i - 1])
        }
        None => ys.last().copied().unwrap_or(f64::NAN),
    }
}

/// Shallowest depth (mm, interpolated) from which `ys` stays at or above `level`.
pub fn reaches_from_mm(xs_mm: &[f64], ys: &[f64], level: f64) -> Option<f64> {
    let last_below = ys.iter().rposition(|&y| y < level);
    match last_below {
        None => xs_mm.first().copied(),
        Some(i) if i + 1 < ys.len() => {
            let w = (level - ys[i]) / (ys[i + 1] - ys[i]);
            Some(xs_mm[i] + w * (xs_mm[i + 1] - xs_mm[i]))
        }
        Some(_) => None,
    }
}

/// Margin above the largest healthy window that a WARN threshold keeps.
pub const HEALTHY_MARGIN: f64 = 1.10;

/// The level an alarm set at `depth_mm` can have so that every deeper depth keeps it: the
/// mean there (interpolated), or a smaller mean at a deeper depth (an indicator that dips again
/// would otherwise drop the alarm back).
fn sustained_level(depths_mm: &[f64], means: &[f64], depth_mm: f64) -> f64 {
    depths_mm
        .iter()
        .zip(means)
        .filter(|(d, _)| **d > depth_mm)
        .map(|(_, m)| *m)
        .fold(interpolate(depths_mm, means, depth_mm), f64::min)
}

/// Thresholds for one indicator: WARN at the mean of the WARN depth, ERROR at the mean of the
/// ERROR depth, each lowered to the smallest mean deeper than its depth (so the level, once
/// reached, holds as the crack grows), WARN never below [`HEALTHY_MARGIN`] x the largest
/// healthy window and ERROR never below WARN.
fn propose(
    depths_mm: &[f64],
    means: &[f64],
    healthy_max: f64,
    params: &HousingStudyParams,
) -> ProposedThreshold {
    let (warn_mm, error_mm) = (params.warn_depth_m * 1e3, params.error_depth_m * 1e3);
    let at_warn = interpolate(depths_mm, means, warn_mm);
    let at_error = interpolate(depths_mm, means, error_mm);
    let warn_level = sustained_level(depths_mm, means, warn_mm);
    let error_level = sustained_level(depths_mm, means, error_mm);
    let floor = HEALTHY_MARGIN * healthy_max;
    let mut rule = format!(
        "WARN = smallest mean from {warn_mm} mm on ({warn_level:.4}; at {warn_mm} mm {at_warn:.4}); ERROR = smallest mean from {error_mm} mm on ({error_level:.4}; at {error_mm} mm {at_error:.4})"
    );
    let warn = if warn_level >= floor {
        warn_level
    } else {
        rule.push_str(&format!(
            "; raised to {HEALTHY_MARGIN} x the largest healthy window ({healthy_max:.4})"
        ));
        floor
    };
    let error = error_level.max(warn);
    ProposedThreshold {
        warn,
        error,
        healthy_max,
        mean_at_warn_depth: at_warn,
        mean_at_error_depth: at_error,
        warn_from_mm: reaches_from_mm(depths_mm, means, warn),
        error_from_mm: reaches_from_mm(depths_mm, means, error),
        rule,
    }
}

/// Runs the housing study at `depths_m` (ascending), the depths and the healthy run in
/// parallel on `threads` workers.
pub fn housing_study(
    config: &GearboxConfig,
    depths_m: &[f64],
    study: &super::reproduction::ReproductionParams,
    params: &HousingStudyParams,
) -> Result<HousingStudy, ReproductionError> {
    if params.windows == 0 {
        return Err(ReproductionError::Invalid {
            field: "housing_windows",
            value: "0".into(),
            reason: "give at least one feature window per depth".into(),
        });
    }
    if !(params.healthy_run_s.is_finite() && params.healthy_run_s >= 0.0) {
        return Err(ReproductionError::Invalid {
            field: "healthy_run_s",
            value: format!("{}", params.healthy_run_s),
            reason: "must be a finite non-negative time".into(),
        });
    }
    let threads = gearbox_sim_core::parallel::worker_count(study.threads);
    let jobs = depths_m.len() + usize::from(params.healthy_run_s > 0.0);
    // The long healthy run goes first: it is the longest job.
    let results = gearbox_sim_core::parallel::try_map(jobs, threads, |i| {
        if params.healthy_run_s > 0.0 && i == 0 {
            healthy_spread(config, params.healthy_run_s).map(|h| (None, Some(h)))
        } else {
            let d = depths_m[i - usize::from(params.healthy_run_s > 0.0)];
            housing_depth(config, d, study, params).map(|r| (Some(r), None))
        }
    })?;
    let mut depths = Vec::new();
    let mut healthy = None;
    for (d, h) in results {
        depths.extend(d);
        healthy = healthy.or(h);
    }
    let depths_mm: Vec<f64> = depths.iter().map(|d| d.depth_m * 1e3).collect();
    let healthy_max = |pick: fn(&HousingDepth) -> WindowStats, long: Option<f64>| {
        depths
            .iter()
            .filter(|d| d.depth_m == 0.0)
            .map(|d| pick(d).max)
            .chain(long)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let fm4_means: Vec<f64> = depths.iter().map(|d| d.fm4.mean).collect();
    let na4_means: Vec<f64> = depths.iter().map(|d| d.na4.mean).collect();
    let fm4_proposed = propose(
        &depths_mm,
        &fm4_means,
        healthy_max(|d| d.fm4, healthy.as_ref().map(|h| h.fm4.max)),
        params,
    );
    let na4_proposed = propose(
        &depths_mm,
        &na4_means,
        healthy_max(|d| d.na4, healthy.as_ref().map(|h| h.na4.max)),
        params,
    );
    Ok(HousingStudy {
        params: params.clone(),
        sensor: config.sensors.driver.preset.name(),
        depths,
        healthy,
        fm4_proposed,
        na4_proposed,
    })
}

impl HousingStudy {
    /// Index of the depth nearest `depth_m`.
    pub fn index_of(&self, depth_m: f64) -> usize {
        self.depths
            .iter()
            .enumerate()
            .min_by(|a, b| {
                (a.1.depth_m - depth_m)
                    .abs()
                    .total_cmp(&(b.1.depth_m - depth_m).abs())
            })
            .map_or(0, |(i, _)| i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circular_windows_wrap() {
        assert!(in_window(498, 495, 10, 500));
        assert!(in_window(3, 495, 10, 500));
        assert!(!in_window(5, 495, 10, 500));
        assert!(!in_window(494, 495, 10, 500));
    }

    #[test]
    fn reaching_depth_is_interpolated_after_the_last_dip() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [1.0, 3.0, 2.0, 4.0];
        // 2.5 is reached at 0.75 mm first but left again at 2 mm: it holds from 2.25 mm.
        assert_eq!(reaches_from_mm(&x, &y, 2.5), Some(2.25));
        assert_eq!(reaches_from_mm(&x, &y, 0.5), Some(0.0));
        assert_eq!(reaches_from_mm(&x, &y, 5.0), None);
        assert!((interpolate(&x, &y, 2.5) - 3.0).abs() < 1e-12);
    }
}
