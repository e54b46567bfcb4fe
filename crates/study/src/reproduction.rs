//! The seed paper's numerical study (Nguyen et al. 2025, Sections 3.1-3.2, Figures 7-14)
//! regenerated with the corrected model, and its qualitative claims checked by computation.
//!
//! Pure: this module takes a validated [`GearboxConfig`] and [`ReproductionParams`] and returns
//! numbers; drawing and writing files is the `reproduce` command's business.
//!
//! Conventions:
//! - Driver angle 0 is the instant the cracked tooth's pair enters contact (as in the
//!   `stiffness` command); negative angles are the mesh cycles before it.
//! - Time `t = 0` is the first sample after the settling time (`simulation.settling_time_s`,
//!   0.2 s by default), so the paper's window 0.2-0.3 s is `t` in 0-0.1 s here.
//! - Response = the driver's ("pinion's") y displacement (m) and y acceleration (m/s^2), y along
//!   the line of action. RMS and kurtosis are the seed's Eq. 19-20 (mean removed; kurtosis not
//!   excess). Spectra: one-sided amplitude 2|X_k|/N of the mean-removed record, rectangular
//!   window over the whole record (a whole number of cracked-gear revolutions, so the lines
//!   n f_mesh + k f_shaft fall on bins).
//! - Every depth is an independent deterministic run; running them on several threads changes
//!   nothing in the results.

use serde::Serialize;

pub use super::claims::Claim;
use super::housing::{HousingStudy, HousingStudyParams, housing_study};

use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::compliance::GaussRule;
use gearbox_sim_core::physics::{GearSide, MeshStiffness, PhysicsError, Quadrature};
use gearbox_sim_core::signal::SignalError;
use gearbox_sim_core::signal::spectrum::{AmplitudeSpectrum, SpectralWindow, SpectrumAnalyzer};
use gearbox_sim_core::signal::stats::CentralMoments;

/// Settings of the reproduction study.
#[derive(Debug, Clone, PartialEq)]
pub struct ReproductionParams {
    /// Crack depths of the paper's Figures 7-10, in m
    /// (default: 0, 0.4, 0.8, 1.2, 1.6, 2.0 mm).
    pub paper_depths_m: Vec<f64>,
    /// The finer depth grid of the trend study (Figures 9 and 14), in m; the paper's depths are
    /// added to it (default: 0 to 2.8 mm every 0.1 mm).
    pub trend_depths_m: Vec<f64>,
    /// Crack depth whose spectrum is compared with the healthy one (Figures 12-13), in m
    /// (default: 1.2e-3, the paper's Fig. 12).
    pub spectrum_depth_m: f64,
    /// Length of each analysed record after the settling time, in s; must hold a whole number
    /// of revolutions of the cracked gear (default: 0.8, 32 revolutions, 1.25 Hz bins).
    pub duration_s: f64,
    /// Driver-angle step of the stiffness curves, in degrees (default: 0.05).
    pub stiffness_step_deg: f64,
    /// Length of the time-response window of Figure 10, in s (default: 0.1, the paper's
    /// 0.2-0.3 s).
    pub time_window_s: f64,
    /// Mesh harmonics whose amplitudes are reported (default: 3).
    pub harmonics: usize,
    /// Sideband orders k = 1..=orders counted on each side of each harmonic (default: 3).
    pub sideband_orders: usize,
    /// Worker threads for the dynamics runs; 0 = as many as the machine has (default: 0).
    pub threads: usize,
    /// The housing study run beside the paper's (default: its defaults); `None` skips it.
    pub housing: Option<HousingStudyParams>,
}

impl Default for ReproductionParams {
    fn default() -> Self {
        Self {
            paper_depths_m: PAPER_DEPTHS_MM.iter().map(|d| d * 1e-3).collect(),
            trend_depths_m: (0..=28).map(|i| f64::from(i) * 0.1e-3).collect(),
            spectrum_depth_m: 1.2e-3,
            duration_s: 0.8,
            stiffness_step_deg: 0.05,
            time_window_s: 0.1,
            harmonics: 3,
            sideband_orders: 3,
            threads: 0,
            housing: Some(HousingStudyParams::default()),
        }
    }
}

/// The crack depths of the paper's Figures 7-10, in mm.
pub const PAPER_DEPTHS_MM: [f64; 6] = [0.0, 0.4, 0.8, 1.2, 1.6, 2.0];

