//! Time-domain statistics of a record: mean-removed RMS, skewness, kurtosis, crest factor,
//! peak-to-peak (seed Eq. 19-20, Eq. 20 corrected).
//!
//! Definitions (xbar = mean, N samples, all moments are population moments, divided by N):
//! - RMS = sqrt(mean((x - xbar)^2)), i.e. the standard deviation (seed Eq. 19 as printed).
//! - skewness = mean((x - xbar)^3) / RMS^3.
//! - kurtosis = mean((x - xbar)^4) / mean((x - xbar)^2)^2 (not excess: sine 1.5, Gaussian 3).
//! - crest factor = max|x - xbar| / RMS. The peak is taken about the mean so that the crest
//!   factor, like the RMS, does not change when a DC offset (e.g. gravity on the axis) is added.
//! - peak-to-peak = max(x) - min(x).
//!
//! A zero-variance record gives NaN for the ratios (0/0), which is IEEE's "undefined".
//!
//! [`CentralMoments`] keeps the sums of powers of deviations up to the fourth. It is built
//! either by two passes over a slice ([`CentralMoments::from_samples`], the reference) or one
//! sample / one block at a time with the update and pairwise-merge formulas of Pébay (2008,
//! "Formulas for robust, one-pass parallel computation of covariances and arbitrary-order
//! statistical moments", Sandia SAND2008-6212), which are numerically stable.

/// Count, mean, extrema and the sums of the 2nd..4th powers of the deviations from the mean.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentralMoments {
    /// Number of samples.
    pub count: u64,
    /// Mean of the samples.
    pub mean: f64,
    /// Sum of (x - mean)^2.
    pub sum_sq_dev: f64,
    /// Sum of (x - mean)^3.
    pub sum_cube_dev: f64,
    /// Sum of (x - mean)^4.
    pub sum_quart_dev: f64,
    /// Smallest sample (+inf when empty).
    pub min: f64,
    /// Largest sample (-inf when empty).
    pub max: f64,
}

impl Default for CentralMoments {
    fn default() -> Self {
        Self::new()
    }
}

