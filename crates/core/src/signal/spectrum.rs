//! One-sided amplitude spectra, spectral lines, sidebands and the Hilbert envelope.
//!
//! Conventions:
//! - DFT X_k = sum_n w_n x_n exp(-2 pi i k n / N) (rustfft's forward transform, unnormalised),
//!   bins k = 0..=N/2 at k fs / N Hz.
//! - Amplitude A_k = 2 |X_k| / sum_n w_n for 0 < k < N/2, and |X_k| / sum_n w_n for the DC bin
//!   and (N even) the Nyquist bin, which have no negative-frequency twin. A cosine of amplitude
//!   A on a bin therefore reads A, whatever the window (coherent-gain correction).
//! - Window: rectangular (w_n = 1) by default; optionally the periodic Hann window
//!   w_n = 0.5 (1 - cos(2 pi n / N)), coherent gain sum w / N = 1/2.
//! - Lines are read at the nearest bin. With a window of a whole number of revolutions of the
//!   tracked gear the lines n f_mesh + k f_shaft fall exactly on bins (seed pair: 1000 n + 40 k Hz,
//!   0.8 s window = 1.25 Hz bins), so the rectangular window reads them without leakage.
//! - Hilbert envelope: |z| with z the analytic signal of the mean-removed record, built in the
//!   frequency domain (X_0 and X_{N/2} kept, positive bins doubled, negative bins zeroed,
//!   inverse FFT / N; Marple 1999, IEEE Trans. Signal Process. 47(9):2600).
//!
//! Two ways to the same numbers. [`SpectrumAnalyzer::amplitude_spectrum`] and
//! [`SpectrumAnalyzer::envelope_spectrum`] transform the whole record with complex FFTs and
//! return every bin (the reference; the study and the spectrum topic use them). The feature
//! extractor reads only a few dozen lines per window, so it takes the fast path:
//! [`SpectrumAnalyzer::line_spectrum`] keeps the bins of one real FFT (`realfft`) and forms an
//! amplitude only where a line is read ([`LineSpectrum`]); [`SpectrumAnalyzer::envelope_line`]
//! builds the envelope as sqrt(x_c^2 + H[x_c]^2) with the Hilbert transform H from one inverse
//! real FFT of -i sign(k) X_k (the analytic mask above, split into real and imaginary parts) and
//! reads its one line by a direct DFT of that bin. The two paths agree to rounding (the tests
//! hold them to 1e-9 relative).

use std::sync::Arc;

use realfft::RealFftPlanner;
use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

use super::error::SignalError;
use super::stats::mean;

/// Taper applied before the FFT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpectralWindow {
    /// w_n = 1: no leakage for lines on bins (the whole-revolution case).
    #[default]
    Rectangular,
    /// Periodic Hann window; amplitudes corrected by the coherent gain 1/2.
    Hann,
}

impl SpectralWindow {
    /// Window coefficient n of a record of length `len`.
    pub fn coefficient(self, n: usize, len: usize) -> f64 {
        match self {
            Self::Rectangular => 1.0,
            Self::Hann => 0.5 * (1.0 - (std::f64::consts::TAU * n as f64 / len as f64).cos()),
        }
    }
}

/// Reading spectral lines (module conventions: nearest bin, one-sided amplitudes) from a
/// spectrum that can give the amplitude of any of its bins 0..=N/2.
pub trait SpectralLines {
    /// Bin spacing fs / N, Hz.
    fn bin_width_hz(&self) -> f64;
    /// Length N of the transformed record.
    fn record_len(&self) -> usize;
    /// One-sided amplitude of bin `bin` (0..=N/2).
    fn bin_amplitude(&self, bin: usize) -> f64;

    /// Nyquist frequency (highest bin of an even-length record), Hz.
    fn nyquist_hz(&self) -> f64 {
        self.record_len() as f64 * self.bin_width_hz() / 2.0
    }

    /// Index of the bin nearest to `frequency_hz`.
    fn nearest_bin(&self, frequency_hz: f64) -> Result<usize, SignalError> {
        let bin = (frequency_hz / self.bin_width_hz()).round();
        if !(bin >= 0.0 && (bin as usize) <= self.record_len() / 2) {
            return Err(SignalError::FrequencyOutOfRange {
                frequency_hz,
                nyquist_hz: self.nyquist_hz(),
            });
        }
        Ok(bin as usize)
    }

