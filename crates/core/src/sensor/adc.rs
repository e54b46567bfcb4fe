//! Saturation at full scale and quantisation at the LSB of the selected range.
//!
//! A digital output of `b` bits over `+-FS` has `LSB = 2 FS / 2^b` and two's complement codes
//! `-2^(b-1) ..= 2^(b-1) - 1` (ST IIS3DWB datasheet, sensitivity: 0.061 mg/LSB at +-2 g,
//! 0.488 mg/LSB at +-16 g, 16 bit). A value beyond `+-FS` is clamped to `+-FS` and counted as a
//! saturation; it is then rounded to the nearest code (the top code is `FS - LSB`, as on the
//! part).

/// One axis' analog-to-digital conversion; a no-op when range and resolution are unset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Digitiser {
    full_scale_mps2: Option<f64>,
    lsb_mps2: Option<f64>,
    min_code: f64,
    max_code: f64,
}

impl Digitiser {
    /// Clamping at `+-full_scale_mps2` (if set) and quantisation to `bits` (if set; needs a
    /// full scale, which config validation ensures).
    pub fn new(full_scale_mps2: Option<f64>, bits: Option<u32>) -> Self {
        let lsb_mps2 = match (full_scale_mps2, bits) {
            (Some(fs), Some(b)) => Some(2.0 * fs / 2f64.powi(b as i32)),
            _ => None,
        };
        let half_codes = bits.map_or(0.0, |b| 2f64.powi(b as i32 - 1));
        Self {
            full_scale_mps2,
            lsb_mps2,
            min_code: -half_codes,
            max_code: half_codes - 1.0,
        }
    }

    /// Size of one code step, m/s^2, if quantising.
    pub fn lsb_mps2(&self) -> Option<f64> {
        self.lsb_mps2
    }

    /// Full scale, m/s^2, if saturating.
    pub fn full_scale_mps2(&self) -> Option<f64> {
        self.full_scale_mps2
    }

    /// Converts one value; returns the output and whether it saturated.
    #[inline]
    pub fn convert(&self, value_mps2: f64) -> (f64, bool) {
        let (clamped, saturated) = match self.full_scale_mps2 {
            Some(fs) if value_mps2 > fs => (fs, true),
            Some(fs) if value_mps2 < -fs => (-fs, true),
            _ => (value_mps2, false),
        };
        let output = match self.lsb_mps2 {
            Some(lsb) => {
                round_half_away_from_zero(clamped / lsb).clamp(self.min_code, self.max_code) * lsb
            }
            None => clamped,
        };
        (output, saturated)
    }
}

/// `x.round()` without the call: on the baseline x86-64 target (no SSE4.1) `f64::round` is a
/// libm call, 2.6 % of the engine's profile with two sensors. The same value for every `x`,
/// the sign of a zero included.
#[inline(always)]
fn round_half_away_from_zero(x: f64) -> f64 {
    // 2^52: from there on every f64 is an integer.
    if x.is_nan() || x.abs() >= 4_503_599_627_370_496.0 {
        return x;
    }
    // Truncation by the cast is exact below 2^52; copysign keeps round(-0.3) = -0.
    let truncated = ((x as i64) as f64).copysign(x);
    if (x - truncated).abs() >= 0.5 {
        truncated + x.signum()
    } else {
        truncated
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamps_and_rounds() {
        // 3-bit over +-4: LSB 1, codes -4..=3.
        let adc = Digitiser::new(Some(4.0), Some(3));
        assert_eq!(adc.lsb_mps2(), Some(1.0));
        assert_eq!(adc.convert(1.4), (1.0, false));
        assert_eq!(adc.convert(-1.6), (-2.0, false));
        assert_eq!(adc.convert(3.9), (3.0, false));
        assert_eq!(adc.convert(9.0), (3.0, true));
        assert_eq!(adc.convert(-9.0), (-4.0, true));
        let passthrough = Digitiser::new(None, None);
        assert_eq!(passthrough.convert(1e9), (1e9, false));
    }

    #[test]
    fn rounding_is_f64_round_to_the_bit() {
        let mut values = vec![
            0.0,
            -0.0,
            0.3,
            -0.3,
            0.5,
            -0.5,
            1.5,
            -2.5,
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
        ];
        // Every quarter and a pseudo-random spread over the 16-bit codes.
        values.extend((-400..=400).map(|k| f64::from(k) * 0.25));
        values.extend((0..10_000).map(|k| ((k as f64 * 0.618_033_988_7).fract() - 0.5) * 70_000.0));
        for x in values {
            assert_eq!(
                round_half_away_from_zero(x).to_bits(),
                x.round().to_bits(),
                "x = {x:e}"
            );
        }
        assert!(round_half_away_from_zero(f64::NAN).is_nan());
    }
}
