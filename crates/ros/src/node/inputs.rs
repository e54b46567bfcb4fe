//! Screening of the values that arrive on the input topics, and a rate limit for the log
//! lines that report rejections (a flood of bad messages must not flood `/rosout`).

use gearbox_sim_core::physics::{CRACK_DEPTH_M, LOAD_TORQUE_NM};

/// The subscribed input topics (each sets one parameter; the discrete fault settings,
/// `pitting.count` and `missing_tooth.tooth`, are parameters only: a stream of them makes no
/// sense).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputTopic {
    /// `crack_depth` (std_msgs/Float64, m) -> parameter `crack_depth_m`.
    CrackDepth = 0,
    /// `load_torque` (std_msgs/Float64, N m) -> parameter `load_torque_nm`.
    LoadTorque = 1,
    /// `spall_depth` (std_msgs/Float64, m) -> parameter `spall.depth_m`.
    SpallDepth = 2,
    /// `chip_length` (std_msgs/Float64, m) -> parameter `chip.length_m`.
    ChipLength = 3,
}

impl InputTopic {
    /// Every input topic, in subscription order (the discriminants index it).
    pub const ALL: [InputTopic; 4] = [
        InputTopic::CrackDepth,
        InputTopic::LoadTorque,
        InputTopic::SpallDepth,
        InputTopic::ChipLength,
    ];

    /// The relative topic name.
    pub fn topic(self) -> &'static str {
        match self {
            InputTopic::CrackDepth => "crack_depth",
            InputTopic::LoadTorque => "load_torque",
            InputTopic::SpallDepth => "spall_depth",
            InputTopic::ChipLength => "chip_length",
        }
    }

    /// The parameter the topic sets.
    pub fn parameter(self) -> &'static str {
        match self {
            InputTopic::CrackDepth => "crack_depth_m",
            InputTopic::LoadTorque => "load_torque_nm",
            InputTopic::SpallDepth => "spall.depth_m",
            InputTopic::ChipLength => "chip.length_m",
        }
    }
}

/// The cheap checks every message gets (finite, in the physical range); the full check
/// (e.g. the severed-tooth limit) is the parameter's, applied to the newest value that passed.
pub fn screen_input(topic: InputTopic, value: f64) -> Result<f64, String> {
    let name = topic.topic();
    if !value.is_finite() {
        return Err(format!("{name}: {value} is not a finite number"));
    }
    match topic {
        InputTopic::CrackDepth if value < 0.0 => Err(format!(
            "{name}: {value} m is not a non-negative crack depth"
        )),
        // Deeper than any tooth of a gear this model accepts.
        InputTopic::CrackDepth if value >= CRACK_DEPTH_M.max => {
            Err(format!("{name}: {value} m is beyond any tooth"))
        }
        InputTopic::SpallDepth | InputTopic::ChipLength if value < 0.0 => Err(format!(
            "{name}: {value} m is not a non-negative length (0 is healthy)"
        )),
        // Larger than any tooth of a gear this model accepts (the tooth's own limit is the
        // parameter's check).
        InputTopic::SpallDepth | InputTopic::ChipLength if value >= CRACK_DEPTH_M.max => {
            Err(format!("{name}: {value} m is beyond any tooth"))
        }
        InputTopic::LoadTorque if !LOAD_TORQUE_NM.contains(value) => {
            Err(format!("{name}: {value} N m is outside {LOAD_TORQUE_NM}"))
        }
        _ => Ok(value),
    }
}

/// Lets through at most `per_window` log lines per window of `window_s` seconds and counts
/// the ones it held back, so the next line can say how many were suppressed.
#[derive(Debug, Clone)]
pub struct LogRateLimit {
    per_window: u32,
    window_s: f64,
    window_start_s: f64,
    in_window: u32,
    suppressed: u64,
}

impl LogRateLimit {
    /// A limit of `per_window` lines per `window_s` seconds.
    pub fn new(per_window: u32, window_s: f64) -> Self {
        Self {
            per_window,
            window_s,
            window_start_s: f64::NEG_INFINITY,
            in_window: 0,
            suppressed: 0,
        }
    }

    /// Whether a line at time `now_s` may be logged; when it may, also the number of lines
    /// suppressed since the last one that was.
    pub fn admit(&mut self, now_s: f64) -> Option<u64> {
        if now_s - self.window_start_s >= self.window_s {
            self.window_start_s = now_s;
            self.in_window = 0;
        }
        if self.in_window < self.per_window {
            self.in_window += 1;
            Some(std::mem::take(&mut self.suppressed))
        } else {
            self.suppressed += 1;
            None
        }
    }
}

impl LogRateLimit {
    /// After a window with suppressed lines has ended: their number (once), so a flood that
    /// stopped is still summed up.
    pub fn flush(&mut self, now_s: f64) -> Option<u64> {
        if self.suppressed > 0 && now_s - self.window_start_s >= self.window_s {
            self.window_start_s = now_s;
            self.in_window = 0;
            return Some(std::mem::take(&mut self.suppressed));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_values_are_rejected_with_a_reason() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1e-6, 2.0] {
            let err = screen_input(InputTopic::CrackDepth, bad).unwrap_err();
            assert!(err.starts_with("crack_depth:"), "{err}");
        }
        for bad in [f64::NAN, -1.0, 1e9] {
            assert!(screen_input(InputTopic::LoadTorque, bad).is_err());
        }
        for topic in [InputTopic::SpallDepth, InputTopic::ChipLength] {
            for bad in [f64::NAN, f64::INFINITY, -1e-6, 2.0] {
                let err = screen_input(topic, bad).unwrap_err();
                assert!(err.starts_with(topic.topic()), "{err}");
            }
            assert_eq!(screen_input(topic, 0.0), Ok(0.0));
            assert_eq!(screen_input(topic, 2e-4), Ok(2e-4));
        }
        for (index, topic) in InputTopic::ALL.iter().enumerate() {
            assert_eq!(*topic as usize, index, "ALL is indexed by the discriminant");
        }
        assert_eq!(screen_input(InputTopic::CrackDepth, 0.0012), Ok(0.0012));
        assert_eq!(screen_input(InputTopic::LoadTorque, 80.0), Ok(80.0));
    }

    #[test]
    fn the_rate_limit_counts_what_it_suppresses() {
        let mut limit = LogRateLimit::new(2, 1.0);
        assert_eq!(limit.admit(0.0), Some(0));
        assert_eq!(limit.admit(0.1), Some(0));
        assert_eq!(limit.admit(0.2), None);
        assert_eq!(limit.admit(0.3), None);
        // A new window: the first line reports the two suppressed.
        assert_eq!(limit.admit(1.05), Some(2));
        assert_eq!(limit.admit(1.06), Some(0));
        assert_eq!(limit.admit(1.07), None);
        assert_eq!(limit.flush(1.5), None, "the window is still open");
        assert_eq!(limit.flush(2.1), Some(1));
        assert_eq!(limit.flush(3.5), None, "reported once");
    }
}