    /// Amplitude of the line nearest to `frequency_hz`.
    fn amplitude_at(&self, frequency_hz: f64) -> Result<f64, SignalError> {
        Ok(self.bin_amplitude(self.nearest_bin(frequency_hz)?))
    }

    /// Amplitudes of the mesh harmonics n f_mesh, n = 1..=harmonics.
    fn mesh_harmonic_amplitudes(
        &self,
        mesh_frequency_hz: f64,
        harmonics: usize,
    ) -> Result<Vec<f64>, SignalError> {
        (1..=harmonics)
            .map(|n| self.amplitude_at(n as f64 * mesh_frequency_hz))
            .collect()
    }

    /// Sideband amplitudes at n f_mesh + k f_shaft for n in 1..=harmonics and
    /// k in -orders..=-1, 1..=orders, row-major (one row of 2 `orders` values per harmonic).
    fn sideband_amplitudes(
        &self,
        mesh_frequency_hz: f64,
        shaft_frequency_hz: f64,
        harmonics: usize,
        orders: usize,
    ) -> Result<Vec<f64>, SignalError> {
        let mut out = Vec::with_capacity(harmonics * 2 * orders);
        for n in 1..=harmonics {
            for k in sideband_offsets(orders) {
                out.push(
                    self.amplitude_at(
                        n as f64 * mesh_frequency_hz + k as f64 * shaft_frequency_hz,
                    )?,
                );
            }
        }
        Ok(out)
    }

    /// Sideband energy ratio around mesh harmonic `harmonic`: the sum of the sideband
    /// amplitudes at k = +-1..=+-orders divided by that harmonic's amplitude.
    fn sideband_energy_ratio(
        &self,
        mesh_frequency_hz: f64,
        shaft_frequency_hz: f64,
        harmonic: usize,
        orders: usize,
    ) -> Result<f64, SignalError> {
        let centre_hz = harmonic as f64 * mesh_frequency_hz;
        let mut sidebands = 0.0;
        for k in sideband_offsets(orders) {
            sidebands += self.amplitude_at(centre_hz + k as f64 * shaft_frequency_hz)?;
        }
        Ok(sidebands / self.amplitude_at(centre_hz)?)
    }
}

/// The bins X_k, k = 0..=N/2, of one real FFT of a windowed record; amplitudes are formed
/// only for the lines read ([`SpectralLines`]), each exactly as
/// [`AmplitudeSpectrum`] forms it from the same bins.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LineSpectrum {
    /// The unnormalised DFT X_k, k = 0..=N/2.
    pub bins: Vec<Complex64>,
    /// Sum of the window coefficients.
    pub window_sum: f64,
    /// Bin spacing fs / N, Hz.
    pub bin_width_hz: f64,
    /// Length N of the transformed record.
    pub record_len: usize,
    /// The taper applied before the FFT.
    pub window: SpectralWindow,
}

impl SpectralLines for LineSpectrum {
    fn bin_width_hz(&self) -> f64 {
        self.bin_width_hz
    }

    fn record_len(&self) -> usize {
        self.record_len
    }

    fn bin_amplitude(&self, bin: usize) -> f64 {
        one_sided_amplitude(self.bins[bin], bin, self.record_len, self.window_sum)
    }
}

impl SpectralLines for AmplitudeSpectrum {
    fn bin_width_hz(&self) -> f64 {
        self.bin_width_hz
    }

    fn record_len(&self) -> usize {
        self.record_len
    }

    fn bin_amplitude(&self, bin: usize) -> f64 {
        self.amplitudes[bin]
    }
}

/// A one-sided amplitude spectrum, bins 0..=N/2.
#[derive(Debug, Clone, PartialEq)]
pub struct AmplitudeSpectrum {
    /// Amplitude of each bin, in the units of the input.
    pub amplitudes: Vec<f64>,
    /// Bin spacing fs / N, Hz.
    pub bin_width_hz: f64,
    /// Length N of the transformed record.
    pub record_len: usize,
}

impl AmplitudeSpectrum {
    /// Centre frequency of a bin, Hz.
    pub fn frequency_hz(&self, bin: usize) -> f64 {
        bin as f64 * self.bin_width_hz
    }

