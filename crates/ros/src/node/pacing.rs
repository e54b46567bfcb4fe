//! The real-time scheduler's arithmetic (pure): when each message is due on the wall clock, how
//! far the simulation must run ahead, and the statistics of publication lateness.
//!
//! Every deadline is computed from one absolute start instant, `start + due / realtime_factor`,
//! never by adding sleeps, so rounding and oversleeping cannot accumulate: over hours the node
//! stays within one batch of the wall clock.

use std::time::Duration;

/// Maps simulated due times to wall-clock offsets from the start instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pacer {
    realtime_factor: f64,
}

impl Pacer {
    /// A pacer for `realtime_factor` simulated seconds per wall second (0 = as fast as
    /// possible); `None` when the factor is negative or not finite.
    pub fn new(realtime_factor: f64) -> Option<Self> {
        (realtime_factor.is_finite() && realtime_factor >= 0.0).then_some(Self { realtime_factor })
    }

    /// The factor.
    pub fn realtime_factor(&self) -> f64 {
        self.realtime_factor
    }

    /// Whether messages are published as soon as they exist (factor 0).
    pub fn is_unpaced(&self) -> bool {
        self.realtime_factor == 0.0
    }

    /// Wall-clock offset from the start instant at which a message due at simulated `due_ns`
    /// is published: `due / factor` (zero when unpaced or for due times before the start).
    pub fn deadline(&self, due_ns: i64) -> Duration {
        if self.is_unpaced() || due_ns <= 0 {
            return Duration::ZERO;
        }
        if self.realtime_factor == 1.0 {
            return Duration::from_nanos(due_ns as u64);
        }
        Duration::from_secs_f64(due_ns as f64 * 1e-9 / self.realtime_factor)
    }

    /// Simulated time the wall clock has reached `elapsed` after the start, ns (`i64::MAX` when
    /// unpaced: everything is due).
    pub fn simulated_now_ns(&self, elapsed: Duration) -> i64 {
        if self.is_unpaced() {
            return i64::MAX;
        }
        if self.realtime_factor == 1.0 {
            return i64::try_from(elapsed.as_nanos()).unwrap_or(i64::MAX);
        }
        (elapsed.as_secs_f64() * self.realtime_factor * 1e9).round() as i64
    }

    /// The wall offset at which the loop wakes to publish a message whose deadline is
    /// `deadline`: the next multiple of `period` at or after it (the deadline itself when
    /// `period` is zero). Publishing on a period bounds the loop's wake-ups (one per period, not
    /// one per message: 5000 a second for the IMU topic at its defaults) at the price of up to
    /// one period of lateness; never early.
    pub fn wake_offset(deadline: Duration, period: Duration) -> Duration {
        let period_ns = period.as_nanos();
        if period_ns == 0 {
            return deadline;
        }
        let ticks = deadline.as_nanos().div_ceil(period_ns);
        Duration::from_nanos(u64::try_from(ticks * period_ns).unwrap_or(u64::MAX))
    }

    /// Lateness of a publication at wall offset `published` for a message due at `due_ns`
    /// (zero when early or unpaced).
    pub fn lateness(&self, due_ns: i64, published: Duration) -> Duration {
        if self.is_unpaced() {
            return Duration::ZERO;
        }
        published.saturating_sub(self.deadline(due_ns))
    }
}

/// Width of one lateness histogram bin.
const BIN: Duration = Duration::from_micros(10);
/// Bins (10 us up to 1 s; later publications go into the last bin).
const BINS: usize = 100_000;

/// Lateness of publications: a fixed histogram (flat memory over any run length) of 10 us bins
/// up to 1 s, plus the count and the maximum.
#[derive(Debug, Clone)]
pub struct LatenessStats {
    bins: Vec<u64>,
    count: u64,
    max: Duration,
}

impl Default for LatenessStats {
    fn default() -> Self {
        Self {
            bins: vec![0; BINS],
            count: 0,
            max: Duration::ZERO,
        }
    }
}

impl LatenessStats {
    /// Records one publication's lateness.
    pub fn record(&mut self, lateness: Duration) {
        let bin = (lateness.as_nanos() / BIN.as_nanos()).min(BINS as u128 - 1) as usize;
        self.bins[bin] += 1;
        self.count += 1;
        self.max = self.max.max(lateness);
    }

    /// Publications recorded.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Largest lateness.
    pub fn max(&self) -> Duration {
        self.max
    }

