//! Streaming: cut a stream of (sample, shaft angle) pairs into windows and emit one
//! [`FeatureSet`] per complete window.
//!
//! Window k starts at stream sample k * hop and holds `window_len` samples; its features are
//! exactly [`super::compute_features`] of that slice with window_start_s = t_first + k hop / fs, with
//! the NA4/NB4 run state carried from window to window. The buffers are allocated once;
//! pushing samples never allocates (only a completed window allocates its result).

use super::error::{SignalError, check_finite_pair, check_increasing};
use super::features::{FeatureConfig, FeatureContext, FeatureSet, compute_features_of_checked};
use super::indicators::RunNormalization;

/// Turns chunks of samples of any size into per-window features.
#[derive(Debug)]
pub struct FeatureExtractor {
    context: FeatureContext,
    run: RunNormalization,
    window_len: usize,
    hop_len: usize,
    first_sample_time_s: f64,
    samples: Vec<f64>,
    angles_rad: Vec<f64>,
    /// Stream index of `samples[0]`.
    buffer_start_index: u64,
    /// Samples still to drop before the next window starts (hop > window).
    skip_remaining: usize,
    last_angle_rad: Option<f64>,
}

impl FeatureExtractor {
    /// Validates `config`; the first sample pushed is taken at `first_sample_time_s`.
    pub fn new(config: FeatureConfig, first_sample_time_s: f64) -> Result<Self, SignalError> {
        if !first_sample_time_s.is_finite() {
            return Err(SignalError::InvalidConfig {
                field: "first_sample_time_s",
                value: first_sample_time_s.to_string(),
                reason: "must be finite",
            });
        }
        let context = FeatureContext::new(config)?;
        let window_len = context.config().window_len();
        let hop_len = context.config().hop_len();
        Ok(Self {
            context,
            run: RunNormalization::default(),
            window_len,
            hop_len,
            first_sample_time_s,
            samples: Vec::with_capacity(window_len),
            angles_rad: Vec::with_capacity(window_len),
            buffer_start_index: 0,
            skip_remaining: 0,
            last_angle_rad: None,
        })
    }

    /// Window length in samples.
    pub fn window_len(&self) -> usize {
        self.window_len
    }

    /// Hop between window starts in samples.
    pub fn hop_len(&self) -> usize {
        self.hop_len
    }

    /// The NA4/NB4 state of the run so far.
    pub fn run_normalization(&self) -> &RunNormalization {
        &self.run
    }

    /// Feeds a chunk and returns the features of every window it completed, in order.
    pub fn push(
        &mut self,
        samples: &[f64],
        shaft_angles_rad: &[f64],
    ) -> Result<Vec<FeatureSet>, SignalError> {
        let mut out = Vec::new();
        self.push_with(samples, shaft_angles_rad, |features| out.push(features))?;
        Ok(out)
    }

    /// Feeds a chunk and calls `on_window` with the features of every window it completes.
    ///
    /// The chunk is checked first (equal lengths, finite values, angles increasing also
    /// across chunks); a rejected chunk leaves the extractor unchanged. If computing a
    /// window fails (e.g. the gear slowed so much that the window holds less than a
    /// revolution) the error is returned, that window is dropped and the rest of the chunk
    /// is not consumed.
    pub fn push_with(
        &mut self,
        samples: &[f64],
        shaft_angles_rad: &[f64],
        mut on_window: impl FnMut(FeatureSet),
    ) -> Result<(), SignalError> {
        check_finite_pair(samples, shaft_angles_rad)?;
        check_increasing(shaft_angles_rad, self.last_angle_rad)?;
        if let Some(&last) = shaft_angles_rad.last() {
            self.last_angle_rad = Some(last);
        }
        let mut offset = 0;
        while offset < samples.len() {
            if self.skip_remaining > 0 {
                let skip = self.skip_remaining.min(samples.len() - offset);
                self.skip_remaining -= skip;
                self.buffer_start_index += skip as u64;
                offset += skip;
                continue;
            }
            let take = (self.window_len - self.samples.len()).min(samples.len() - offset);
            self.samples
                .extend_from_slice(&samples[offset..offset + take]);
            self.angles_rad
                .extend_from_slice(&shaft_angles_rad[offset..offset + take]);
            offset += take;
            if self.samples.len() == self.window_len {
                let result = self.emit_window();
                self.advance();
                on_window(result?);
            }
        }
        Ok(())
    }

    fn emit_window(&mut self) -> Result<FeatureSet, SignalError> {
        let window_start_s = self.first_sample_time_s
            + self.buffer_start_index as f64 / self.context.config().sample_rate_hz;
        // Every sample and angle was checked when pushed (also across chunks).
        compute_features_of_checked(
            &self.samples,
            &self.angles_rad,
            window_start_s,
            &mut self.context,
            &mut self.run,
        )
    }

    /// Moves the buffer start by one hop.
    fn advance(&mut self) {
        if self.hop_len < self.window_len {
            self.samples.drain(..self.hop_len);
            self.angles_rad.drain(..self.hop_len);
        } else {
            self.samples.clear();
            self.angles_rad.clear();
            self.skip_remaining = self.hop_len - self.window_len;
        }
        self.buffer_start_index += self.hop_len.min(self.window_len) as u64;
    }
}
