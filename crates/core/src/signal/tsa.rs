//! Time-synchronous averaging and the regular / residual / difference decomposition.
//!
//! Resampling: the record is resampled at P equally spaced angles per revolution of the
//! tracked gear, starting at the first sample's angle theta_0 (so TSA index 0 is the gear's
//! position at the start of the window). For a target angle the fractional sample index is
//! found by linear interpolation of the (angle, index) pairs, which is exact at constant speed,
//! and the vibration is read there with 4-point cubic Lagrange interpolation (exact for cubic
//! polynomials; the stencil is shifted inwards at the record ends).
//!
//! Revolutions: the N samples are taken to cover N sample periods, i.e. the angle span
//! theta_{N-1} - theta_0 plus one more last step, so a window of exactly R revolutions at constant
//! speed yields R revolutions (the last target angles lie up to one sample beyond the last
//! sample and are extrapolated by the last cubic stencil). Only whole revolutions are averaged.
//!
//! Decomposition, in the order domain of the TSA (DFT of the P averaged points, order q =
//! q-th harmonic of the tracked shaft), with z = teeth of the tracked gear (mesh order z):
//! - regular: shaft orders 1..=S, all mesh orders n z below the order Nyquist P/2 and their
//!   first-order sidebands n z +- 1;
//! - residual: the TSA minus its mean, shaft orders 1..=S and mesh orders n z;
//! - difference: the residual minus the first-order sidebands n z +- 1 too.
//!
//! The mean (order 0) belongs to none of the three.
//! (Lebold et al. 2000, Proc. 54th MFPT, 623-634, Sec. "Signal types".)

use std::f64::consts::TAU;

use rustfft::num_complex::Complex64;

use super::error::{SignalError, check_finite_pair, check_increasing};
use super::spectrum::{SpectrumAnalyzer, apply_analytic_mask, one_sided_amplitudes};

/// Relative slack when counting whole revolutions, so that a span of R revolutions that
/// rounding makes R - 1e-13 still counts as R.
const REVOLUTION_COUNT_SLACK: f64 = 1e-9;

/// A time-synchronous average.
#[derive(Debug, Clone, PartialEq)]
pub struct Tsa {
    /// The averaged revolution, P points, point j at angle theta_0 + 2 pi j / P.
    pub average: Vec<f64>,
    /// Number of whole revolutions averaged.
    pub revolutions: usize,
}

/// Time-synchronous average of `samples` over whole revolutions of the gear whose unwrapped
/// angle (rad, strictly increasing) is `angles_rad[i]` at sample i, resampled to
/// `points_per_revolution` points per revolution.
pub fn time_synchronous_average(
    samples: &[f64],
    angles_rad: &[f64],
    points_per_revolution: usize,
) -> Result<Tsa, SignalError> {
    check_finite_pair(samples, angles_rad)?;
    check_increasing(angles_rad, None)?;
    time_synchronous_average_of_checked(samples, angles_rad, points_per_revolution)
}

/// [`time_synchronous_average`] of inputs already checked (equal lengths, finite, angles
/// strictly increasing), as the feature extractor has them.
pub(crate) fn time_synchronous_average_of_checked(
    samples: &[f64],
    angles_rad: &[f64],
    points_per_revolution: usize,
) -> Result<Tsa, SignalError> {
    if points_per_revolution < 2 {
        return Err(SignalError::InvalidConfig {
            field: "points_per_revolution",
            value: points_per_revolution.to_string(),
            reason: "must be at least 2",
        });
    }
    let len = samples.len();
    if len < 4 {
        return Err(SignalError::TooFewSamples {
            got: len,
            needed: 4,
        });
    }
    let last_step_rad = angles_rad[len - 1] - angles_rad[len - 2];
    let span_rad = angles_rad[len - 1] - angles_rad[0] + last_step_rad;
    let span_revolutions = span_rad / TAU;
    let revolutions = (span_revolutions + REVOLUTION_COUNT_SLACK).floor() as usize;
    if revolutions == 0 {
        return Err(SignalError::WindowTooShort {
            sample_count: len,
            revolutions: span_revolutions,
        });
    }

    let start_rad = angles_rad[0];
    // j / P, the same for every revolution.
    let fractions: Vec<f64> = (0..points_per_revolution)
        .map(|j| j as f64 / points_per_revolution as f64)
        .collect();
    let mut average = vec![0.0; points_per_revolution];
    let mut interval = 0; // angles_rad[interval] <= target < angles_rad[interval + 1]
    for revolution in 0..revolutions {
        let whole_turns = revolution as f64;
        for (sum, &fraction) in average.iter_mut().zip(&fractions) {
            let target_rad = start_rad + TAU * (whole_turns + fraction);
            // One step without a branch (the usual advance is 0 or 1 sample per point, in an
            // irregular pattern a branch would mispredict), then any further steps.
            interval +=
                usize::from((interval + 2 < len) & (angles_rad[interval + 1] <= target_rad));
            while interval + 2 < len && angles_rad[interval + 1] <= target_rad {
                interval += 1;
            }
            let (a0, a1) = (angles_rad[interval], angles_rad[interval + 1]);
            let position = interval as f64 + (target_rad - a0) / (a1 - a0);
            *sum += cubic_lagrange(samples, position);
        }
    }
    let scale = 1.0 / revolutions as f64;
    average.iter_mut().for_each(|v| *v *= scale);
    Ok(Tsa {
        average,
        revolutions,
    })
}