impl CentralMoments {
    /// The moments of no samples.
    pub fn new() -> Self {
        Self {
            count: 0,
            mean: 0.0,
            sum_sq_dev: 0.0,
            sum_cube_dev: 0.0,
            sum_quart_dev: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }

    /// Two-pass computation over a slice: the mean first, then the deviation sums (the
    /// reference).
    pub fn from_samples(samples: &[f64]) -> Self {
        let mut moments = Self::new();
        if samples.is_empty() {
            return moments;
        }
        moments.count = samples.len() as u64;
        moments.mean = mean(samples);
        for &x in samples {
            let d = x - moments.mean;
            let d2 = d * d;
            moments.sum_sq_dev += d2;
            moments.sum_cube_dev += d2 * d;
            moments.sum_quart_dev += d2 * d2;
            moments.min = moments.min.min(x);
            moments.max = moments.max.max(x);
        }
        moments
    }

    /// The two passes of [`Self::from_samples`] with every sum split over four interleaved
    /// partial sums, added at the end (the loops vectorise: about three times faster on a
    /// feature window). The values differ from [`Self::from_samples`] by rounding only; the
    /// feature extractor uses this, the study the reference.
    pub fn from_samples_blocked(samples: &[f64]) -> Self {
        const LANES: usize = 4;
        let mut moments = Self::new();
        if samples.is_empty() {
            return moments;
        }
        let chunks = samples.chunks_exact(LANES);
        let tail = chunks.remainder();
        let mut sums = [0.0; LANES];
        for chunk in chunks.clone() {
            for (sum, &x) in sums.iter_mut().zip(chunk) {
                *sum += x;
            }
        }
        let total = (sums[0] + sums[1]) + (sums[2] + sums[3]) + tail.iter().sum::<f64>();
        let centre = total / samples.len() as f64;
        let mut sq = [0.0; LANES];
        let mut cube = [0.0; LANES];
        let mut quart = [0.0; LANES];
        let mut low = [f64::INFINITY; LANES];
        let mut high = [f64::NEG_INFINITY; LANES];
        let mut add = |lane: usize, x: f64| {
            let d = x - centre;
            let d2 = d * d;
            sq[lane] += d2;
            cube[lane] += d2 * d;
            quart[lane] += d2 * d2;
            if x < low[lane] {
                low[lane] = x;
            }
            if x > high[lane] {
                high[lane] = x;
            }
        };
        for chunk in chunks {
            for (lane, &x) in chunk.iter().enumerate() {
                add(lane, x);
            }
        }
        for (lane, &x) in tail.iter().enumerate() {
            add(lane, x);
        }
        let reduce = |v: [f64; LANES]| (v[0] + v[1]) + (v[2] + v[3]);
        moments.count = samples.len() as u64;
        moments.mean = centre;
        moments.sum_sq_dev = reduce(sq);
        moments.sum_cube_dev = reduce(cube);
        moments.sum_quart_dev = reduce(quart);
        moments.min = low.iter().copied().fold(f64::INFINITY, f64::min);
        moments.max = high.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        moments
    }

    /// Adds one sample (Pébay 2008, Eq. 1.1-1.4 with n_B = 1).
    pub fn push(&mut self, x: f64) {
        let n_a = self.count as f64;
        let n = n_a + 1.0;
        let delta = x - self.mean;
        let delta_n = delta / n;
        let delta_n2 = delta_n * delta_n;
        let term = delta * delta_n * n_a;
        self.mean += delta_n;
        self.sum_quart_dev += term * delta_n2 * (n * n - 3.0 * n + 3.0)
            + 6.0 * delta_n2 * self.sum_sq_dev
            - 4.0 * delta_n * self.sum_cube_dev;
        self.sum_cube_dev += term * delta_n * (n - 2.0) - 3.0 * delta_n * self.sum_sq_dev;
        self.sum_sq_dev += term;
        self.count += 1;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Merges the moments of another, disjoint set of samples into these (Pébay 2008, Eq. 3.1).
    pub fn merge(&mut self, other: &Self) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            *self = *other;
            return;
        }
        let n_a = self.count as f64;
        let n_b = other.count as f64;
        let n = n_a + n_b;
        let delta = other.mean - self.mean;
        let delta2 = delta * delta;
        let sum_quart_dev = self.sum_quart_dev
            + other.sum_quart_dev
            + delta2 * delta2 * n_a * n_b * (n_a * n_a - n_a * n_b + n_b * n_b) / (n * n * n)
            + 6.0 * delta2 * (n_a * n_a * other.sum_sq_dev + n_b * n_b * self.sum_sq_dev) / (n * n)
            + 4.0 * delta * (n_a * other.sum_cube_dev - n_b * self.sum_cube_dev) / n;
        let sum_cube_dev = self.sum_cube_dev
            + other.sum_cube_dev
            + delta2 * delta * n_a * n_b * (n_a - n_b) / (n * n)
            + 3.0 * delta * (n_a * other.sum_sq_dev - n_b * self.sum_sq_dev) / n;
        let sum_sq_dev = self.sum_sq_dev + other.sum_sq_dev + delta2 * n_a * n_b / n;
        self.mean += delta * n_b / n;
        self.sum_sq_dev = sum_sq_dev;
        self.sum_cube_dev = sum_cube_dev;
        self.sum_quart_dev = sum_quart_dev;
        self.count += other.count;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// Population variance mean((x - xbar)^2).
    pub fn variance(&self) -> f64 {
        self.sum_sq_dev / self.count as f64
    }

    /// Mean-removed RMS = standard deviation (seed Eq. 19).
    pub fn rms(&self) -> f64 {
        self.variance().sqrt()
    }

    /// Third standardised moment.
    pub fn skewness(&self) -> f64 {
        let n = self.count as f64;
        (self.sum_cube_dev / n) / self.variance().powf(1.5)
    }

    /// Fourth standardised moment (seed Eq. 20 corrected; Gaussian 3, sine 1.5).
    pub fn kurtosis(&self) -> f64 {
        let n = self.count as f64;
        n * self.sum_quart_dev / (self.sum_sq_dev * self.sum_sq_dev)
    }

    /// max|x - xbar| / RMS.
    pub fn crest_factor(&self) -> f64 {
        (self.max - self.mean).max(self.mean - self.min) / self.rms()
    }

    /// max(x) - min(x).
    pub fn peak_to_peak(&self) -> f64 {
        self.max - self.min
    }
}

/// Arithmetic mean (NaN for an empty slice).
pub fn mean(samples: &[f64]) -> f64 {
    samples.iter().sum::<f64>() / samples.len() as f64
}

/// Sum of (x - mean)^order over the slice, for the higher-order indicators (M6A, M8A).
pub fn central_power_sum(samples: &[f64], mean: f64, order: i32) -> f64 {
    samples.iter().map(|&x| (x - mean).powi(order)).sum()
}

/// Mean-removed RMS (standard deviation) of a slice.
pub fn rms(samples: &[f64]) -> f64 {
    CentralMoments::from_samples(samples).rms()
}

/// Kurtosis mean((x - xbar)^4) / mean((x - xbar)^2)^2 of a slice.
pub fn kurtosis(samples: &[f64]) -> f64 {
    CentralMoments::from_samples(samples).kurtosis()
}

/// Skewness (third standardised moment) of a slice.
pub fn skewness(samples: &[f64]) -> f64 {
    CentralMoments::from_samples(samples).skewness()
}

/// Crest factor max|x - xbar| / RMS of a slice.
pub fn crest_factor(samples: &[f64]) -> f64 {
    CentralMoments::from_samples(samples).crest_factor()
}

/// Peak-to-peak max - min of a slice (-inf for an empty slice).
pub fn peak_to_peak(samples: &[f64]) -> f64 {
    CentralMoments::from_samples(samples).peak_to_peak()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_samples(seed: u64, n: usize) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // Offset (like gravity on the axis) and skewed values so that all moments are non-trivial.
        (0..n)
            .map(|_| {
                let u: f64 = rng.random();
                9.81 + 3.0 * u * u - 0.5 * u
            })
            .collect()
    }

