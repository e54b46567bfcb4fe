//! `gearbox_sim`: this project's own messages (`msg/*.msg` at the top of the repository).

use serde::{Deserialize, Serialize};

use super::ros_type;
use super::std_msgs::Header;

// gearbox_sim/VibrationBatch
/// Every accelerometer sample at the full sensor rate, in batches (see `msg/VibrationBatch.msg`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct VibrationBatch {
    /// stamp = time of the first sample, frame_id = sensor frame.
    pub header: Header,
    /// Output data rate, Hz.
    pub sample_rate_hz: f64,
    /// Index of the first sample since the start of the run.
    pub first_sample_index: u64,
    /// Specific force along x, m/s^2 (REP-145).
    pub accel_x_mps2: Vec<f32>,
    /// Specific force along y, m/s^2.
    pub accel_y_mps2: Vec<f32>,
    /// Specific force along z, m/s^2.
    pub accel_z_mps2: Vec<f32>,
    /// Standard deviation of the white noise per sample and axis, m/s^2.
    pub noise_stddev_mps2: f64,
}

ros_type!(
    VibrationBatch,
    "gearbox_sim/msg/VibrationBatch",
    include_str!("../../../../msg/VibrationBatch.msg")
);

// gearbox_sim/GearFaultFeatures
/// Fault features of one window of one channel (see `msg/GearFaultFeatures.msg`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GearFaultFeatures {
    /// stamp = end of the window.
    pub header: Header,
    /// Vibration channel, e.g. `"driver/accel_y"`.
    pub channel: String,
    /// `"driver"` or `"driven"`: the gear the TSA follows.
    pub tracked_gear: String,
    /// Window start since the start of the run, s.
    pub window_start_s: f64,
    /// Window length, s.
    pub window_duration_s: f64,
    /// Samples in the window.
    pub sample_count: u32,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// RMS about the mean, m/s^2.
    pub rms_mps2: f64,
    /// Kurtosis.
    pub kurtosis: f64,
    /// Crest factor.
    pub crest_factor: f64,
    /// Peak-to-peak, m/s^2.
    pub peak_to_peak_mps2: f64,
    /// Skewness.
    pub skewness: f64,
    /// Gear-mesh frequency, Hz.
    pub mesh_frequency_hz: f64,
    /// Tracked shaft rotation frequency, Hz.
    pub tracked_shaft_frequency_hz: f64,
    /// Other shaft rotation frequency, Hz.
    pub other_shaft_frequency_hz: f64,
    /// H, number of mesh harmonics.
    pub mesh_harmonic_count: u32,
    /// K, number of sideband orders per side.
    pub sideband_order_count: u32,
    /// Mesh harmonic amplitudes n = 1..H, m/s^2.
    pub mesh_harmonic_amplitudes_mps2: Vec<f64>,
    /// Sidebands of the tracked shaft, [n in 1..H][k in -K..-1, 1..K] row-major, m/s^2.
    pub sideband_amplitudes_tracked_mps2: Vec<f64>,
    /// Sidebands of the other shaft, same layout, m/s^2.
    pub sideband_amplitudes_other_mps2: Vec<f64>,
    /// Sideband energy ratio.
    pub sideband_energy_ratio: f64,
    /// FM0.
    pub fm0: f64,
    /// FM4.
    pub fm4: f64,
    /// M6A.
    pub m6a: f64,
    /// M8A.
    pub m8a: f64,
    /// NA4.
    pub na4: f64,
    /// NB4.
    pub nb4: f64,
    /// Energy ratio.
    pub energy_ratio: f64,
    /// Sideband level factor.
    pub sideband_level_factor: f64,
    /// Sideband index, m/s^2.
    pub sideband_index: f64,
    /// Envelope-spectrum amplitude at the tracked shaft frequency, m/s^2.
    pub envelope_tracked_shaft_amplitude_mps2: f64,
    /// Whole revolutions of the tracked gear averaged in the TSA.
    pub tsa_revolutions: u32,
}

impl GearFaultFeatures {
    /// Index into the sideband arrays of harmonic `n` (1..=H) and sideband order `k`
    /// (-K..=-1 or 1..=K), per the row-major layout documented in the `.msg`;
    /// `None` when out of range.
    pub fn sideband_position(&self, n: u32, k: i32) -> Option<usize> {
        let h = self.mesh_harmonic_count as i64;
        let kk = self.sideband_order_count as i64;
        let (n, k) = (n as i64, k as i64);
        if n < 1 || n > h || k == 0 || k.abs() > kk {
            return None;
        }
        let column = if k < 0 { k + kk } else { kk + k - 1 };
        usize::try_from((n - 1) * 2 * kk + column).ok()
    }
}

ros_type!(
    GearFaultFeatures,
    "gearbox_sim/msg/GearFaultFeatures",
    include_str!("../../../../msg/GearFaultFeatures.msg")
);