/// Errors of the reproduction study.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReproductionError {
    /// A study setting is out of range.
    #[error("{field} = {value}: {reason}")]
    Invalid {
        /// The offending field of [`ReproductionParams`].
        field: &'static str,
        /// Its value, formatted.
        value: String,
        /// What it must satisfy.
        reason: String,
    },
    /// The physics rejected a depth or the configuration.
    #[error("crack depth {depth_m} m: {source}")]
    Physics {
        /// The depth being computed.
        depth_m: f64,
        /// The physics error.
        #[source]
        source: PhysicsError,
    },
    /// The engine (housing study) failed.
    #[error("crack depth {depth_m} m: {message}")]
    Engine {
        /// The depth being computed.
        depth_m: f64,
        /// The engine's error, formatted.
        message: String,
    },
    /// A spectrum could not be computed or read.
    #[error("crack depth {depth_m} m: {source}")]
    Signal {
        /// The depth being computed.
        depth_m: f64,
        /// The signal error.
        #[source]
        source: SignalError,
    },
}

fn invalid(field: &'static str, value: impl std::fmt::Debug, reason: &str) -> ReproductionError {
    ReproductionError::Invalid {
        field,
        value: format!("{value:?}"),
        reason: reason.to_owned(),
    }
}

impl ReproductionParams {
    /// Checks the settings against `config` (depth limits, whole revolutions in the record).
    pub fn validate(&self, config: &GearboxConfig) -> Result<(), ReproductionError> {
        let engine = MeshStiffness::new(
            &config.gears,
            &config.material,
            &config.crack.to_cracks(),
            Quadrature::default(),
        )
        .map_err(|source| ReproductionError::Physics {
            depth_m: config.crack.depth_m,
            source,
        })?;
        let limit_m = engine.severed_depth_limit_m(config.crack.gear, config.crack.angle_deg);
        let check_depths = |field: &'static str, depths: &[f64]| {
            if depths.is_empty() {
                return Err(invalid(field, depths, "give at least one depth"));
            }
            if let Some(bad) = depths
                .iter()
                .find(|d| !(d.is_finite() && **d >= 0.0 && **d < limit_m))
            {
                return Err(invalid(
                    field,
                    bad,
                    &format!(
                        "every depth must be in [0, {limit_m:.6}) m (beyond, the crack severs the tooth at {} deg)",
                        config.crack.angle_deg
                    ),
                ));
            }
            Ok(())
        };
        check_depths("paper_depths_m", &self.paper_depths_m)?;
        check_depths("trend_depths_m", &self.trend_depths_m)?;
        check_depths("spectrum_depth_m", &[self.spectrum_depth_m])?;
        if self.spectrum_depth_m == 0.0 {
            return Err(invalid(
                "spectrum_depth_m",
                self.spectrum_depth_m,
                "must be a cracked depth (> 0): it is compared with the healthy spectrum",
            ));
        }
        let shaft_hz = cracked_gear_frequency_hz(config);
        let revolutions = self.duration_s * shaft_hz;
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 100.0) {
            return Err(invalid(
                "duration_s",
                self.duration_s,
                "must be in (0, 100] s",
            ));
        }
        if revolutions < 1.0 - 1e-9 || (revolutions - revolutions.round()).abs() > 1e-6 {
            return Err(invalid(
                "duration_s",
                self.duration_s,
                &format!(
                    "must hold a whole number of revolutions of the cracked gear ({:.6} s each) so that the spectral lines fall on bins",
                    1.0 / shaft_hz
                ),
            ));
        }
        let samples = self.duration_s * config.simulation.sample_rate_hz;
        if (samples - samples.round()).abs() > 1e-6 {
            return Err(invalid(
                "duration_s",
                self.duration_s,
                "must hold a whole number of output samples",
            ));
        }
        if !(self.stiffness_step_deg.is_finite()
            && self.stiffness_step_deg >= 1e-3
            && self.stiffness_step_deg <= 1.0)
        {
            return Err(invalid(
                "stiffness_step_deg",
                self.stiffness_step_deg,
                "must be in [0.001, 1] deg",
            ));
        }
        if !(self.time_window_s.is_finite() && self.time_window_s > 0.0) {
            return Err(invalid(
                "time_window_s",
                self.time_window_s,
                "must be positive",
            ));
        }
        let top_hz = (self.harmonics as f64 + 0.5)
            * config.operating.mesh_frequency_hz(&config.gears)
            + self.sideband_orders as f64 * shaft_hz;
        if self.harmonics == 0 || top_hz >= config.simulation.sample_rate_hz / 2.0 {
            return Err(invalid(
                "harmonics",
                self.harmonics,
                "must be at least 1 and its sidebands below the Nyquist frequency",
            ));
        }
        if self.sideband_orders == 0
            || self.sideband_orders as f64 * shaft_hz
                >= 0.5 * config.operating.mesh_frequency_hz(&config.gears)
        {
            return Err(invalid(
                "sideband_orders",
                self.sideband_orders,
                "must be at least 1 and stay within half a mesh frequency of the harmonic",
            ));
        }
        Ok(())
    }

    /// Every depth simulated: the trend grid, the paper's depths, 0 and the spectrum depth,
    /// sorted, duplicates (within 1 nm) removed.
    pub fn all_depths_m(&self) -> Vec<f64> {
        let mut all: Vec<f64> = self
            .trend_depths_m
            .iter()
            .chain(&self.paper_depths_m)
            .copied()
            .chain([0.0, self.spectrum_depth_m])
            .collect();
        all.sort_by(f64::total_cmp);
        all.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        all
    }
}