    /// Nyquist frequency (highest bin of an even-length record), Hz.
    pub fn nyquist_hz(&self) -> f64 {
        SpectralLines::nyquist_hz(self)
    }

    /// Index of the bin nearest to `frequency_hz`.
    pub fn nearest_bin(&self, frequency_hz: f64) -> Result<usize, SignalError> {
        SpectralLines::nearest_bin(self, frequency_hz)
    }

    /// Amplitude of the line nearest to `frequency_hz`.
    pub fn amplitude_at(&self, frequency_hz: f64) -> Result<f64, SignalError> {
        SpectralLines::amplitude_at(self, frequency_hz)
    }

    /// Amplitudes of the mesh harmonics n f_mesh, n = 1..=harmonics.
    pub fn mesh_harmonic_amplitudes(
        &self,
        mesh_frequency_hz: f64,
        harmonics: usize,
    ) -> Result<Vec<f64>, SignalError> {
        SpectralLines::mesh_harmonic_amplitudes(self, mesh_frequency_hz, harmonics)
    }

    /// Sideband amplitudes at n f_mesh + k f_shaft for n in 1..=harmonics and
    /// k in -orders..=-1, 1..=orders, row-major (one row of 2 `orders` values per harmonic).
    pub fn sideband_amplitudes(
        &self,
        mesh_frequency_hz: f64,
        shaft_frequency_hz: f64,
        harmonics: usize,
        orders: usize,
    ) -> Result<Vec<f64>, SignalError> {
        SpectralLines::sideband_amplitudes(
            self,
            mesh_frequency_hz,
            shaft_frequency_hz,
            harmonics,
            orders,
        )
    }

    /// Sideband energy ratio around mesh harmonic `harmonic`: the sum of the sideband
    /// amplitudes at k = +-1..=+-orders divided by that harmonic's amplitude.
    pub fn sideband_energy_ratio(
        &self,
        mesh_frequency_hz: f64,
        shaft_frequency_hz: f64,
        harmonic: usize,
        orders: usize,
    ) -> Result<f64, SignalError> {
        SpectralLines::sideband_energy_ratio(
            self,
            mesh_frequency_hz,
            shaft_frequency_hz,
            harmonic,
            orders,
        )
    }
}

/// The sideband offsets -orders..=-1, 1..=orders in the layout order of the feature vectors.
pub fn sideband_offsets(orders: usize) -> impl Iterator<Item = i64> {
    let k = orders as i64;
    (-k..=-1).chain(1..=k)
}

/// FFT front end: keeps one `FftPlanner` (which caches every plan it made) and reusable
/// buffers, so repeated spectra of the same length plan once and allocate only their output.
pub struct SpectrumAnalyzer {
    planner: FftPlanner<f64>,
    real_planner: RealFftPlanner<f64>,
    buffer: Vec<Complex64>,
    scratch: Vec<Complex64>,
    /// Real input of the real FFTs (destroyed by them).
    real: Vec<f64>,
    /// Half spectrum of the Hilbert transform, input of the inverse real FFT.
    hilbert_bins: Vec<Complex64>,
    /// The Hilbert transform, then the envelope.
    envelope: Vec<f64>,
    /// exp(-2 pi i m / N), m = 0..N, for the record length N of the last direct DFT.
    twiddles: Vec<Complex64>,
}

impl Default for SpectrumAnalyzer {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for SpectrumAnalyzer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpectrumAnalyzer").finish_non_exhaustive()
    }
}

impl SpectrumAnalyzer {
    /// A fresh analyzer with no plans yet.
    pub fn new() -> Self {
        Self {
            planner: FftPlanner::new(),
            real_planner: RealFftPlanner::new(),
            buffer: Vec::new(),
            scratch: Vec::new(),
            real: Vec::new(),
            hilbert_bins: Vec::new(),
            envelope: Vec::new(),
            twiddles: Vec::new(),
        }
    }

    fn forward_plan(&mut self, len: usize) -> Arc<dyn Fft<f64>> {
        self.planner.plan_fft_forward(len)
    }

    fn inverse_plan(&mut self, len: usize) -> Arc<dyn Fft<f64>> {
        self.planner.plan_fft_inverse(len)
    }

