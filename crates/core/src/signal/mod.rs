//! Gear fault features: statistics, spectra, time-synchronous averaging and the gear condition
//! indicators, in one window or streamed. Pure: functions take samples, angles and
//! configuration; nothing here reads files or clocks.
//!
//! Conventions of the layer:
//! - Inputs are vibration samples (any unit; results are in the same unit) at a fixed sample
//!   rate, plus the unwrapped shaft angle (rad, strictly increasing) of the *tracked* gear, the
//!   gear of interest (by default the cracked driven gear of the seed pair, z = 25, 40 Hz), at
//!   each sample, as a perfect tachometer gives it.
//! - Statistics are population moments of the mean-removed record; RMS is the standard
//!   deviation (seed Eq. 19), kurtosis is not excess (seed Eq. 20 corrected) ([`stats`]).
//! - Spectra are one-sided amplitude spectra 2|X_k|/sum(w) (DC and Nyquist not doubled),
//!   rectangular window by default, lines read at the nearest bin ([`spectrum`]). With a
//!   window of a whole number of tracked revolutions the lines n f_mesh + k f_shaft fall on bins.
//! - The TSA is resampled per revolution with cubic interpolation and split into regular,
//!   residual and difference signals in its order domain ([`tsa`]).
//! - Indicators follow Lebold et al. 2000 ([`indicators`]); the per-window result is
//!   [`FeatureSet`], computed by [`compute_features`] (batch) or [`FeatureExtractor`]
//!   (streaming, identical results).
//! - Frequencies of a window are derived from the angles (mean speed over the window) and the
//!   teeth counts in [`FeatureConfig`].

pub mod error;
pub mod features;
pub mod indicators;
pub mod spectrum;
pub mod stats;
pub mod tsa;
pub mod window;

pub use error::SignalError;
pub use features::{FeatureConfig, FeatureContext, FeatureSet, compute_features};
pub use indicators::{RunNormalization, RunNormalizedKurtosis};
pub use spectrum::{
    AmplitudeSpectrum, LineSpectrum, SpectralLines, SpectralWindow, SpectrumAnalyzer,
};
pub use stats::CentralMoments;
pub use tsa::{Tsa, TsaDecomposition, time_synchronous_average};
pub use window::FeatureExtractor;
