//! The feature set of one window and the batch function that computes it (the reference the
//! streaming [`super::FeatureExtractor`] must reproduce).
//!
//! Frequencies: the tracked shaft frequency of a window is its mean speed, derived from the
//! angles, f_tracked = (theta_{N-1} - theta_0) / (2 pi (N - 1) / fs); the mesh frequency is
//! z_tracked f_tracked and the other shaft frequency f_mesh / z_other. At constant speed this
//! equals the nominal speed; for run-up / run-down it is the window's mean speed, the spectral
//! lines smear but the TSA (driven by the angles) stays exact.

use super::error::{SignalError, check_finite_pair, check_increasing};
use super::indicators::{
    RunNormalization, energy_ratio, fm0, fm4, m6a, m8a, sideband_index, sideband_level_factor,
};
use super::spectrum::{LineSpectrum, SpectralLines, SpectralWindow, SpectrumAnalyzer};
use super::stats::CentralMoments;
use super::tsa::{band_envelope, decompose, time_synchronous_average_of_checked};

/// What to compute and how. Defaults describe the seed gear pair: the cracked driven gear
/// (z = 25, 2400 rpm = 40 Hz) tracked, driver z = 30, 20 kHz sampling.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureConfig {
    /// Sample rate of the vibration and angle inputs, Hz (default: 20000.0).
    pub sample_rate_hz: f64,
    /// Teeth of the tracked gear, the gear of interest whose angle drives the TSA; the mesh
    /// frequency is this times its shaft frequency (default: 25, the cracked driven gear).
    pub tracked_gear_teeth: u32,
    /// Teeth of the other gear of the pair (default: 30).
    pub other_gear_teeth: u32,
    /// Nominal shaft frequency of the tracked gear, Hz; only used to derive the default
    /// window length and to check that all requested lines lie below Nyquist (default: 40.0).
    pub nominal_tracked_shaft_frequency_hz: f64,
    /// Window length in revolutions of the tracked gear at the nominal speed, used when
    /// `window_samples` is `None`: window = round(revolutions fs / f_nominal) (default: 32).
    pub window_revolutions: u32,
    /// Explicit window length in samples, overriding `window_revolutions` (default: None).
    pub window_samples: Option<usize>,
    /// Samples between the starts of consecutive windows; `None` = the window length, i.e.
    /// contiguous, non-overlapping windows (default: None).
    pub hop_samples: Option<usize>,
    /// Number H of mesh harmonics read from the spectrum and summed in FM0 (default: 3).
    pub mesh_harmonics: usize,
    /// Number K of sideband orders on each side of each mesh harmonic (default: 3).
    pub sideband_orders: usize,
    /// Taper of the window spectrum and envelope spectrum (default: Rectangular).
    pub spectral_window: SpectralWindow,
    /// TSA resolution: points per revolution of the tracked gear (default: 512).
    pub tsa_points_per_revolution: usize,
    /// Shaft orders 1..=S of the TSA counted as regular (removed from the residual)
    /// (default: 3).
    pub tsa_shaft_harmonic_orders: usize,
    /// Half width of the NB4 band around the mesh order, in shaft orders (default: 10).
    pub nb4_band_half_width_orders: usize,
}

impl Default for FeatureConfig {
    fn default() -> Self {
        Self {
            sample_rate_hz: 20_000.0,
            tracked_gear_teeth: 25,
            other_gear_teeth: 30,
            nominal_tracked_shaft_frequency_hz: 40.0,
            window_revolutions: 32,
            window_samples: None,
            hop_samples: None,
            mesh_harmonics: 3,
            sideband_orders: 3,
            spectral_window: SpectralWindow::Rectangular,
            tsa_points_per_revolution: 512,
            tsa_shaft_harmonic_orders: 3,
            nb4_band_half_width_orders: 10,
        }
    }
}

fn invalid(field: &'static str, value: impl ToString, reason: &'static str) -> SignalError {
    SignalError::InvalidConfig {
        field,
        value: value.to_string(),
        reason,
    }
}