/// Rotation frequency of the cracked gear, Hz.
pub fn cracked_gear_frequency_hz(config: &GearboxConfig) -> f64 {
    let teeth = match config.crack.gear {
        GearSide::Driver => config.gears.driver_teeth,
        GearSide::Driven => config.gears.driven_teeth,
    };
    config.operating.mesh_frequency_hz(&config.gears) / f64::from(teeth)
}

/// The stiffness results of one crack depth.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthStiffness {
    /// Crack depth, m.
    pub depth_m: f64,
    /// Mean mesh stiffness over one revolution of the cracked gear, N/m.
    pub mean_mesh_n_per_m: f64,
    /// Mean stiffness of the cracked tooth's pair over its contact (its meshing period), N/m.
    pub cracked_pair_mean_n_per_m: f64,
    /// (driver angle deg, mesh stiffness N/m) over one revolution of the cracked gear from the
    /// cracked pair's entry; empty unless curves were asked for.
    pub revolution: Vec<(f64, f64)>,
    /// (driver angle deg, mesh stiffness N/m) around the cracked pair's passage: from half a
    /// mesh cycle before its entry to half a mesh cycle after its exit.
    pub passage: Vec<(f64, f64)>,
    /// (driver angle deg, cracked pair stiffness N/m) over the pair's contact.
    pub cracked_pair: Vec<(f64, f64)>,
}

/// Driver angle over which one pair stays in contact (contact ratio x mesh angle), deg.
pub fn pair_contact_angle_deg(engine: &MeshStiffness) -> f64 {
    let g = engine.geometry();
    ((g.contact_end_m - g.contact_start_m) / g.driver.base_radius_m).to_degrees()
}

/// `config` with its crack at `depth_m`, on the seed's model: the paper's Figures 7-14 are of
/// a gear pair whose bearings tie each gear to the ground (no housing) and of point samples of
/// the gear body (no band-limiting filter states), whatever the configuration says about the
/// housing and the band limit (`DynamicsParams::seed_model`; the other dynamics parameters stay
/// the configuration's). The housing study ([`super::housing`]) runs the configured housing.
pub fn config_at(config: &GearboxConfig, depth_m: f64) -> GearboxConfig {
    let mut at = config.clone();
    at.crack.depth_m = depth_m;
    at.dynamics.housing.enabled = false;
    at.dynamics.band_limit.enabled = false;
    at
}

/// The mesh-stiffness engine of `config` with its primary crack at `depth_m`.
pub fn engine_at(config: &GearboxConfig, depth_m: f64) -> Result<MeshStiffness, ReproductionError> {
    let at = config_at(config, depth_m);
    MeshStiffness::new(
        &at.gears,
        &at.material,
        &at.crack.to_cracks(),
        Quadrature::default(),
    )
    .map_err(|source| ReproductionError::Physics { depth_m, source })
}