    /// In-place unnormalised forward FFT of `buffer`.
    pub fn forward_in_place(&mut self, buffer: &mut [Complex64]) {
        let plan = self.forward_plan(buffer.len());
        self.scratch
            .resize(plan.get_inplace_scratch_len(), Complex64::default());
        plan.process_with_scratch(buffer, &mut self.scratch);
    }

    /// In-place unnormalised inverse FFT of `buffer` (the caller divides by N).
    pub fn inverse_in_place(&mut self, buffer: &mut [Complex64]) {
        let plan = self.inverse_plan(buffer.len());
        self.scratch
            .resize(plan.get_inplace_scratch_len(), Complex64::default());
        plan.process_with_scratch(buffer, &mut self.scratch);
    }

    /// The unnormalised DFT X_k, k = 0..N, of the windowed real record.
    pub fn complex_spectrum(&mut self, samples: &[f64], window: SpectralWindow) -> Vec<Complex64> {
        let len = samples.len();
        let mut buffer: Vec<Complex64> = samples
            .iter()
            .enumerate()
            .map(|(n, &x)| Complex64::new(x * window.coefficient(n, len), 0.0))
            .collect();
        self.forward_in_place(&mut buffer);
        buffer
    }

    /// One-sided amplitude spectrum (module conventions) of a record sampled at `sample_rate_hz`.
    pub fn amplitude_spectrum(
        &mut self,
        samples: &[f64],
        sample_rate_hz: f64,
        window: SpectralWindow,
    ) -> Result<AmplitudeSpectrum, SignalError> {
        let len = samples.len();
        if len < 2 {
            return Err(SignalError::TooFewSamples {
                got: len,
                needed: 2,
            });
        }
        let mut buffer = std::mem::take(&mut self.buffer);
        buffer.clear();
        let mut window_sum = 0.0;
        for (n, &x) in samples.iter().enumerate() {
            let w = window.coefficient(n, len);
            window_sum += w;
            buffer.push(Complex64::new(x * w, 0.0));
        }
        self.forward_in_place(&mut buffer);
        let amplitudes = one_sided_amplitudes(&buffer, window_sum);
        self.buffer = buffer;
        Ok(AmplitudeSpectrum {
            amplitudes,
            bin_width_hz: sample_rate_hz / len as f64,
            record_len: len,
        })
    }

    /// Hilbert envelope |analytic signal| of the mean-removed record, written into `envelope`.
    pub fn envelope(&mut self, samples: &[f64], envelope: &mut Vec<f64>) {
        let len = samples.len();
        envelope.clear();
        if len == 0 {
            return;
        }
        let centre = mean(samples);
        let mut buffer = std::mem::take(&mut self.buffer);
        buffer.clear();
        buffer.extend(samples.iter().map(|&x| Complex64::new(x - centre, 0.0)));
        self.forward_in_place(&mut buffer);
        apply_analytic_mask(&mut buffer);
        self.inverse_in_place(&mut buffer);
        let scale = 1.0 / len as f64;
        envelope.extend(buffer.iter().map(|z| z.norm() * scale));
        self.buffer = buffer;
    }

    /// Amplitude spectrum of the Hilbert envelope (a local tooth fault shows at the faulty
    /// gear's shaft rate and its harmonics).
    pub fn envelope_spectrum(
        &mut self,
        samples: &[f64],
        sample_rate_hz: f64,
        window: SpectralWindow,
    ) -> Result<AmplitudeSpectrum, SignalError> {
        let mut envelope = Vec::with_capacity(samples.len());
        self.envelope(samples, &mut envelope);
        self.amplitude_spectrum(&envelope, sample_rate_hz, window)
    }

