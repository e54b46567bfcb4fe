//! The one error type of the signal layer.

use thiserror::Error;

/// Everything that can go wrong when computing fault features.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SignalError {
    /// A configuration field has a value the layer cannot work with.
    #[error("invalid signal config: `{field}` = {value}: {reason}")]
    InvalidConfig {
        /// Name of the offending field of [`crate::signal::FeatureConfig`] (or of a function argument).
        field: &'static str,
        /// The offending value, formatted.
        value: String,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// The sample and shaft-angle slices have different lengths.
    #[error("length mismatch: {samples} samples but {angles} shaft angles")]
    LengthMismatch {
        /// Number of vibration samples given.
        samples: usize,
        /// Number of shaft angles given.
        angles: usize,
    },
    /// An input value is NaN or infinite.
    #[error("non-finite {what} at index {index}: {value}")]
    NonFinite {
        /// Which input ("sample" or "shaft angle").
        what: &'static str,
        /// Index of the value within the slice passed in.
        index: usize,
        /// The value itself.
        value: f64,
    },
    /// The shaft angle does not strictly increase (it must be unwrapped and the gear turning forward).
    #[error("shaft angle not increasing at index {index}: {previous_rad} rad then {angle_rad} rad")]
    AngleNotIncreasing {
        /// Index of the offending angle within the slice passed in.
        index: usize,
        /// The angle before it, rad.
        previous_rad: f64,
        /// The offending angle, rad.
        angle_rad: f64,
    },
    /// The window covers less than one revolution of the tracked gear, so no TSA exists.
    #[error(
        "window too short: {sample_count} samples cover {revolutions} revolutions, at least 1 needed"
    )]
    WindowTooShort {
        /// Number of samples in the window.
        sample_count: usize,
        /// Revolutions of the tracked gear the window covers.
        revolutions: f64,
    },
    /// Too few samples for the operation (e.g. cubic interpolation needs 4).
    #[error("too few samples: got {got}, need at least {needed}")]
    TooFewSamples {
        /// Number of samples given.
        got: usize,
        /// Minimum number required.
        needed: usize,
    },
    /// A requested spectral line lies outside 0..=Nyquist.
    #[error("frequency {frequency_hz} Hz outside the spectrum 0..={nyquist_hz} Hz")]
    FrequencyOutOfRange {
        /// The requested frequency, Hz.
        frequency_hz: f64,
        /// The Nyquist frequency of the spectrum, Hz.
        nyquist_hz: f64,
    },
}

/// Checks that both slices have the same length and hold only finite values.
pub(crate) fn check_finite_pair(samples: &[f64], angles_rad: &[f64]) -> Result<(), SignalError> {
    if samples.len() != angles_rad.len() {
        return Err(SignalError::LengthMismatch {
            samples: samples.len(),
            angles: angles_rad.len(),
        });
    }
    check_finite(samples, "sample")?;
    check_finite(angles_rad, "shaft angle")
}

/// Checks that a slice holds only finite values.
pub(crate) fn check_finite(values: &[f64], what: &'static str) -> Result<(), SignalError> {
    // A branch-free pass first (it vectorises): a value is not finite when its exponent bits
    // are all ones.
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    let any_non_finite = values
        .iter()
        .fold(false, |any, v| any | (v.to_bits() & EXPONENT == EXPONENT));
    if !any_non_finite {
        return Ok(());
    }
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SignalError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// Checks that the angles strictly increase, starting after `previous_rad` if given.
pub(crate) fn check_increasing(
    angles_rad: &[f64],
    previous_rad: Option<f64>,
) -> Result<(), SignalError> {
    let mut previous = previous_rad;
    for (index, &angle_rad) in angles_rad.iter().enumerate() {
        if let Some(previous_rad) = previous
            && angle_rad <= previous_rad
        {
            return Err(SignalError::AngleNotIncreasing {
                index,
                previous_rad,
                angle_rad,
            });
        }
        previous = Some(angle_rad);
    }
    Ok(())
}