/// Mean stiffness of the reference (cracked) pair over its whole contact, N/m: Gauss-Legendre
/// on 32 pieces of the path of contact (the stiffness has kinks where the load passes the
/// crack's end section, so one rule over the whole path would be less accurate).
pub fn cracked_pair_mean_n_per_m(engine: &MeshStiffness) -> f64 {
    let g = engine.geometry();
    let pair = engine.reference_pair_index();
    let rule = GaussRule::new(8);
    let pieces = 32;
    let (s0, s1) = (g.contact_start_m, g.contact_end_m);
    let width = (s1 - s0) / f64::from(pieces);
    let sum: f64 = (0..pieces)
        .map(|i| {
            let a = s0 + f64::from(i) * width;
            rule.integrate(a, a + width, |s| engine.pair_stiffness_n_per_m(pair, s))
        })
        .sum();
    sum / (s1 - s0)
}

/// Mesh stiffness at driver angles `angles_deg` (0 = the cracked pair's entry), N/m.
pub fn mesh_stiffness_at(engine: &MeshStiffness, angles_deg: &[f64]) -> Vec<(f64, f64)> {
    let start = engine.reference_pair_index() as f64 * engine.geometry().mesh_angle_rad();
    angles_deg
        .iter()
        .map(|&a| {
            (
                a,
                engine.contact_at(start + a.to_radians()).stiffness_n_per_m,
            )
        })
        .collect()
}

/// The stiffness results of `config` at crack depth `depth_m`; the curves are sampled at
/// `step_deg` when `curves` is set.
pub fn depth_stiffness(
    config: &GearboxConfig,
    depth_m: f64,
    step_deg: f64,
    curves: bool,
) -> Result<DepthStiffness, ReproductionError> {
    let engine = engine_at(config, depth_m)?;
    let (revolution, passage, cracked_pair) = if curves {
        let period_deg =
            engine.geometry().mesh_angle_rad().to_degrees() * engine.period_mesh_cycles() as f64;
        let angles = grid(0.0, period_deg, step_deg, false);
        let g = engine.geometry();
        let pair = engine.reference_pair_index();
        let contact_deg = pair_contact_angle_deg(&engine);
        let pair_curve = grid(0.0, contact_deg, step_deg, true)
            .into_iter()
            .map(|a| {
                // Right at the end of contact the pair is still loaded (closed interval here).
                let s = (g.contact_start_m + g.driver.base_radius_m * a.to_radians())
                    .min(g.contact_end_m);
                (a, engine.pair_stiffness_n_per_m(pair, s))
            })
            .collect();
        let half_cycle_deg = 0.5 * engine.geometry().mesh_angle_rad().to_degrees();
        let passage_angles = grid(
            -half_cycle_deg,
            contact_deg + half_cycle_deg,
            step_deg,
            true,
        );
        (
            mesh_stiffness_at(&engine, &angles),
            mesh_stiffness_at(&engine, &passage_angles),
            pair_curve,
        )
    } else {
        (Vec::new(), Vec::new(), Vec::new())
    };
    Ok(DepthStiffness {
        depth_m,
        mean_mesh_n_per_m: engine.mean_stiffness_n_per_m(),
        cracked_pair_mean_n_per_m: cracked_pair_mean_n_per_m(&engine),
        revolution,
        passage,
        cracked_pair,
    })
}

/// `from, from + step, ...` below `to` (or up to and including `to` when `inclusive`).
pub fn grid(from: f64, to: f64, step: f64, inclusive: bool) -> Vec<f64> {
    let span = (to - from) / step;
    let count = if inclusive {
        span.floor() as usize + 1
    } else {
        (span * (1.0 - 1e-12)).ceil() as usize
    };
    let mut points: Vec<f64> = (0..count).map(|i| from + i as f64 * step).collect();
    if inclusive && points.last().is_some_and(|&p| to - p > 1e-9 * step) {
        points.push(to);
    }
    points
}

/// RMS, kurtosis, mesh-harmonic and sideband amplitudes of one signal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignalIndicators {
    /// RMS (seed Eq. 19, mean removed), in the signal's unit.
    pub rms: f64,
    /// Kurtosis (seed Eq. 20 corrected; 1.5 for a sine, 3 for Gaussian noise).
    pub kurtosis: f64,
    /// Amplitudes at n f_mesh, n = 1..=harmonics.
    pub harmonics: Vec<f64>,
    /// Amplitudes at f_mesh - f_shaft and f_mesh + f_shaft (first-order sidebands of the
    /// fundamental).
    pub first_sidebands: [f64; 2],
    /// Sum of the sideband amplitudes at n f_mesh + k f_shaft, n = 1..=harmonics,
    /// k = +-1..=+-orders.
    pub sideband_sum: f64,
}

