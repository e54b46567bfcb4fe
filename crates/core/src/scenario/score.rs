//! The bench's scores (pure): a watched output's levels over time lined up with the truth's
//! crack depth, per severity threshold of the scenario. The definitions are those of
//! docs/scenarios.md ("Scores"):
//!
//! - A report holds from its message until the next one, or until the stale timeout runs out
//!   (then the output is STALE, as the diagnostic aggregator would mark it).
//! - An alarm is a report of WARN or ERROR; it counts for a severity when it is at least the
//!   severity's level.
//! - Crossing: the first truth sample at or above the severity's depth. Delays run from the
//!   crossing to the first message at or after it that reports WARN/ERROR (`first_alarm`),
//!   ERROR (`first_error`) and the severity's level (`delay_s`). A crossing never answered at
//!   the severity's level is a missed detection.
//! - A false alarm is a stretch of time in which the output alarms at the severity's level
//!   while the truth is below its depth; its rate is per hour of truth below the depth.
//! - A silent period is a gap between messages longer than the stale timeout (from the last
//!   message before it to the next message or the end of the run), or no first message within
//!   the start-up grace (from t = 0).
//! - A flap is a level change undone by the next change within the flap window.

use serde::Serialize;

use super::bench::{Level, PassCriteria, Severity};

/// One message of a watched output: its (simulated) time and the level it reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Time of the message, s of simulated time.
    pub time_s: f64,
    /// The level it reports.
    pub level: Level,
}

/// One ground-truth sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthSample {
    /// Time, s of simulated time.
    pub time_s: f64,
    /// Crack depth, m.
    pub crack_depth_m: f64,
}

/// A stretch of time `[start_s, end_s)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
}

impl Interval {
    /// Its length, s.
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}

/// A stretch of constant reported level (None: nothing reported yet, or STALE).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelSpan {
    /// The time covered.
    pub span: Interval,
    /// The level reported (None when silent).
    pub level: Option<Level>,
}

/// The scores of one severity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeverityScore {
    /// The severity's name.
    pub name: String,
    /// Its depth, m.
    pub depth_m: f64,
    /// The level the node must reach (`warn` or `error`).
    pub level: &'static str,
    /// When the truth first reached the depth, s (None: never in the run).
    pub crossing_s: Option<f64>,
    /// Crossing -> first WARN or ERROR, s.
    pub first_alarm_delay_s: Option<f64>,
    /// Crossing -> first ERROR, s.
    pub first_error_delay_s: Option<f64>,
    /// Crossing -> first report at the severity's level, s.
    pub delay_s: Option<f64>,
    /// The crossing was never answered at the severity's level.
    pub missed: bool,
    /// False alarms (stretches of alarm at the level while the truth is below the depth).
    pub false_alarms: usize,
    /// Their total time, s.
    pub false_alarm_time_s: f64,
    /// False alarms per hour of truth below the depth.
    pub false_alarms_per_hour: f64,
    /// The false alarms.
    pub false_alarm_intervals: Vec<Interval>,
    /// Time the truth spent below the depth, s.
    pub below_depth_s: f64,
}

/// The scores of one watched output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputScore {
    /// Messages that reported a level.
    pub messages: usize,
    /// Time of the first, s.
    pub first_message_s: Option<f64>,
    /// Time of the last, s.
    pub last_message_s: Option<f64>,
    /// Median interval between messages, s.
    pub median_period_s: Option<f64>,
    /// Silent periods.
    pub silent_periods: Vec<Interval>,
    /// Changes of the reported level between consecutive messages.
    pub level_changes: usize,
    /// Flaps (changes undone within the flap window).
    pub flaps: usize,
    /// Flaps per hour of run.
    pub flaps_per_hour: f64,
    /// Per severity.
    pub severities: Vec<SeverityScore>,
    /// Each pass criterion that failed, in words.
    pub failures: Vec<String>,
    /// Whether every criterion holds.
    pub pass: bool,
}