impl FeatureConfig {
    /// Checks every field and their combinations.
    pub fn validate(&self) -> Result<(), SignalError> {
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return Err(invalid(
                "sample_rate_hz",
                self.sample_rate_hz,
                "must be finite and > 0",
            ));
        }
        let f_shaft = self.nominal_tracked_shaft_frequency_hz;
        if !(f_shaft.is_finite() && f_shaft > 0.0) {
            return Err(invalid(
                "nominal_tracked_shaft_frequency_hz",
                f_shaft,
                "must be finite and > 0",
            ));
        }
        if self.mesh_harmonics == 0 {
            return Err(invalid("mesh_harmonics", 0, "must be at least 1"));
        }
        if self.sideband_orders == 0 {
            return Err(invalid("sideband_orders", 0, "must be at least 1"));
        }
        // Sideband families of neighbouring harmonics must not overlap: 2K < z for both gears.
        if 2 * self.sideband_orders as u64 >= u64::from(self.tracked_gear_teeth) {
            return Err(invalid(
                "tracked_gear_teeth",
                self.tracked_gear_teeth,
                "must exceed 2 sideband_orders",
            ));
        }
        if 2 * self.sideband_orders as u64 >= u64::from(self.other_gear_teeth) {
            return Err(invalid(
                "other_gear_teeth",
                self.other_gear_teeth,
                "must exceed 2 sideband_orders",
            ));
        }
        if self.window_samples.is_none() && self.window_revolutions == 0 {
            return Err(invalid("window_revolutions", 0, "must be at least 1"));
        }
        let window = self.window_len();
        let samples_per_revolution = self.sample_rate_hz / f_shaft;
        if (window as f64) < samples_per_revolution {
            return Err(invalid(
                "window_samples",
                window,
                "must cover at least one revolution of the tracked gear at the nominal speed",
            ));
        }
        if window < 4 {
            return Err(invalid("window_samples", window, "must be at least 4"));
        }
        if self.hop_samples == Some(0) {
            return Err(invalid("hop_samples", 0, "must be at least 1"));
        }
        let mesh_hz = f64::from(self.tracked_gear_teeth) * f_shaft;
        let other_hz = mesh_hz / f64::from(self.other_gear_teeth);
        let highest_line_hz = self.mesh_harmonics as f64 * mesh_hz
            + self.sideband_orders as f64 * f_shaft.max(other_hz);
        if highest_line_hz >= self.sample_rate_hz / 2.0 {
            return Err(invalid(
                "mesh_harmonics",
                self.mesh_harmonics,
                "highest mesh harmonic plus sidebands must lie below Nyquist at the nominal speed",
            ));
        }
        let tsa_points = self.tsa_points_per_revolution;
        let teeth = self.tracked_gear_teeth as usize;
        if 2 * (self.mesh_harmonics * teeth + 1) >= tsa_points {
            return Err(invalid(
                "tsa_points_per_revolution",
                tsa_points,
                "order Nyquist (points / 2) must exceed mesh_harmonics * tracked_gear_teeth + 1",
            ));
        }
        let half_width = self.nb4_band_half_width_orders;
        if half_width == 0 || half_width >= teeth {
            return Err(invalid(
                "nb4_band_half_width_orders",
                half_width,
                "must be at least 1 and below tracked_gear_teeth",
            ));
        }
        Ok(())
    }

    /// Window length in samples (explicit, or derived from the nominal speed).
    pub fn window_len(&self) -> usize {
        self.window_samples.unwrap_or_else(|| {
            (f64::from(self.window_revolutions) * self.sample_rate_hz
                / self.nominal_tracked_shaft_frequency_hz)
                .round() as usize
        })
    }

    /// Hop in samples (explicit, or the window length).
    pub fn hop_len(&self) -> usize {
        self.hop_samples.unwrap_or_else(|| self.window_len())
    }
}