    /// The bins of one real FFT of the windowed record, for reading lines (the fast path of
    /// [`Self::amplitude_spectrum`]: the same amplitudes to rounding). `spectrum`'s buffers are
    /// reused.
    pub fn line_spectrum(
        &mut self,
        samples: &[f64],
        sample_rate_hz: f64,
        window: SpectralWindow,
        spectrum: &mut LineSpectrum,
    ) -> Result<(), SignalError> {
        let len = samples.len();
        if len < 2 {
            return Err(SignalError::TooFewSamples {
                got: len,
                needed: 2,
            });
        }
        self.real.clear();
        let mut window_sum = 0.0;
        match window {
            SpectralWindow::Rectangular => {
                self.real.extend_from_slice(samples);
                window_sum = len as f64;
            }
            SpectralWindow::Hann => {
                for (n, &x) in samples.iter().enumerate() {
                    let w = window.coefficient(n, len);
                    window_sum += w;
                    self.real.push(x * w);
                }
            }
        }
        self.real_forward(&mut spectrum.bins);
        spectrum.window_sum = window_sum;
        spectrum.bin_width_hz = sample_rate_hz / len as f64;
        spectrum.record_len = len;
        spectrum.window = window;
        Ok(())
    }

    /// The amplitude at `frequency_hz` (nearest bin) of the spectrum of the Hilbert envelope of
    /// the mean-removed record: what `envelope_spectrum(samples, ..)?.amplitude_at(f)` gives, to
    /// rounding, at the cost of two real FFTs and one direct DFT bin. `rectangular` may hold the
    /// record's own [`Self::line_spectrum`] with the rectangular window (its bins are reused:
    /// removing the mean only zeroes bin 0).
    pub fn envelope_line(
        &mut self,
        samples: &[f64],
        sample_rate_hz: f64,
        window: SpectralWindow,
        frequency_hz: f64,
        rectangular: Option<&LineSpectrum>,
    ) -> Result<f64, SignalError> {
        let len = samples.len();
        if len < 2 {
            return Err(SignalError::TooFewSamples {
                got: len,
                needed: 2,
            });
        }
        // The bin first: a line off the spectrum is an error before any work.
        let lines = LineSpectrum {
            bins: Vec::new(),
            window_sum: 0.0,
            bin_width_hz: sample_rate_hz / len as f64,
            record_len: len,
            window,
        };
        let bin = lines.nearest_bin(frequency_hz)?;
        let centre = mean(samples);
        // X_k of the mean-removed record, k = 0..=N/2.
        let mut bins = std::mem::take(&mut self.hilbert_bins);
        match rectangular {
            Some(spectrum)
                if spectrum.record_len == len
                    && spectrum.window == SpectralWindow::Rectangular
                    && spectrum.bins.len() == len / 2 + 1 =>
            {
                bins.clear();
                bins.extend_from_slice(&spectrum.bins);
            }
            _ => {
                self.real.clear();
                self.real.extend(samples.iter().map(|&x| x - centre));
                self.real_forward(&mut bins);
            }
        }
        // The Hilbert transform's spectrum -i sign(k) X_k, zero at DC and (N even) Nyquist.
        for (k, value) in bins.iter_mut().enumerate() {
            *value = if k == 0 || 2 * k == len {
                Complex64::default()
            } else {
                Complex64::new(value.im, -value.re)
            };
        }
        let mut envelope = std::mem::take(&mut self.envelope);
        envelope.resize(len, 0.0);
        let plan = self.real_planner.plan_fft_inverse(len);
        self.scratch
            .resize(plan.get_scratch_len(), Complex64::default());
        plan.process_with_scratch(&mut bins, &mut envelope, &mut self.scratch)
            .expect("buffers sized by the plan, DC and Nyquist bins real");
        // The envelope sqrt(x_c^2 + H^2) (a loop that vectorises), windowed.
        let scale = 1.0 / len as f64;
        for (e, &x) in envelope.iter_mut().zip(samples) {
            let (re, im) = (x - centre, *e * scale);
            *e = (re * re + im * im).sqrt();
        }
        let window_sum = match window {
            SpectralWindow::Rectangular => len as f64,
            SpectralWindow::Hann => {
                let mut sum = 0.0;
                for (n, e) in envelope.iter_mut().enumerate() {
                    let w = window.coefficient(n, len);
                    sum += w;
                    *e *= w;
                }
                sum
            }
        };
        // Its DFT at `bin`, sum_n w_n e_n exp(-2 pi i bin n / N), over four interleaved
        // partial sums (one accumulator would make the loop wait on each addition).
        self.prepare_twiddles(len);
        let twiddles = &self.twiddles;
        let mut partial = [Complex64::default(); 4];
        let mut index = 0;
        let next = |index: &mut usize| {
            let at = *index;
            *index += bin;
            if *index >= len {
                *index -= len;
            }
            twiddles[at]
        };
        let mut quads = envelope.chunks_exact(4);
        for quad in &mut quads {
            for (acc, &e) in partial.iter_mut().zip(quad) {
                *acc += next(&mut index) * e;
            }
        }
        for (acc, &e) in partial.iter_mut().zip(quads.remainder()) {
            *acc += next(&mut index) * e;
        }
        let sum = (partial[0] + partial[1]) + (partial[2] + partial[3]);
        self.hilbert_bins = bins;
        self.envelope = envelope;
        Ok(one_sided_amplitude(sum, bin, len, window_sum))
    }