/// The dynamics results of one crack depth.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthResponse {
    /// Crack depth, m.
    pub depth_m: f64,
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Driver y displacement after the settling time, m.
    pub displacement_y_m: Vec<f64>,
    /// Driver y acceleration after the settling time, m/s^2.
    pub accel_y_mps2: Vec<f64>,
    /// Indicators of the displacement (m).
    pub displacement: SignalIndicators,
    /// Indicators of the acceleration (m/s^2).
    pub accel: SignalIndicators,
    /// Amplitude spectrum of the mean-removed displacement.
    pub displacement_spectrum: AmplitudeSpectrum,
    /// Amplitude spectrum of the mean-removed acceleration.
    pub accel_spectrum: AmplitudeSpectrum,
}

pub(super) fn indicators(
    samples: &[f64],
    spectrum: &AmplitudeSpectrum,
    mesh_hz: f64,
    shaft_hz: f64,
    params: &ReproductionParams,
) -> Result<SignalIndicators, SignalError> {
    let moments = CentralMoments::from_samples(samples);
    let sidebands = spectrum.sideband_amplitudes(
        mesh_hz,
        shaft_hz,
        params.harmonics,
        params.sideband_orders,
    )?;
    Ok(SignalIndicators {
        rms: moments.rms(),
        kurtosis: moments.kurtosis(),
        harmonics: spectrum.mesh_harmonic_amplitudes(mesh_hz, params.harmonics)?,
        first_sidebands: [
            spectrum.amplitude_at(mesh_hz - shaft_hz)?,
            spectrum.amplitude_at(mesh_hz + shaft_hz)?,
        ],
        sideband_sum: sidebands.iter().sum(),
    })
}

pub(super) fn mean_removed(samples: &[f64]) -> Vec<f64> {
    let mean = gearbox_sim_core::signal::stats::mean(samples);
    samples.iter().map(|x| x - mean).collect()
}

/// Simulates `config` at crack depth `depth_m` (constant inputs, settling from the config) and
/// analyses `samples` output samples.
pub fn depth_response(
    config: &GearboxConfig,
    depth_m: f64,
    samples: usize,
    params: &ReproductionParams,
) -> Result<DepthResponse, ReproductionError> {
    let at = config_at(config, depth_m);
    let physics = |source| ReproductionError::Physics { depth_m, source };
    let signal = |source| ReproductionError::Signal { depth_m, source };
    let mut sim = at
        .dynamics_simulator(at.constant_inputs())
        .map_err(physics)?;
    sim.settle().map_err(physics)?;
    let mut buffer = vec![gearbox_sim_core::physics::DynamicsSample::default(); samples];
    sim.fill(&mut buffer).map_err(physics)?;
    let displacement_y_m: Vec<f64> = buffer.iter().map(|s| s.driver_displacement_m[1]).collect();
    let accel_y_mps2: Vec<f64> = buffer.iter().map(|s| s.driver_accel_mps2[1]).collect();
    drop(buffer);
    let fs = at.simulation.sample_rate_hz;
    let mut analyzer = SpectrumAnalyzer::new();
    let displacement_spectrum = analyzer
        .amplitude_spectrum(
            &mean_removed(&displacement_y_m),
            fs,
            SpectralWindow::Rectangular,
        )
        .map_err(signal)?;
    let accel_spectrum = analyzer
        .amplitude_spectrum(
            &mean_removed(&accel_y_mps2),
            fs,
            SpectralWindow::Rectangular,
        )
        .map_err(signal)?;
    let mesh_hz = at.operating.mesh_frequency_hz(&at.gears);
    let shaft_hz = cracked_gear_frequency_hz(&at);
    Ok(DepthResponse {
        depth_m,
        sample_rate_hz: fs,
        displacement: indicators(
            &displacement_y_m,
            &displacement_spectrum,
            mesh_hz,
            shaft_hz,
            params,
        )
        .map_err(signal)?,
        accel: indicators(&accel_y_mps2, &accel_spectrum, mesh_hz, shaft_hz, params)
            .map_err(signal)?,
        displacement_y_m,
        accel_y_mps2,
        displacement_spectrum,
        accel_spectrum,
    })
}