/// The fault features of one window. Field names and meanings match the ROS message
/// `GearFaultFeatures.msg`; amplitudes and statistics are in the units of the input.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FeatureSet {
    /// Time of the window's first sample, s.
    pub window_start_s: f64,
    /// Window length sample_count / fs, s.
    pub window_duration_s: f64,
    /// Number of samples in the window.
    pub sample_count: u32,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Mean-removed RMS (standard deviation) of the window.
    pub rms: f64,
    /// Kurtosis mean((x - xbar)^4) / mean((x - xbar)^2)^2 of the window.
    pub kurtosis: f64,
    /// max|x - xbar| / RMS of the window.
    pub crest_factor: f64,
    /// max - min of the window.
    pub peak_to_peak: f64,
    /// Third standardised moment of the window.
    pub skewness: f64,
    /// Mesh frequency (tracked teeth x tracked shaft frequency), Hz.
    pub mesh_frequency_hz: f64,
    /// Mean shaft frequency of the tracked gear over the window, from its angles, Hz.
    pub tracked_shaft_frequency_hz: f64,
    /// Shaft frequency of the other gear (mesh / other teeth), Hz.
    pub other_shaft_frequency_hz: f64,
    /// Window-spectrum amplitudes of mesh harmonics 1..=H.
    pub mesh_harmonic_amplitudes: Vec<f64>,
    /// Amplitudes at n f_mesh + k f_tracked, [n in 1..=H][k in -K..=-1, 1..=K], row-major.
    pub sideband_amplitudes_tracked: Vec<f64>,
    /// Same layout at n f_mesh + k f_other.
    pub sideband_amplitudes_other: Vec<f64>,
    /// Sum of the K tracked sidebands on each side of the fundamental / its amplitude.
    pub sideband_energy_ratio: f64,
    /// FM0 = peak-to-peak(TSA) / sum of the TSA's mesh-harmonic amplitudes 1..=H.
    pub fm0: f64,
    /// FM4 = kurtosis of the TSA difference signal.
    pub fm4: f64,
    /// M6A of the difference signal.
    pub m6a: f64,
    /// M8A of the difference signal (N^3 normalisation).
    pub m8a: f64,
    /// NA4 of the TSA residual, normalised by the run's mean residual variance.
    pub na4: f64,
    /// NB4 of the mesh-band envelope of the TSA, normalised over the run.
    pub nb4: f64,
    /// RMS(difference) / RMS(regular).
    pub energy_ratio: f64,
    /// (SB_-1 + SB_+1 of the TSA around mesh order z) / RMS(TSA).
    pub sideband_level_factor: f64,
    /// (SB_-1 + SB_+1 of the TSA around mesh order z) / 2.
    pub sideband_index: f64,
    /// Amplitude at the tracked shaft frequency of the spectrum of the whole-band Hilbert
    /// envelope of the (mean-removed) window.
    pub envelope_tracked_shaft_amplitude: f64,
    /// Whole revolutions of the tracked gear averaged in the TSA (added field).
    pub tsa_revolutions: u32,
}

/// A validated configuration with its FFT planner (plans are made once and reused) and the
/// buffers of a window's spectrum (allocated once).
#[derive(Debug)]
pub struct FeatureContext {
    config: FeatureConfig,
    analyzer: SpectrumAnalyzer,
    lines: LineSpectrum,
}

impl FeatureContext {
    /// Validates `config` and prepares the planner.
    pub fn new(config: FeatureConfig) -> Result<Self, SignalError> {
        config.validate()?;
        Ok(Self {
            config,
            analyzer: SpectrumAnalyzer::new(),
            lines: LineSpectrum::default(),
        })
    }

    /// The validated configuration.
    pub fn config(&self) -> &FeatureConfig {
        &self.config
    }
}

/// Computes the features of one window (any length covering at least one revolution; the
/// extractor passes `config.window_len()` samples). `run` carries the NA4/NB4 state of the run
/// and is updated. `window_start_s` is the time of `samples[0]`.
pub fn compute_features(
    samples: &[f64],
    shaft_angles_rad: &[f64],
    window_start_s: f64,
    context: &mut FeatureContext,
    run: &mut RunNormalization,
) -> Result<FeatureSet, SignalError> {
    check_finite_pair(samples, shaft_angles_rad)?;
    check_increasing(shaft_angles_rad, None)?;
    compute_features_of_checked(samples, shaft_angles_rad, window_start_s, context, run)
}