    /// Real FFT of `self.real` (destroyed) into `bins` (N/2 + 1 values).
    fn real_forward(&mut self, bins: &mut Vec<Complex64>) {
        let len = self.real.len();
        let plan = self.real_planner.plan_fft_forward(len);
        bins.resize(len / 2 + 1, Complex64::default());
        self.scratch
            .resize(plan.get_scratch_len(), Complex64::default());
        plan.process_with_scratch(&mut self.real, bins, &mut self.scratch)
            .expect("buffers sized by the plan");
    }

    /// Makes `self.twiddles` exp(-2 pi i m / len), m = 0..len.
    fn prepare_twiddles(&mut self, len: usize) {
        if self.twiddles.len() == len {
            return;
        }
        self.twiddles.clear();
        self.twiddles.extend((0..len).map(|m| {
            let (sin, cos) = (std::f64::consts::TAU * m as f64 / len as f64).sin_cos();
            Complex64::new(cos, -sin)
        }));
    }
}

/// One-sided amplitudes from an unnormalised DFT whose window coefficients sum to `window_sum`.
pub(crate) fn one_sided_amplitudes(spectrum: &[Complex64], window_sum: f64) -> Vec<f64> {
    let len = spectrum.len();
    (0..=len / 2)
        .map(|k| one_sided_amplitude(spectrum[k], k, len, window_sum))
        .collect()
}

/// One-sided amplitude of bin `k` of the DFT of a record of length `len`.
fn one_sided_amplitude(bin: Complex64, k: usize, len: usize, window_sum: f64) -> f64 {
    let twin = k != 0 && 2 * k != len;
    let factor = if twin { 2.0 } else { 1.0 };
    factor * bin.norm() / window_sum
}

/// Turns the DFT of a real record into the DFT of its analytic signal: positive-frequency
/// bins doubled, negative ones zeroed, DC and (even length) Nyquist kept.
pub(crate) fn apply_analytic_mask(spectrum: &mut [Complex64]) {
    let len = spectrum.len();
    for (k, value) in spectrum.iter_mut().enumerate().skip(1) {
        if 2 * k < len {
            *value *= 2.0;
        } else if 2 * k > len {
            *value = Complex64::default();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // A cosine on bin 5 reads its amplitude with both windows (coherent-gain correction);
    // DC reads its value undoubled.
    #[test]
    fn cosine_on_bin_reads_its_amplitude() {
        let len = 64;
        let x: Vec<f64> = (0..len)
            .map(|n| 0.5 + 2.0 * (std::f64::consts::TAU * 5.0 * n as f64 / len as f64).cos())
            .collect();
        let mut analyzer = SpectrumAnalyzer::new();
        for window in [SpectralWindow::Rectangular, SpectralWindow::Hann] {
            let spectrum = analyzer.amplitude_spectrum(&x, 64.0, window).unwrap();
            assert!((spectrum.amplitude_at(5.0).unwrap() - 2.0).abs() < 1e-12);
            assert!((spectrum.amplitudes[0] - 0.5).abs() < 1e-12);
        }
        let spectrum = analyzer
            .amplitude_spectrum(&x, 64.0, SpectralWindow::Rectangular)
            .unwrap();
        assert!(spectrum.amplitude_at(33.0).is_err());
        assert!(spectrum.amplitude_at(-1.0).is_err());
    }

    #[test]
    fn sideband_layout_is_minus_then_plus() {
        assert_eq!(
            sideband_offsets(3).collect::<Vec<_>>(),
            vec![-3, -2, -1, 1, 2, 3]
        );
    }
}