/// The reported level over `[0, end_s)`: each message's level until the next message or the
/// stale timeout, None before the first message and while stale.
pub fn level_spans(
    observations: &[Observation],
    end_s: f64,
    stale_timeout_s: f64,
) -> Vec<LevelSpan> {
    let mut spans = Vec::new();
    let mut push = |start_s: f64, end: f64, level| {
        if end > start_s {
            spans.push(LevelSpan {
                span: Interval {
                    start_s,
                    end_s: end,
                },
                level,
            });
        }
    };
    let first = observations.first().map_or(end_s, |o| o.time_s.min(end_s));
    push(0.0, first, None);
    for (i, o) in observations.iter().enumerate() {
        let next = observations
            .get(i + 1)
            .map_or(end_s, |n| n.time_s)
            .min(end_s);
        let fresh_until = (o.time_s + stale_timeout_s).min(next);
        push(o.time_s, fresh_until, Some(o.level));
        push(fresh_until, next, None);
    }
    spans
}

/// Intervals in which the truth is below `depth_m` (each sample holds until the next; the
/// first also before it).
fn below_depth(truth: &[TruthSample], depth_m: f64, end_s: f64) -> Vec<Interval> {
    let mut out: Vec<Interval> = Vec::new();
    for (i, s) in truth.iter().enumerate() {
        let start_s = if i == 0 { 0.0 } else { s.time_s };
        let stop_s = truth.get(i + 1).map_or(end_s, |n| n.time_s).min(end_s);
        if stop_s <= start_s || s.crack_depth_m >= depth_m {
            continue;
        }
        match out.last_mut() {
            Some(last) if last.end_s >= start_s => last.end_s = stop_s,
            _ => out.push(Interval {
                start_s,
                end_s: stop_s,
            }),
        }
    }
    out
}

/// The intersections of two sorted lists of disjoint intervals.
fn intersect(a: &[Interval], b: &[Interval]) -> Vec<Interval> {
    let (mut i, mut j) = (0, 0);
    let mut out: Vec<Interval> = Vec::new();
    while i < a.len() && j < b.len() {
        let start_s = a[i].start_s.max(b[j].start_s);
        let end_s = a[i].end_s.min(b[j].end_s);
        if end_s > start_s {
            match out.last_mut() {
                Some(last) if last.end_s >= start_s => last.end_s = end_s,
                _ => out.push(Interval { start_s, end_s }),
            }
        }
        if a[i].end_s < b[j].end_s {
            i += 1;
        } else {
            j += 1;
        }
    }
    out
}

/// Joins touching intervals of `spans` whose level passes `keep`.
fn merged(spans: &[LevelSpan], keep: impl Fn(Option<Level>) -> bool) -> Vec<Interval> {
    let mut out: Vec<Interval> = Vec::new();
    for s in spans.iter().filter(|s| keep(s.level)) {
        match out.last_mut() {
            Some(last) if last.end_s >= s.span.start_s => last.end_s = s.span.end_s,
            _ => out.push(s.span),
        }
    }
    out
}

fn per_hour(count: usize, seconds: f64) -> f64 {
    if seconds > 0.0 {
        count as f64 * 3600.0 / seconds
    } else {
        0.0
    }
}

fn score_severity(
    severity: &Severity,
    truth: &[TruthSample],
    observations: &[Observation],
    spans: &[LevelSpan],
    end_s: f64,
) -> SeverityScore {
    let reaches = |level: Level, at: Level| level.is_alarm() && level >= at;
    let crossing_s = truth
        .iter()
        .find(|s| s.crack_depth_m >= severity.depth_m)
        .map(|s| s.time_s);
    let delay_to = |at: Level| {
        crossing_s.and_then(|c| {
            observations
                .iter()
                .find(|o| o.time_s >= c && reaches(o.level, at))
                .map(|o| o.time_s - c)
        })
    };
    let delay_s = delay_to(severity.level);
    let below = below_depth(truth, severity.depth_m, end_s);
    let alarms = merged(spans, |l| l.is_some_and(|l| reaches(l, severity.level)));
    let false_alarm_intervals = intersect(&alarms, &below);
    // A fold from +0: an empty f64 sum is -0.
    let below_depth_s = below
        .iter()
        .map(Interval::duration_s)
        .fold(0.0, |a, b| a + b);
    SeverityScore {
        name: severity.name.clone(),
        depth_m: severity.depth_m,
        level: severity.level.as_str(),
        crossing_s,
        first_alarm_delay_s: delay_to(Level::Warn),
        first_error_delay_s: delay_to(Level::Error),
        delay_s,
        missed: crossing_s.is_some() && delay_s.is_none(),
        false_alarms: false_alarm_intervals.len(),
        false_alarm_time_s: false_alarm_intervals
            .iter()
            .map(Interval::duration_s)
            .fold(0.0, |a, b| a + b),
        false_alarms_per_hour: per_hour(false_alarm_intervals.len(), below_depth_s),
        false_alarm_intervals,
        below_depth_s,
    }
}