/// Least-squares polynomial fit y ~ sum c_i x^i and its coefficient of determination.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolynomialFit {
    /// Coefficients c_0, c_1, ... (ascending powers).
    pub coefficients: Vec<f64>,
    /// R^2 = 1 - SS_res / SS_tot (1 for a perfect fit; NaN when y is constant).
    pub r_squared: f64,
}

impl PolynomialFit {
    /// Least-squares fit of degree `degree` (solved by SVD of the Vandermonde matrix). Needs
    /// more points than the degree; returns `None` otherwise.
    pub fn fit(x: &[f64], y: &[f64], degree: usize) -> Option<Self> {
        if x.len() != y.len() || x.len() <= degree {
            return None;
        }
        let a = nalgebra::DMatrix::from_fn(x.len(), degree + 1, |r, c| x[r].powi(c as i32));
        let b = nalgebra::DVector::from_column_slice(y);
        let solution = a.clone().svd(true, true).solve(&b, 1e-14).ok()?;
        let coefficients: Vec<f64> = solution.iter().copied().collect();
        let fit = Self {
            coefficients,
            r_squared: f64::NAN,
        };
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        let ss_tot: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
        let ss_res: f64 = x
            .iter()
            .zip(y)
            .map(|(&xi, &yi)| (yi - fit.value_at(xi)).powi(2))
            .sum();
        Some(Self {
            r_squared: 1.0 - ss_res / ss_tot,
            ..fit
        })
    }

    /// The fitted polynomial at `x`.
    pub fn value_at(&self, x: f64) -> f64 {
        self.coefficients
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * x + c)
    }
}

/// The whole study.
#[derive(Debug, Clone)]
pub struct Reproduction {
    /// The settings used.
    pub params: ReproductionParams,
    /// Mesh frequency, Hz.
    pub mesh_frequency_hz: f64,
    /// Rotation frequency of the cracked gear, Hz.
    pub shaft_frequency_hz: f64,
    /// Driver angle of one pair's contact, deg.
    pub pair_contact_deg: f64,
    /// Stiffness of every simulated depth (ascending); curves only at the paper's depths.
    pub stiffness: Vec<DepthStiffness>,
    /// Response of every simulated depth (ascending, same order as `stiffness`).
    pub responses: Vec<DepthResponse>,
    /// The housing study (issue 9 item 7), unless skipped.
    pub housing: Option<HousingStudy>,
    /// The paper's claims, checked (then the housing study's).
    pub claims: Vec<Claim>,
}

impl Reproduction {
    /// Index of the depth nearest `depth_m` among the simulated ones.
    pub fn index_of(&self, depth_m: f64) -> usize {
        self.stiffness
            .iter()
            .enumerate()
            .min_by(|a, b| {
                (a.1.depth_m - depth_m)
                    .abs()
                    .total_cmp(&(b.1.depth_m - depth_m).abs())
            })
            .map_or(0, |(i, _)| i)
    }

    /// Whether `depth_m` is one of the paper's depths.
    pub fn is_paper_depth(&self, depth_m: f64) -> bool {
        self.params
            .paper_depths_m
            .iter()
            .any(|d| (d - depth_m).abs() < 1e-9)
    }

    /// Reduction of the mean mesh stiffness (over a revolution) against the healthy pair, %.
    pub fn mesh_reduction_pct(&self, index: usize) -> f64 {
        let healthy = self.stiffness[self.index_of(0.0)].mean_mesh_n_per_m;
        100.0 * (1.0 - self.stiffness[index].mean_mesh_n_per_m / healthy)
    }

    /// Reduction of the cracked pair's mean stiffness (over its contact) against healthy, %.
    pub fn pair_reduction_pct(&self, index: usize) -> f64 {
        let healthy = self.stiffness[self.index_of(0.0)].cracked_pair_mean_n_per_m;
        100.0 * (1.0 - self.stiffness[index].cracked_pair_mean_n_per_m / healthy)
    }

    /// Depths of the trend grid (all simulated depths), m.
    pub fn depths_m(&self) -> Vec<f64> {
        self.stiffness.iter().map(|s| s.depth_m).collect()
    }
}