/// Value at fractional index `position` of the cubic through the 4 samples around it.
fn cubic_lagrange(samples: &[f64], position: f64) -> f64 {
    let last_start = samples.len() - 4;
    // floor(position); truncation is the same for the non-negative positions of the TSA and
    // avoids a library call.
    let whole = if position >= 0.0 {
        position as isize
    } else {
        position.floor() as isize
    };
    let start = ((whole - 1).max(0) as usize).min(last_start);
    let t = position - start as f64;
    let (t0, t1, t2, t3) = (t, t - 1.0, t - 2.0, t - 3.0);
    // 1/6 as a product: a division per weight would be the loop's bottleneck (the weights
    // differ from t0 t1 t2 / 6 by rounding only).
    const SIXTH: f64 = 1.0 / 6.0;
    let w0 = -t1 * t2 * t3 * SIXTH;
    let w1 = t0 * t2 * t3 * 0.5;
    let w2 = -t0 * t1 * t3 * 0.5;
    let w3 = t0 * t1 * t2 * SIXTH;
    let s = &samples[start..start + 4];
    w0 * s[0] + w1 * s[1] + w2 * s[2] + w3 * s[3]
}

/// The signals derived from a TSA (see the module docs for what each contains).
#[derive(Debug, Clone, PartialEq)]
pub struct TsaDecomposition {
    /// Shaft harmonics 1..=S, mesh harmonics and their first-order sidebands.
    pub regular: Vec<f64>,
    /// TSA minus its mean, shaft harmonics and mesh harmonics.
    pub residual: Vec<f64>,
    /// Residual minus the first-order mesh sidebands.
    pub difference: Vec<f64>,
    /// One-sided order amplitudes of the TSA, 2|T_q|/P, q = 0..=P/2 (q = shaft order).
    pub order_amplitudes: Vec<f64>,
}

/// What an order q of the TSA spectrum belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum OrderClass {
    Mean,
    ShaftOrMesh,
    MeshSideband,
    Other,
}

fn classify_order(order: usize, mesh_order: usize, shaft_harmonic_orders: usize) -> OrderClass {
    if order == 0 {
        OrderClass::Mean
    } else if order <= shaft_harmonic_orders || order.is_multiple_of(mesh_order) {
        OrderClass::ShaftOrMesh
    } else if (order + 1).is_multiple_of(mesh_order)
        || (order > 1 && (order - 1).is_multiple_of(mesh_order))
    {
        OrderClass::MeshSideband
    } else {
        OrderClass::Other
    }
}