/// Silent periods of `observations` over `[0, end_s]` (see the module's definitions).
pub fn silent_periods(
    observations: &[Observation],
    end_s: f64,
    criteria: &PassCriteria,
) -> Vec<Interval> {
    let mut out = Vec::new();
    let Some(first) = observations.first() else {
        return vec![Interval {
            start_s: 0.0,
            end_s,
        }];
    };
    if first.time_s > criteria.startup_grace_s {
        out.push(Interval {
            start_s: 0.0,
            end_s: first.time_s,
        });
    }
    let mut last = first.time_s;
    for o in &observations[1..] {
        if o.time_s - last > criteria.stale_timeout_s {
            out.push(Interval {
                start_s: last,
                end_s: o.time_s,
            });
        }
        last = o.time_s;
    }
    if end_s - last > criteria.stale_timeout_s {
        out.push(Interval {
            start_s: last,
            end_s,
        });
    }
    out
}

/// Level changes and flaps between consecutive messages.
fn flaps(observations: &[Observation], window_s: f64) -> (usize, usize) {
    // (time, from, to) of each change.
    let changes: Vec<(f64, Level, Level)> = observations
        .windows(2)
        .filter(|w| w[0].level != w[1].level)
        .map(|w| (w[1].time_s, w[0].level, w[1].level))
        .collect();
    let flaps = changes
        .windows(2)
        .filter(|c| c[1].2 == c[0].1 && c[1].0 - c[0].0 <= window_s)
        .count();
    (changes.len(), flaps)
}

fn median_period_s(observations: &[Observation]) -> Option<f64> {
    let mut gaps: Vec<f64> = observations
        .windows(2)
        .map(|w| w[1].time_s - w[0].time_s)
        .collect();
    if gaps.is_empty() {
        return None;
    }
    gaps.sort_by(f64::total_cmp);
    Some(gaps[gaps.len() / 2])
}