    /// The `q`-quantile (0..=1), as the upper edge of its 10 us bin; `None` when empty.
    pub fn quantile(&self, q: f64) -> Option<Duration> {
        if self.count == 0 {
            return None;
        }
        // Nearest-rank: the smallest value with at least ceil(q n) values at or below it.
        let rank = ((q.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, &n) in self.bins.iter().enumerate() {
            seen += n;
            if seen >= rank {
                return Some(BIN * (i as u32 + 1));
            }
        }
        Some(self.max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_come_from_the_absolute_start_and_do_not_drift() {
        // At real time a message due 10 h into the run is due exactly 10 h after the start,
        // however many messages preceded it (no accumulated sleeps).
        let pacer = Pacer::new(1.0).unwrap();
        let ten_hours_ns = 36_000_000_000_000i64;
        assert_eq!(pacer.deadline(ten_hours_ns), Duration::from_secs(36_000));
        assert_eq!(
            pacer.simulated_now_ns(Duration::from_secs(36_000)),
            ten_hours_ns
        );
        // Factor 2: twice as fast; factor 0.5: half as fast.
        let fast = Pacer::new(2.0).unwrap();
        assert_eq!(fast.deadline(2_000_000_000), Duration::from_secs(1));
        let slow = Pacer::new(0.5).unwrap();
        assert_eq!(slow.deadline(1_000_000_000), Duration::from_secs(2));
        assert_eq!(slow.simulated_now_ns(Duration::from_secs(2)), 1_000_000_000);
        // 10 h at factor 0.5 stays exact to the nanosecond through f64 (2^53 ns = 104 days).
        assert_eq!(slow.deadline(ten_hours_ns), Duration::from_secs(72_000));
    }

    /// Issue 10: publication on a period wakes the loop once a period (the IMU messages of a
    /// period go out together), never before a message's deadline and at most one period
    /// after it; with period 0 every message keeps its own deadline.
    #[test]
    fn publication_ticks_are_never_early_and_at_most_one_period_late() {
        let period = Duration::from_millis(5);
        // The IMU's 200 us samples at 5 kHz over one second: 1000 ticks, not 5000 wake-ups.
        let mut wakes: Vec<Duration> = (1..=5000u64)
            .map(|i| Pacer::wake_offset(Duration::from_micros(200 * i), period))
            .collect();
        for (i, wake) in wakes.iter().enumerate() {
            let deadline = Duration::from_micros(200 * (i as u64 + 1));
            assert!(
                *wake >= deadline && *wake - deadline < period,
                "{i}: {wake:?}"
            );
            assert_eq!(wake.as_nanos() % period.as_nanos(), 0);
        }
        wakes.dedup();
        assert_eq!(wakes.len(), 200);
        // A deadline on a tick is published at that tick.
        assert_eq!(
            Pacer::wake_offset(Duration::from_millis(10), period),
            Duration::from_millis(10)
        );
        let deadline = Duration::from_nanos(1_234_567);
        assert_eq!(Pacer::wake_offset(deadline, Duration::ZERO), deadline);
    }

    #[test]
    fn unpaced_publishes_at_once() {
        let pacer = Pacer::new(0.0).unwrap();
        assert!(pacer.is_unpaced());
        assert_eq!(pacer.deadline(5_000_000_000), Duration::ZERO);
        assert_eq!(pacer.simulated_now_ns(Duration::ZERO), i64::MAX);
        assert_eq!(pacer.lateness(1, Duration::from_secs(3)), Duration::ZERO);
        assert!(Pacer::new(-1.0).is_none());
        assert!(Pacer::new(f64::NAN).is_none());
    }

    #[test]
    fn lateness_is_measured_against_the_deadline() {
        let pacer = Pacer::new(1.0).unwrap();
        let due = 10_000_000; // 10 ms
        assert_eq!(
            pacer.lateness(due, Duration::from_micros(10_250)),
            Duration::from_micros(250)
        );
        assert_eq!(
            pacer.lateness(due, Duration::from_millis(9)),
            Duration::ZERO
        );
    }

    #[test]
    fn quantiles_follow_the_nearest_rank_definition() {
        // Nearest-rank percentile (NIST e-Handbook 7.2.6.2 convention, P = ceil(p n)).
        let mut stats = LatenessStats::default();
        assert_eq!(stats.quantile(0.5), None);
        for us in 1..=100u64 {
            stats.record(Duration::from_micros(us * 10 - 5));
        }
        // Values 5, 15, ..., 995 us: one per 10 us bin; the median is the 50th value (495 us),
        // reported as its bin's upper edge 500 us; p99 the 99th (985 us) -> 990 us.
        assert_eq!(stats.quantile(0.5), Some(Duration::from_micros(500)));
        assert_eq!(stats.quantile(0.99), Some(Duration::from_micros(990)));
        assert_eq!(stats.count(), 100);
        assert_eq!(stats.max(), Duration::from_micros(995));
        stats.record(Duration::from_secs(5));
        assert_eq!(stats.quantile(1.0), Some(Duration::from_secs(1)));
    }
}