/// Splits a TSA into regular, residual and difference signals by masking its order spectrum.
/// `mesh_order` = teeth of the tracked gear; shaft orders 1..=`shaft_harmonic_orders` count
/// as regular.
pub fn decompose(
    tsa: &[f64],
    mesh_order: usize,
    shaft_harmonic_orders: usize,
    analyzer: &mut SpectrumAnalyzer,
) -> Result<TsaDecomposition, SignalError> {
    let len = tsa.len();
    if mesh_order < 2 || 2 * (mesh_order + 1) > len {
        return Err(SignalError::InvalidConfig {
            field: "mesh_order",
            value: mesh_order.to_string(),
            reason: "must be at least 2 and mesh_order + 1 at most points_per_revolution / 2",
        });
    }
    let mut spectrum: Vec<Complex64> = tsa.iter().map(|&x| Complex64::new(x, 0.0)).collect();
    analyzer.forward_in_place(&mut spectrum);
    let order_amplitudes = one_sided_amplitudes(&spectrum, len as f64);

    let mut regular = spectrum.clone();
    let mut residual = spectrum.clone();
    let mut difference = spectrum;
    for bin in 0..len {
        // Negative-frequency bins share the class of their positive twin.
        let order = bin.min(len - bin);
        match classify_order(order, mesh_order, shaft_harmonic_orders) {
            OrderClass::Mean => {
                regular[bin] = Complex64::default();
                residual[bin] = Complex64::default();
                difference[bin] = Complex64::default();
            }
            OrderClass::ShaftOrMesh => {
                residual[bin] = Complex64::default();
                difference[bin] = Complex64::default();
            }
            OrderClass::MeshSideband => {
                difference[bin] = Complex64::default();
            }
            OrderClass::Other => regular[bin] = Complex64::default(),
        }
    }
    Ok(TsaDecomposition {
        regular: real_inverse(&mut regular, analyzer),
        residual: real_inverse(&mut residual, analyzer),
        difference: real_inverse(&mut difference, analyzer),
        order_amplitudes,
    })
}

fn real_inverse(spectrum: &mut [Complex64], analyzer: &mut SpectrumAnalyzer) -> Vec<f64> {
    analyzer.inverse_in_place(spectrum);
    let scale = 1.0 / spectrum.len() as f64;
    spectrum.iter().map(|z| z.re * scale).collect()
}

/// Hilbert envelope of the TSA band-passed to orders `centre_order - half_width ..=
/// centre_order + half_width` (the input of NB4): the band's positive-order bins doubled,
/// everything else zeroed, inverse FFT, modulus.
pub fn band_envelope(
    tsa: &[f64],
    centre_order: usize,
    half_width_orders: usize,
    analyzer: &mut SpectrumAnalyzer,
) -> Result<Vec<f64>, SignalError> {
    let len = tsa.len();
    if half_width_orders >= centre_order || 2 * (centre_order + half_width_orders) >= len {
        return Err(SignalError::InvalidConfig {
            field: "half_width_orders",
            value: half_width_orders.to_string(),
            reason: "the band must lie strictly between order 0 and the order Nyquist",
        });
    }
    let mut spectrum: Vec<Complex64> = tsa.iter().map(|&x| Complex64::new(x, 0.0)).collect();
    analyzer.forward_in_place(&mut spectrum);
    let band = centre_order - half_width_orders..=centre_order + half_width_orders;
    for (bin, value) in spectrum.iter_mut().enumerate() {
        if !band.contains(&bin) {
            *value = Complex64::default();
        }
    }
    apply_analytic_mask(&mut spectrum);
    analyzer.inverse_in_place(&mut spectrum);
    let scale = 1.0 / len as f64;
    Ok(spectrum.iter().map(|z| z.norm() * scale).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    // Cubic Lagrange interpolation reproduces a cubic polynomial exactly, also at the ends.
    #[test]
    fn cubic_interpolation_is_exact_for_cubics() {
        let f = |t: f64| 0.3 * t * t * t - 2.0 * t * t + t - 7.0;
        let samples: Vec<f64> = (0..10).map(|i| f(i as f64)).collect();
        for position in [0.0, 0.25, 1.5, 4.75, 8.9, 9.0, 9.6] {
            let got = cubic_lagrange(&samples, position);
            assert!((got - f(position)).abs() < 1e-10, "{position}: {got}");
        }
    }

    #[test]
    fn order_classes() {
        // z = 25, S = 3.
        assert_eq!(classify_order(0, 25, 3), OrderClass::Mean);
        assert_eq!(classify_order(2, 25, 3), OrderClass::ShaftOrMesh);
        assert_eq!(classify_order(50, 25, 3), OrderClass::ShaftOrMesh);
        assert_eq!(classify_order(24, 25, 3), OrderClass::MeshSideband);
        assert_eq!(classify_order(51, 25, 3), OrderClass::MeshSideband);
        assert_eq!(classify_order(4, 25, 3), OrderClass::Other);
        assert_eq!(classify_order(27, 25, 3), OrderClass::Other);
    }

    #[test]
    fn less_than_a_revolution_is_an_error() {
        let angles: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let samples = vec![0.0; 100];
        assert!(matches!(
            time_synchronous_average(&samples, &angles, 64),
            Err(SignalError::WindowTooShort { .. })
        ));
    }
}