    fn assert_rel(a: f64, b: f64, tol: f64) {
        assert!(
            (a - b).abs() <= tol * b.abs().max(1e-300),
            "{a} vs {b}: rel {}",
            ((a - b) / b).abs()
        );
    }

    fn assert_moments_match(a: &CentralMoments, b: &CentralMoments) {
        assert_eq!(a.count, b.count);
        assert_rel(a.mean, b.mean, 1e-12);
        assert_rel(a.rms(), b.rms(), 1e-12);
        assert_rel(a.skewness(), b.skewness(), 1e-12);
        assert_rel(a.kurtosis(), b.kurtosis(), 1e-12);
        assert_rel(a.crest_factor(), b.crest_factor(), 1e-12);
        assert_eq!(a.peak_to_peak(), b.peak_to_peak());
    }

    // Pébay (2008): one-pass updates and pairwise merges equal the two-pass moments.
    #[test]
    fn one_pass_and_merged_moments_equal_two_pass() {
        let x = random_samples(7, 5000);
        let reference = CentralMoments::from_samples(&x);
        for len in [0, 1, 3, 4, 5, 4999, 5000] {
            let blocked = CentralMoments::from_samples_blocked(&x[..len]);
            let two_pass = CentralMoments::from_samples(&x[..len]);
            if len == 0 {
                assert_eq!(blocked, two_pass);
            } else if len == 1 {
                assert_eq!((blocked.mean, blocked.min, blocked.max), (x[0], x[0], x[0]));
                assert_eq!(blocked.sum_sq_dev, 0.0);
            } else {
                assert_moments_match(&blocked, &two_pass);
            }
        }
        let mut one_pass = CentralMoments::new();
        x.iter().for_each(|&v| one_pass.push(v));
        assert_moments_match(&one_pass, &reference);
        for block in [1, 3, 64, 999, 5000] {
            let mut merged = CentralMoments::new();
            for chunk in x.chunks(block) {
                merged.merge(&CentralMoments::from_samples(chunk));
            }
            assert_moments_match(&merged, &reference);
        }
    }

    // Two-point record {-a, a}: RMS a, kurtosis 1, skewness 0, crest 1 (by hand).
    #[test]
    fn two_point_record_by_hand() {
        let m = CentralMoments::from_samples(&[5.0 - 2.0, 5.0 + 2.0]);
        assert_eq!(m.rms(), 2.0);
        assert_eq!(m.kurtosis(), 1.0);
        assert_eq!(m.skewness(), 0.0);
        assert_eq!(m.crest_factor(), 1.0);
        assert_eq!(m.peak_to_peak(), 4.0);
    }
}