/// Runs the study: stiffness at every depth, one dynamics run per depth, the claims.
/// `params` must have passed [`ReproductionParams::validate`] against `config`.
pub fn reproduce(
    config: &GearboxConfig,
    params: &ReproductionParams,
) -> Result<Reproduction, ReproductionError> {
    params.validate(config)?;
    let depths = params.all_depths_m();
    let is_paper = |d: f64| params.paper_depths_m.iter().any(|p| (p - d).abs() < 1e-9);
    let samples = (params.duration_s * config.simulation.sample_rate_hz).round() as usize;
    let threads = gearbox_sim_core::parallel::worker_count(params.threads);
    let results = gearbox_sim_core::parallel::try_map(depths.len(), threads, |i| {
        let d = depths[i];
        let stiffness = depth_stiffness(config, d, params.stiffness_step_deg, is_paper(d))?;
        let response = depth_response(config, d, samples, params)?;
        Ok::<_, ReproductionError>((stiffness, response))
    })?;
    let (stiffness, responses) = results.into_iter().unzip();
    let housing = params
        .housing
        .as_ref()
        .map(|h| housing_study(config, &depths, params, h))
        .transpose()?;
    let engine = engine_at(config, 0.0)?;
    let mut study = Reproduction {
        params: params.clone(),
        mesh_frequency_hz: config.operating.mesh_frequency_hz(&config.gears),
        shaft_frequency_hz: cracked_gear_frequency_hz(config),
        pair_contact_deg: pair_contact_angle_deg(&engine),
        stiffness,
        responses,
        housing,
        claims: Vec::new(),
    };
    study.claims = super::claims::check_claims(&study);
    Ok(study)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An exact quadratic is fitted exactly (R^2 = 1), and a line cannot fit it perfectly
    /// (least squares: Björck, "Numerical Methods for Least Squares Problems", SIAM 1996, 1.1).
    #[test]
    fn polynomial_fit_recovers_a_quadratic() {
        let x: Vec<f64> = (0..20).map(|i| f64::from(i) * 0.1).collect();
        let y: Vec<f64> = x.iter().map(|v| 2.0 - 0.5 * v + 3.0 * v * v).collect();
        let quad = PolynomialFit::fit(&x, &y, 2).expect("fit");
        for (got, want) in quad.coefficients.iter().zip([2.0, -0.5, 3.0]) {
            assert!((got - want).abs() < 1e-10, "{got} vs {want}");
        }
        assert!((quad.r_squared - 1.0).abs() < 1e-12);
        let line = PolynomialFit::fit(&x, &y, 1).expect("fit");
        assert!(
            line.r_squared < 0.99 && line.r_squared > 0.5,
            "{}",
            line.r_squared
        );
        assert!(PolynomialFit::fit(&x[..2], &y[..2], 2).is_none());
    }

    #[test]
    fn grid_ends_as_asked() {
        assert_eq!(grid(0.0, 1.0, 0.25, false), vec![0.0, 0.25, 0.5, 0.75]);
        assert_eq!(grid(0.0, 1.0, 0.25, true), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(grid(0.0, 0.9, 0.25, true), vec![0.0, 0.25, 0.5, 0.75, 0.9]);
    }

    /// The cracked pair's mean over its contact equals the revolution mean's share: over one
    /// mesh cycle the mean mesh stiffness of a healthy pair is eps times the mean pair stiffness
    /// (each pair is in contact for eps mesh cycles; docs/design/physics.md section 2).
    #[test]
    fn healthy_pair_mean_times_contact_ratio_is_the_mesh_mean() {
        let config = GearboxConfig::default();
        let engine = engine_at(&config, 0.0).expect("engine");
        let eps = engine.geometry().contact_ratio;
        let pair = cracked_pair_mean_n_per_m(&engine);
        let mesh = engine.mean_stiffness_n_per_m();
        assert!(
            (pair * eps / mesh - 1.0).abs() < 1e-6,
            "{pair} x {eps} vs {mesh}"
        );
    }

    #[test]
    fn validate_rejects_a_record_of_partial_revolutions() {
        let config = GearboxConfig::default();
        let params = ReproductionParams {
            duration_s: 0.81,
            ..ReproductionParams::default()
        };
        match params.validate(&config) {
            Err(ReproductionError::Invalid { field, .. }) => assert_eq!(field, "duration_s"),
            other => panic!("{other:?}"),
        }
        let deep = ReproductionParams {
            paper_depths_m: vec![3.5e-3],
            ..ReproductionParams::default()
        };
        assert!(matches!(
            deep.validate(&config),
            Err(ReproductionError::Invalid {
                field: "paper_depths_m",
                ..
            })
        ));
        assert!(ReproductionParams::default().validate(&config).is_ok());
    }
}