// gearbox_sim/GearFault
/// One active gear fault: kind, gear, tooth (-1 for the whole gear) and its severity in
/// metres (`msg/GearFault.msg`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GearFault {
    /// `crack`, `spall`, `pitting`, `chip`, `missing_tooth` (or a gear-level kind).
    pub kind: String,
    /// `driver` or `driven`.
    pub gear: String,
    /// Faulty tooth, -1 for a fault of the whole gear.
    pub tooth: i32,
    /// Depth, m.
    pub depth_m: f64,
    /// Length, m.
    pub length_m: f64,
    /// Width across the face, m.
    pub width_m: f64,
    /// Number of pits.
    pub count: u32,
    /// Amplitude of a gear-level fault, m.
    pub amplitude_m: f64,
    /// Phase of a gear-level fault, rad.
    pub phase_rad: f64,
}

impl From<&gearbox_sim_core::physics::FaultLabel> for GearFault {
    fn from(label: &gearbox_sim_core::physics::FaultLabel) -> Self {
        Self {
            kind: label.kind.to_string(),
            gear: label.gear.as_str().to_string(),
            tooth: label
                .tooth
                .map_or(-1, |t| i32::try_from(t).unwrap_or(i32::MAX)),
            depth_m: label.depth_m,
            length_m: label.length_m,
            width_m: label.width_m,
            count: label.count,
            amplitude_m: label.amplitude_m,
            phase_rad: label.phase_rad,
        }
    }
}

ros_type!(
    GearFault,
    "gearbox_sim/msg/GearFault",
    include_str!("../../../../msg/GearFault.msg")
);

// gearbox_sim/GearboxState
/// Ground truth of the simulated pair (see `msg/GearboxState.msg`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GearboxState {
    /// stamp = simulation time.
    pub header: Header,
    /// Crack depth, m.
    pub crack_depth_m: f64,
    /// Crack angle, rad.
    pub crack_angle_rad: f64,
    /// `"driver"` or `"driven"`.
    pub cracked_gear: String,
    /// Index of the cracked tooth.
    pub cracked_tooth: u32,
    /// Load torque, N m.
    pub load_torque_nm: f64,
    /// Driver torque, N m.
    pub driver_torque_nm: f64,
    /// Driver speed, rad/s.
    pub driver_speed_rad_s: f64,
    /// Driven speed, rad/s.
    pub driven_speed_rad_s: f64,
    /// Driver angle, rad.
    pub driver_angle_rad: f64,
    /// Driven angle, rad.
    pub driven_angle_rad: f64,
    /// Mesh stiffness, N/m.
    pub mesh_stiffness_n_per_m: f64,
    /// Mesh deflection, m.
    pub mesh_deflection_m: f64,
    /// Mesh force, N.
    pub mesh_force_n: f64,
    /// Tooth pairs in contact.
    pub pairs_in_contact: u8,
    /// Driver teeth in contact.
    pub driver_teeth_in_contact: Vec<u32>,
    /// Driven teeth in contact.
    pub driven_teeth_in_contact: Vec<u32>,
    /// Whether the cracked tooth is in contact.
    pub cracked_tooth_in_contact: bool,
    /// Every active fault (the crack included when its depth is > 0).
    pub faults: Vec<GearFault>,
}

ros_type!(
    GearboxState,
    "gearbox_sim/msg/GearboxState",
    include_str!("../../../../msg/GearboxState.msg")
);

// gearbox_sim/GearSpectrum
/// Amplitude and envelope spectra of one feature window of one channel (see
/// `msg/GearSpectrum.msg`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GearSpectrum {
    /// stamp = end of the window.
    pub header: Header,
    /// Vibration channel, e.g. `"driver/accel_y"`.
    pub channel: String,
    /// Window start since the start of the run, s.
    pub window_start_s: f64,
    /// Window length, s.
    pub window_duration_s: f64,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Samples N transformed.
    pub sample_count: u32,
    /// Bin spacing `sample_rate_hz / N`, Hz.
    pub bin_width_hz: f64,
    /// Gear-mesh frequency, Hz.
    pub mesh_frequency_hz: f64,
    /// Tracked shaft rotation frequency, Hz.
    pub tracked_shaft_frequency_hz: f64,
    /// Other shaft rotation frequency, Hz.
    pub other_shaft_frequency_hz: f64,
    /// One-sided amplitude spectrum, bins 0..=N/2, m/s^2.
    pub amplitude_mps2: Vec<f32>,
    /// One-sided amplitude spectrum of the Hilbert envelope, bins 0..=N/2, m/s^2.
    pub envelope_amplitude_mps2: Vec<f32>,
}

ros_type!(
    GearSpectrum,
    "gearbox_sim/msg/GearSpectrum",
    include_str!("../../../../msg/GearSpectrum.msg")
);
