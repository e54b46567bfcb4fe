//! The sensor layer's typed error.

use super::axes::SignedAxis;

/// Everything that can be wrong with a sensor configuration or a resampler setup.
/// Each message names the offending field and value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// A field that must be a finite number greater than zero is not.
    #[error("sensor field `{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// Name of the field.
        field: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A misalignment component is not finite or exceeds 0.5 rad.
    #[error("sensor field `{field}` must be finite and within +-0.5 rad, got {value}")]
    Misalignment {
        /// Name of the field.
        field: &'static str,
        /// Offending value, rad.
        value: f64,
    },
    /// A field that must be a finite number at least zero is not.
    #[error("sensor field `{field}` must be finite and >= 0, got {value}")]
    NegativeOrNotFinite {
        /// Name of the field.
        field: &'static str,
        /// Offending value.
        value: f64,
    },
    /// `resolution_bits` outside the supported range.
    #[error("sensor field `resolution_bits` must be in {min}..={max}, got {bits}")]
    ResolutionBits {
        /// Offending value.
        bits: u32,
        /// Smallest supported value.
        min: u32,
        /// Largest supported value.
        max: u32,
    },
    /// Quantisation was asked for without a full-scale range to define the LSB.
    #[error(
        "sensor field `resolution_bits` is {bits} but `full_scale_g` is unset: the LSB is 2 x full scale / 2^bits"
    )]
    QuantisationWithoutRange {
        /// Offending value.
        bits: u32,
    },
    /// The full-scale range is not one the preset's part offers.
    #[error(
        "sensor field `full_scale_g` = {full_scale_g} is not selectable on {preset}; choose one of {allowed_g:?}"
    )]
    FullScaleNotSelectable {
        /// Preset name.
        preset: &'static str,
        /// Offending value.
        full_scale_g: f64,
        /// Ranges the part offers, in g.
        allowed_g: &'static [f64],
    },
    /// Filter order outside the supported range.
    #[error("field `{field}` must be in 1..={max}, got {order}")]
    FilterOrder {
        /// Name of the field.
        field: &'static str,
        /// Offending value.
        order: usize,
        /// Largest supported order.
        max: usize,
    },
    /// The mounting uses a sensor axis twice (so another is never fed).
    #[error(
        "sensor field `mounting` = {axes:?} is not a permutation: each sensor axis x, y, z must appear exactly once"
    )]
    MountingNotPermutation {
        /// The model-to-sensor mapping given.
        axes: [SignedAxis; 3],
    },
    /// The mounting is a reflection, which no physical mounting of a right-handed sensor can be.
    #[error(
        "sensor field `mounting` = {axes:?} is a reflection (determinant -1); a mounted right-handed sensor needs a rotation (determinant +1): flip one more sign"
    )]
    MountingReflection {
        /// The model-to-sensor mapping given.
        axes: [SignedAxis; 3],
    },
    /// A low-pass corner at or above the Nyquist frequency of the grid it runs on.
    #[error(
        "field `{field}` = {cutoff_hz} Hz must be below half the input rate ({input_rate_hz} Hz / 2): the filter runs on the input grid"
    )]
    CutoffNotBelowNyquist {
        /// Name of the field.
        field: &'static str,
        /// Offending corner frequency.
        cutoff_hz: f64,
        /// Rate of the grid the filter runs on.
        input_rate_hz: f64,
    },
    /// The output rate exceeds the input rate (the decimator does not upsample).
    #[error(
        "output rate `{field}` = {output_rate_hz} Hz exceeds the input rate {input_rate_hz} Hz; the decimator does not upsample"
    )]
    OutputRateAboveInput {
        /// Name of the field.
        field: &'static str,
        /// Offending output rate.
        output_rate_hz: f64,
        /// Input rate.
        input_rate_hz: f64,
    },
    /// A preset name that is not known.
    #[error("unknown sensor preset `{name}`; valid presets: {valid}")]
    UnknownPreset {
        /// The name given.
        name: String,
        /// The valid names, comma separated.
        valid: &'static str,
    },
    /// An axis name that is not known.
    #[error(
        "unknown sensor axis `{name}`; valid axes: +x, -x, +y, -y, +z, -z (a missing sign means +)"
    )]
    UnknownAxis {
        /// The name given.
        name: String,
    },
}