/// [`compute_features`] of inputs already checked (equal lengths, finite values, strictly
/// increasing angles), as the streaming extractor has them.
pub(crate) fn compute_features_of_checked(
    samples: &[f64],
    shaft_angles_rad: &[f64],
    window_start_s: f64,
    context: &mut FeatureContext,
    run: &mut RunNormalization,
) -> Result<FeatureSet, SignalError> {
    let len = samples.len();
    if len < 4 {
        return Err(SignalError::TooFewSamples {
            got: len,
            needed: 4,
        });
    }
    let config = &context.config;
    let analyzer = &mut context.analyzer;
    let fs = config.sample_rate_hz;
    let harmonics = config.mesh_harmonics;
    let orders = config.sideband_orders;
    let mesh_order = config.tracked_gear_teeth as usize;

    let moments = CentralMoments::from_samples_blocked(samples);

    let span_rad = shaft_angles_rad[len - 1] - shaft_angles_rad[0];
    let tracked_hz = span_rad / (std::f64::consts::TAU * (len - 1) as f64 / fs);
    let mesh_hz = f64::from(config.tracked_gear_teeth) * tracked_hz;
    let other_hz = mesh_hz / f64::from(config.other_gear_teeth);

    // The lines come from one real FFT, amplitudes formed only where read; the envelope line
    // reuses its bins (rectangular window) and reads its one bin directly (see
    // `super::spectrum`: the same values as the whole-spectrum path, to rounding).
    let spectrum = &mut context.lines;
    analyzer.line_spectrum(samples, fs, config.spectral_window, spectrum)?;
    let spectrum = &*spectrum;
    let mesh_harmonic_amplitudes = spectrum.mesh_harmonic_amplitudes(mesh_hz, harmonics)?;
    let sideband_amplitudes_tracked =
        spectrum.sideband_amplitudes(mesh_hz, tracked_hz, harmonics, orders)?;
    let sideband_amplitudes_other =
        spectrum.sideband_amplitudes(mesh_hz, other_hz, harmonics, orders)?;
    let sideband_energy_ratio = spectrum.sideband_energy_ratio(mesh_hz, tracked_hz, 1, orders)?;
    let envelope_tracked_shaft_amplitude = analyzer.envelope_line(
        samples,
        fs,
        config.spectral_window,
        tracked_hz,
        Some(spectrum),
    )?;

    let tsa = time_synchronous_average_of_checked(
        samples,
        shaft_angles_rad,
        config.tsa_points_per_revolution,
    )?;
    let parts = decompose(
        &tsa.average,
        mesh_order,
        config.tsa_shaft_harmonic_orders,
        analyzer,
    )?;
    let tsa_mesh_amplitudes: Vec<f64> = (1..=harmonics)
        .map(|n| parts.order_amplitudes[n * mesh_order])
        .collect();
    let sb_minus = parts.order_amplitudes[mesh_order - 1];
    let sb_plus = parts.order_amplitudes[mesh_order + 1];
    let tsa_rms = CentralMoments::from_samples(&tsa.average).rms();
    let mesh_band_envelope = band_envelope(
        &tsa.average,
        mesh_order,
        config.nb4_band_half_width_orders,
        analyzer,
    )?;

    Ok(FeatureSet {
        window_start_s,
        window_duration_s: len as f64 / fs,
        sample_count: len as u32,
        sample_rate_hz: fs,
        rms: moments.rms(),
        kurtosis: moments.kurtosis(),
        crest_factor: moments.crest_factor(),
        peak_to_peak: moments.peak_to_peak(),
        skewness: moments.skewness(),
        mesh_frequency_hz: mesh_hz,
        tracked_shaft_frequency_hz: tracked_hz,
        other_shaft_frequency_hz: other_hz,
        mesh_harmonic_amplitudes,
        sideband_amplitudes_tracked,
        sideband_amplitudes_other,
        sideband_energy_ratio,
        fm0: fm0(&tsa.average, &tsa_mesh_amplitudes),
        fm4: fm4(&parts.difference),
        m6a: m6a(&parts.difference),
        m8a: m8a(&parts.difference),
        na4: run.na4.update(&parts.residual),
        nb4: run.nb4.update(&mesh_band_envelope),
        energy_ratio: energy_ratio(&parts.difference, &parts.regular),
        sideband_level_factor: sideband_level_factor(sb_minus, sb_plus, tsa_rms),
        sideband_index: sideband_index(sb_minus, sb_plus),
        envelope_tracked_shaft_amplitude,
        tsa_revolutions: tsa.revolutions as u32,
    })
}