/// Scores one output over a run of `end_s` seconds: `truth` and `observations` sorted by time.
pub fn score_output(
    truth: &[TruthSample],
    observations: &[Observation],
    end_s: f64,
    criteria: &PassCriteria,
) -> OutputScore {
    let spans = level_spans(observations, end_s, criteria.stale_timeout_s);
    let severities: Vec<SeverityScore> = criteria
        .severities
        .iter()
        .map(|s| score_severity(s, truth, observations, &spans, end_s))
        .collect();
    let silent = silent_periods(observations, end_s, criteria);
    let (level_changes, flap_count) = flaps(observations, criteria.flap_window_s);
    let flaps_per_hour = per_hour(flap_count, end_s);
    let mut failures = Vec::new();
    if silent.len() > criteria.max_silent_periods {
        let first = silent[0];
        failures.push(format!(
            "{} silent period(s) (at most {} accepted), the first from {:.3} s to {:.3} s",
            silent.len(),
            criteria.max_silent_periods,
            first.start_s,
            first.end_s
        ));
    }
    if let Some(max) = criteria.max_flaps_per_hour
        && flaps_per_hour > max
    {
        failures.push(format!(
            "{flap_count} flaps, {flaps_per_hour:.2} per hour (at most {max} accepted)"
        ));
    }
    for (severity, score) in criteria.severities.iter().zip(&severities) {
        if score.missed && severity.required {
            failures.push(format!(
                "{}: missed (the truth reached {} m at {:.3} s, never answered with {})",
                score.name,
                score.depth_m,
                score.crossing_s.unwrap_or(f64::NAN),
                score.level
            ));
        }
        if let (Some(delay), Some(max)) = (score.delay_s, severity.max_delay_s)
            && delay > max
        {
            failures.push(format!(
                "{}: detected {delay:.3} s after the crossing (at most {max} s accepted)",
                score.name
            ));
        }
        if score.false_alarms_per_hour > severity.max_false_alarms_per_hour {
            let first = score.false_alarm_intervals[0];
            failures.push(format!(
                "{}: {} false alarm(s), {:.2} per hour (at most {} accepted), the first from \
                 {:.3} s to {:.3} s",
                score.name,
                score.false_alarms,
                score.false_alarms_per_hour,
                severity.max_false_alarms_per_hour,
                first.start_s,
                first.end_s
            ));
        }
    }
    OutputScore {
        messages: observations.len(),
        first_message_s: observations.first().map(|o| o.time_s),
        last_message_s: observations.last().map(|o| o.time_s),
        median_period_s: median_period_s(observations),
        silent_periods: silent,
        level_changes,
        flaps: flap_count,
        flaps_per_hour,
        severities,
        pass: failures.is_empty(),
        failures,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PERIOD_S: f64 = 0.1;
    const END_S: f64 = 100.0;
    const CROSSING_S: f64 = 40.0;

    /// Truth at 10 Hz: healthy until 40 s, then a 1.5 mm crack.
    fn truth() -> Vec<TruthSample> {
        (0..(END_S / PERIOD_S) as usize)
            .map(|i| {
                let time_s = i as f64 * PERIOD_S;
                TruthSample {
                    time_s,
                    crack_depth_m: if time_s >= CROSSING_S { 0.0015 } else { 0.0 },
                }
            })
            .collect()
    }

    /// A node publishing at 10 Hz from 0.05 s until `until_s`, its level a function of time.
    fn node(until_s: f64, level: impl Fn(f64) -> Level) -> Vec<Observation> {
        (0..)
            .map(|i| 0.05 + i as f64 * PERIOD_S)
            .take_while(|&t| t < until_s)
            .map(|time_s| Observation {
                time_s,
                level: level(time_s),
            })
            .collect()
    }

    fn criteria() -> PassCriteria {
        PassCriteria {
            severities: vec![
                Severity {
                    name: "1 mm".into(),
                    depth_m: 0.001,
                    level: Level::Warn,
                    required: true,
                    max_delay_s: Some(5.0),
                    max_false_alarms_per_hour: 0.0,
                },
                Severity {
                    name: "1.5 mm".into(),
                    depth_m: 0.0015,
                    level: Level::Error,
                    required: true,
                    max_delay_s: None,
                    max_false_alarms_per_hour: 0.0,
                },
            ],
            ..PassCriteria::default()
        }
    }

    #[test]
    fn a_delayed_warn_is_scored_its_delay_within_one_period() {
        for delay in [0.0, 1.0, 3.7, 12.0] {
            let obs = node(END_S, |t| {
                if t >= CROSSING_S + delay {
                    Level::Warn
                } else {
                    Level::Ok
                }
            });
            let score = score_output(&truth(), &obs, END_S, &criteria());
            let s = &score.severities[0];
            assert_eq!(s.crossing_s, Some(CROSSING_S));
            let got = s.first_alarm_delay_s.unwrap();
            assert!(got >= delay && got <= delay + PERIOD_S, "{delay}: {got}");
            assert_eq!(s.delay_s, s.first_alarm_delay_s);
            assert_eq!(s.first_error_delay_s, None);
            assert_eq!(s.false_alarms, 0);
            // WARN is not the 1.5 mm severity's ERROR: missed there.
            assert!(score.severities[1].missed);
            assert!(!score.pass);
            assert_eq!(
                score.failures.len(),
                1 + usize::from(delay > 5.0),
                "{:?}",
                score.failures
            );
        }
    }

    #[test]
    fn always_ok_gets_only_misses() {
        let score = score_output(&truth(), &node(END_S, |_| Level::Ok), END_S, &criteria());
        for s in &score.severities {
            assert!(s.missed);
            assert_eq!(s.false_alarms, 0);
            assert_eq!(s.delay_s, None);
        }
        assert!(score.silent_periods.is_empty());
        assert_eq!(score.failures.len(), 2, "{:?}", score.failures);
    }

    #[test]
    fn always_error_gets_the_healthy_stretch_as_a_false_alarm() {
        let score = score_output(&truth(), &node(END_S, |_| Level::Error), END_S, &criteria());
        for s in &score.severities {
            assert!(!s.missed);
            assert_eq!(s.false_alarms, 1);
            let i = s.false_alarm_intervals[0];
            // From the first message to the crossing.
            assert!(
                (i.start_s - 0.05).abs() < 1e-9 && i.end_s == CROSSING_S,
                "{i:?}"
            );
            assert!((s.false_alarms_per_hour - 3600.0 / CROSSING_S).abs() < 1e-9);
            assert!(s.delay_s.unwrap() <= PERIOD_S);
        }
        assert!(!score.pass);
    }

    #[test]
    fn a_node_that_stops_is_silent_from_its_last_message() {
        let score = score_output(&truth(), &node(60.0, |_| Level::Ok), END_S, &criteria());
        assert_eq!(score.silent_periods.len(), 1);
        let silent = score.silent_periods[0];
        assert!((silent.start_s - score.last_message_s.unwrap()).abs() < 1e-12);
        assert!(silent.start_s > 60.0 - PERIOD_S && silent.start_s < 60.0);
        assert_eq!(silent.end_s, END_S);
        // A silent output's last report goes stale: no alarm time is counted for it.
        let spans = level_spans(&node(60.0, |_| Level::Error), END_S, 5.0);
        let last = spans.last().unwrap();
        assert_eq!(last.level, None);
        assert!((last.span.start_s - (silent.start_s + 5.0)).abs() < 1e-9);
    }

    #[test]
    fn no_message_at_all_is_one_silent_run_and_a_late_start_is_silent() {
        let score = score_output(&truth(), &[], END_S, &criteria());
        assert_eq!(
            score.silent_periods,
            vec![Interval {
                start_s: 0.0,
                end_s: END_S
            }]
        );
        let late: Vec<Observation> = node(END_S, |_| Level::Ok)
            .into_iter()
            .filter(|o| o.time_s > 8.0)
            .collect();
        let score = score_output(&truth(), &late, END_S, &criteria());
        assert_eq!(score.silent_periods.len(), 1);
        assert_eq!(score.silent_periods[0].start_s, 0.0);
    }

    #[test]
    fn flapping_counts_changes_undone_within_the_window() {
        // OK, with a one-second WARN every 20 s before the crossing: each a false alarm and a
        // flap; the WARN after the crossing stays.
        let obs = node(END_S, |t| {
            if t >= CROSSING_S || (t % 20.0) > 10.0 && (t % 20.0) < 11.0 {
                Level::Warn
            } else {
                Level::Ok
            }
        });
        let mut c = criteria();
        c.max_flaps_per_hour = Some(10.0);
        // The OK stretch from 31 s to the WARN at 40 s lasts 9 s: a flap in a 10 s window.
        c.flap_window_s = 5.0;
        let score = score_output(&truth(), &obs, END_S, &c);
        assert_eq!(score.flaps, 2);
        assert_eq!(score.level_changes, 5);
        assert_eq!(score.severities[0].false_alarms, 2);
        assert!((score.flaps_per_hour - 72.0).abs() < 1e-9);
        assert!(score.failures.iter().any(|f| f.contains("flaps")));
        // Changes further apart than the window are no flap.
        c.flap_window_s = 0.5;
        assert_eq!(score_output(&truth(), &obs, END_S, &c).flaps, 0);
    }

    #[test]
    fn a_healthy_run_without_crossings_has_no_misses() {
        let healthy: Vec<TruthSample> = truth()
            .into_iter()
            .map(|s| TruthSample {
                crack_depth_m: 0.0,
                ..s
            })
            .collect();
        let score = score_output(&healthy, &node(END_S, |_| Level::Ok), END_S, &criteria());
        assert!(score.pass, "{:?}", score.failures);
        assert_eq!(score.severities[0].crossing_s, None);
        assert!(!score.severities[0].missed);
        assert!((score.severities[0].below_depth_s - END_S).abs() < 1e-9);
        assert!((score.median_period_s.unwrap() - PERIOD_S).abs() < 1e-9);
    }
}
