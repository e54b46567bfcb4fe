//! The lumped-parameter model of the gear pair (docs/design/physics.md section 4, the corrected seed Eq. 17-18).
//!
//! Six degrees of freedom (x, y, theta of each gear) with the rigid-body rotation removed: the
//! torsional coordinates enter only through `u = R_bp theta_p - R_bg theta_g`, so the state has
//! ten entries, laid out as [`State`]:
//!
//! `[x_p, y_p, x_g, y_g, u, x_p', y_p', x_g', y_g', u']` (metres and metres per second;
//! `p` = driver, `g` = driven; y along the line of action, x along the sliding direction).
//!
//! Mesh deflection `delta = y_p - y_g + u`, mesh force `F = k_m (delta + e) + c_m (delta' + e')`
//! (positive in compression, no contact loss; `e` the transmission error of the gears'
//! eccentricity, [`super::eccentricity`], zero by default), and
//!
//! ```text
//! m_p x_p'' + c_b x_p' + k_b x_p = -mu F Z          m_g x_g'' + c_b x_g' + k_b x_g = +mu F Z
//! m_p y_p'' + c_b y_p' + k_b y_p = -F               m_g y_g'' + c_b y_g' + k_b y_g = +F
//! u'' = R_bp (T_p - R_bp F + mu F Xp) / I_p - R_bg (R_bg F - T_g - mu F Xg) / I_g
//! c_m = 2 xi sqrt(k_m I_p I_g / (I_p R_bg^2 + I_g R_bp^2))
//! ```
//!
//! At a given mesh phase the model is linear in the state: `z' = A z + b`, where `A` depends on
//! the mesh phase only through [`MeshCoefficients`] and `b` is the torque forcing, which is
//! proportional to the load torque `T_g` (the driver torque is `T_p = ratio T_g`), plus the
//! eccentricity's force `k_m e + c_m e'` (a known function of the shaft angles and speed).

use super::PhysicsError;
use super::analog_filter::FilterDesign;
use super::compliance::GaussRule;
use super::compliance::Quadrature;
use super::dynamics_params::{DriverTorqueMode, DynamicsParams, FrictionModel};
use super::eccentricity::Eccentricity;
use super::housing::SensorLocation;
use super::involute::{PairGeometry, tooth_of_pair};
use super::mesh_stiffness::{MeshStiffness, lcm};
use super::params::{GearPairParams, GearSide, MaterialParams, ToothCrack};
use super::tooth_fault::ToothFault;

/// Number of state entries of the gear pair alone (the seed's model, no housing).
pub const STATE_LEN: usize = 10;

/// A model state: the gear pair (`[0, 10)`), the rigid housing (`[10, 14)` when modelled),
/// then the linear tail (modes and band-limiting filter states); its length is
/// [`LumpedModel::state_len`].
pub type State = Vec<f64>;

/// Index of the driver x displacement in [`State`]; velocities follow at `+ VELOCITY`.
pub const DRIVER_X: usize = 0;
/// Index of the driver y displacement.
pub const DRIVER_Y: usize = 1;
/// Index of the driven x displacement.
pub const DRIVEN_X: usize = 2;
/// Index of the driven y displacement.
pub const DRIVEN_Y: usize = 3;
/// Index of the relative rotation `u = R_bp theta_p - R_bg theta_g` (m).
pub const RELATIVE_ROTATION: usize = 4;
/// Offset from a displacement index to its velocity index (gear pair).
pub const VELOCITY: usize = 5;
/// Index of the rigid housing's x displacement (when the housing is modelled).
pub const HOUSING_X: usize = 10;
/// Index of the rigid housing's y displacement.
pub const HOUSING_Y: usize = 11;
/// Offset from a housing displacement index to its velocity index.
pub const HOUSING_VELOCITY: usize = 2;
/// State entries of the gear pair and the rigid housing.
pub const HOUSED_MECH_LEN: usize = 14;

/// Mesh deflection `delta = y_p - y_g + u` of a state.
#[inline]
pub fn mesh_deflection_m(state: &[f64]) -> f64 {
    state[DRIVER_Y] - state[DRIVEN_Y] + state[RELATIVE_ROTATION]
}

/// Mesh deflection rate `delta'` of a state.
#[inline]
pub fn mesh_deflection_rate_mps(state: &[f64]) -> f64 {
    state[DRIVER_Y + VELOCITY] - state[DRIVEN_Y + VELOCITY] + state[RELATIVE_ROTATION + VELOCITY]
}

/// What a block of the linear tail of the state is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TailKind {
    /// A filter (design `design` of [`Layout::filter_design`]) of coordinate `input` (an index
    /// into the state; `input_rate` is the index of its rate).
    Filter {
        /// The filtered coordinate.
        input: usize,
        /// Its rate's index.
        input_rate: usize,
        /// Which filter design.
        design: usize,
    },
    /// Structural mode `index` of the housing: `[q, q']`, then the states of each filter that
    /// acts on the modes ([`Layout::mode_filters`]).
    Mode {
        /// Index into the housing's modes.
        index: usize,
    },
}

/// One block of the linear tail: states `[start, start + len)`. The tail is driven by the
/// gear pair and the rigid housing and does not act back on them; blocks do not couple to
/// each other, so the tail's own transition map is block diagonal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailBlock {
    /// First state index.
    pub start: usize,
    /// Number of states.
    pub len: usize,
    /// What the block is.
    pub kind: TailKind,
}

/// Constants of one housing mode, precomputed for the derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ModeConstants {
    omega2: f64,
    two_zeta_omega: f64,
    /// phi_rb / m_r for the bearing forces `[driver x, driver y, driven x, driven y]`.
    gain_per_kg: [f64; 4],
    shape: [f64; 4],
}

/// Where the states of one fitted sensor's analog filter are.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SensorFilterSlots {
    design: usize,
    location: SensorLocation,
    /// Filter start of the x and y coordinate: the gear's centre, or the rigid housing.
    starts: [usize; 2],
    /// (input, input rate) state indices of x and y.
    inputs: [(usize, usize); 2],
    /// Offset of this filter inside each mode block (housing locations only).
    mode_offset: Option<usize>,
    /// Whether rates are computed ([`SensorFilterParams::rates`]).
    rates: bool,
}

/// The state layout and the constants of the housing and the filters.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Whether the rigid housing (and its modes) is modelled.
    pub housing: bool,
    /// Length of the gear pair + rigid housing part (10 or 14).
    pub mech_len: usize,
    /// Length of the whole state.
    pub len: usize,
    /// The tail's blocks, in state order.
    pub blocks: Vec<TailBlock>,
    /// Filter designs: the band-limiting one first (when on), then one per sensor.
    designs: Vec<FilterDesign>,
    /// Design index of the band-limiting filter.
    band_design: Option<usize>,
    /// Band-limiting filter start of `[x_p, y_p, x_g, y_g, x_h, y_h]`.
    filter_of: [Option<usize>; 6],
    /// (design, offset in the mode block) of each filter acting on the modes.
    mode_filters: Vec<(usize, usize)>,
    sensors: Vec<SensorFilterSlots>,
    /// Start of each mode block.
    mode_starts: Vec<usize>,
    modes: Vec<ModeConstants>,
    /// 1 / m_h, k_f, c_f.
    inverse_housing_mass_per_kg: f64,
    mount_stiffness_n_per_m: f64,
    mount_damping_n_s_per_m: f64,
}

/// The rate state of displacement coordinate `input` (gear pair or rigid housing).
fn rate_of(input: usize) -> usize {
    if input >= HOUSING_X {
        input + HOUSING_VELOCITY
    } else {
        input + VELOCITY
    }
}

impl Layout {
    fn new(dynamics: &DynamicsParams) -> Self {
        let housing = dynamics.housing.enabled;
        let band = &dynamics.band_limit;
        let mech_len = if housing { HOUSED_MECH_LEN } else { STATE_LEN };
        let mut designs = Vec::new();
        let band_design = band.enabled.then(|| {
            designs.push(FilterDesign::from_damping_ratios(
                band.cutoff_hz,
                &band.section_damping_ratios(),
            ));
            0
        });
        let mut blocks = Vec::new();
        let mut next = mech_len;
        let mut push_filter = |blocks: &mut Vec<TailBlock>, design: usize, input: usize, len| {
            let start = next;
            blocks.push(TailBlock {
                start,
                len,
                kind: TailKind::Filter {
                    input,
                    input_rate: rate_of(input),
                    design,
                },
            });
            next += len;
            start
        };
        let mut filter_of = [None; 6];
        if let Some(design) = band_design {
            let inputs: &[usize] = if housing {
                &[DRIVER_X, DRIVER_Y, DRIVEN_X, DRIVEN_Y, HOUSING_X, HOUSING_Y]
            } else {
                &[DRIVER_X, DRIVER_Y, DRIVEN_X, DRIVEN_Y]
            };
            let len = designs[design].len();
            for (slot, &input) in inputs.iter().enumerate() {
                filter_of[slot] = Some(push_filter(&mut blocks, design, input, len));
            }
        }
        let mut mode_filters = Vec::new();
        let mut mode_block_len = 2;
        if let Some(design) = band_design {
            mode_filters.push((design, mode_block_len));
            mode_block_len += designs[design].len();
        }
        let mut sensors: Vec<SensorFilterSlots> = Vec::new();
        for sensor in &dynamics.sensor_filters {
            // Two sensors with the same filter on the same body (both on the housing, or on
            // the same gear) see the same filtered coordinates: share the states.
            let same_body =
                |a: SensorLocation, b: SensorLocation| a == b || (a.on_housing() && b.on_housing());
            let twin = dynamics
                .sensor_filters
                .iter()
                .zip(&sensors)
                .find(|(other, _)| {
                    other.cutoff_hz == sensor.cutoff_hz
                        && other.order == sensor.order
                        && same_body(other.location, sensor.location)
                })
                .map(|(_, slots)| *slots);
            if let Some(twin) = twin {
                sensors.push(SensorFilterSlots {
                    location: sensor.location,
                    rates: sensor.rates,
                    ..twin
                });
                continue;
            }
            let design = designs.len();
            designs.push(FilterDesign::butterworth(sensor.cutoff_hz, sensor.order));
            let len = designs[design].len();
            let coordinates = match sensor.location {
                SensorLocation::DriverGearBody => [DRIVER_X, DRIVER_Y],
                SensorLocation::DrivenGearBody => [DRIVEN_X, DRIVEN_Y],
                SensorLocation::DriverBearing | SensorLocation::DrivenBearing => {
                    [HOUSING_X, HOUSING_Y]
                }
            };
            let starts = coordinates.map(|input| push_filter(&mut blocks, design, input, len));
            let mode_offset = (sensor.location.on_housing() && housing).then(|| {
                mode_filters.push((design, mode_block_len));
                mode_block_len += len;
                mode_block_len - len
            });
            sensors.push(SensorFilterSlots {
                design,
                location: sensor.location,
                starts,
                inputs: coordinates.map(|c| (c, rate_of(c))),
                mode_offset,
                rates: sensor.rates,
            });
        }
        let mut mode_starts = Vec::new();
        let mut modes = Vec::new();
        if housing {
            for (index, mode) in dynamics.housing.modes().iter().enumerate() {
                let omega = std::f64::consts::TAU * mode.frequency_hz;
                mode_starts.push(next);
                blocks.push(TailBlock {
                    start: next,
                    len: mode_block_len,
                    kind: TailKind::Mode { index },
                });
                next += mode_block_len;
                modes.push(ModeConstants {
                    omega2: omega * omega,
                    two_zeta_omega: 2.0 * mode.damping_ratio * omega,
                    gain_per_kg: mode.shape.map(|phi| phi / mode.modal_mass_kg),
                    shape: mode.shape,
                });
            }
        }
        Self {
            housing,
            mech_len,
            len: next,
            blocks,
            designs,
            band_design,
            filter_of,
            mode_filters,
            sensors,
            mode_starts,
            modes,
            inverse_housing_mass_per_kg: 1.0 / dynamics.housing.mass_kg,
            mount_stiffness_n_per_m: dynamics.housing.mount_stiffness_n_per_m,
            mount_damping_n_s_per_m: dynamics.housing.mount_damping_n_s_per_m,
        }
    }

    /// Whether the band-limited outputs are computed.
    pub fn band_limited(&self) -> bool {
        self.band_design.is_some()
    }

    /// Number of structural modes.
    pub fn mode_count(&self) -> usize {
        self.modes.len()
    }

    /// State index of mode `r`'s coordinate `q_r` (`q_r'` follows).
    pub fn mode_index(&self, r: usize) -> usize {
        self.mode_starts[r]
    }

    /// Filter design `index` (band-limiting first when on, then one per sensor filter).
    pub fn filter_design(&self, index: usize) -> &FilterDesign {
        &self.designs[index]
    }

    /// Sensor filters in the state.
    pub fn sensor_filter_count(&self) -> usize {
        self.sensors.len()
    }

    /// Band-limited (displacement, acceleration) of slot `[x_p, y_p, x_g, y_g, x_h, y_h]`,
    /// from the state `z` and its derivative `d`; `None` when not band-limited.
    pub fn filtered(&self, slot: usize, z: &[f64], d: &[f64]) -> Option<(f64, f64)> {
        let design = &self.designs[self.band_design?];
        let i = design.output_index(self.filter_of[slot]?);
        Some((z[i], d[i + 1]))
    }

    fn filtered_mode(&self, r: usize, z: &[f64], d: &[f64]) -> (f64, f64) {
        let design = self.band_design.expect("band-limited");
        let offset = self.mode_filters[0].1;
        let i = self.designs[design].output_index(self.mode_starts[r] + offset);
        (z[i], d[i + 1])
    }

    /// Housing displacement and acceleration at `location` (0 driver bearing, 1 driven
    /// bearing) along `axis` (0 x, 1 y): point values `[x, a]` and, when band-limited, the
    /// filtered ones.
    pub fn housing_at(
        &self,
        location: usize,
        axis: usize,
        z: &[f64],
        d: &[f64],
    ) -> ([f64; 2], Option<[f64; 2]>) {
        if !self.housing {
            return ([0.0; 2], self.band_limited().then_some([0.0; 2]));
        }
        let rigid = HOUSING_X + axis;
        let mut point = [z[rigid], d[rigid + HOUSING_VELOCITY]];
        let mut filtered = self.filtered(4 + axis, z, d).map(|(x, a)| [x, a]);
        for (r, mode) in self.modes.iter().enumerate() {
            let phi = mode.shape[2 * location + axis];
            let q = self.mode_starts[r];
            point[0] += phi * z[q];
            point[1] += phi * d[q + 1];
            if let Some(f) = &mut filtered {
                let (x, a) = self.filtered_mode(r, z, d);
                f[0] += phi * x;
                f[1] += phi * a;
            }
        }
        (point, filtered)
    }

    /// What sensor filter `j` passes on along `axis` (0 x, 1 y): the filtered acceleration at
    /// its location and its first two time derivatives `[m/s^2, m/s^3, m/s^4]` (zero unless
    /// the filter computes rates).
    pub fn sensor_kinematics(&self, j: usize, axis: usize, z: &[f64], d: &[f64]) -> [f64; 3] {
        let slots = &self.sensors[j];
        let design = &self.designs[slots.design];
        let location = slots.mode_offset.zip(slots.location.housing_index());
        if !slots.rates {
            // The value alone (every sample on the model grid): one sum over the modes.
            let mut accel = design.output_accel(slots.starts[axis], d);
            if let Some((offset, location)) = location {
                for (mode, &q) in self.modes.iter().zip(&self.mode_starts) {
                    accel += mode.shape[2 * location + axis] * design.output_accel(q + offset, d);
                }
            }
            return [accel, 0.0, 0.0];
        }
        // Each filter's output with its first two rates (sensors off the model grid).
        let (input, rate) = slots.inputs[axis];
        let mut out = design.output_kinematics(slots.starts[axis], input, rate, z, d);
        if let Some((offset, location)) = location {
            for (mode, &q) in self.modes.iter().zip(&self.mode_starts) {
                let phi = mode.shape[2 * location + axis];
                let [w2, w3, w4] = design.output_kinematics(q + offset, q, q + 1, z, d);
                out[0] += phi * w2;
                out[1] += phi * w3;
                out[2] += phi * w4;
            }
        }
        out
    }

    #[inline(always)]
    fn tail_derivative(&self, z: &[f64], bearing_n: &[f64; 4], out: &mut [f64]) {
        for block in &self.blocks {
            let s = block.start;
            match block.kind {
                TailKind::Filter { input, design, .. } => {
                    self.designs[design].derivative(z, z[input], s, out);
                }
                TailKind::Mode { index } => {
                    let m = &self.modes[index];
                    let drive = m.gain_per_kg[0] * bearing_n[0]
                        + m.gain_per_kg[1] * bearing_n[1]
                        + m.gain_per_kg[2] * bearing_n[2]
                        + m.gain_per_kg[3] * bearing_n[3];
                    out[s] = z[s + 1];
                    out[s + 1] = drive - m.two_zeta_omega * z[s + 1] - m.omega2 * z[s];
                    for &(design, offset) in &self.mode_filters {
                        self.designs[design].derivative(z, z[s], s + offset, out);
                    }
                }
            }
        }
    }
}

/// The phase-dependent coefficients of the model at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshCoefficients {
    /// Mesh stiffness k_m (N/m).
    pub stiffness_n_per_m: f64,
    /// Mesh damping c_m (N s/m).
    pub damping_n_s_per_m: f64,
    /// Acceleration of each displacement coordinate per newton of mesh force, in
    /// [`State`] order `[x_p, y_p, x_g, y_g, u]` (friction included), 1/kg.
    pub force_gain_per_kg: [f64; 5],
    /// Pairs in contact (1 or 2).
    pub pairs_in_contact: u8,
    /// Pair indices in contact (entry 0 the newest), in the frame of the mesh-phase argument.
    pub pair_index: [i64; 2],
    /// Transmission error `e` of the eccentricity at this instant (m; 0 without one).
    pub transmission_error_m: f64,
    /// The mesh force it adds, `k_m e + c_m e'` (N; 0 without one).
    pub transmission_error_force_n: f64,
}

/// Which part of a mesh cycle the coefficients jump at, as fractions of one mesh cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct JumpPhases {
    /// Sorted fractions in [0, 1): pair entry (0), pair exit (eps - 1) and, with friction, the
    /// pitch-point passage.
    pub fractions: Vec<f64>,
}

/// Mean friction moments over one period, load-share weighted (docs/design/physics.md section 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanFriction {
    /// <Z>, dimensionless.
    pub direction: f64,
    /// <Xp>, m.
    pub driver_arm_m: f64,
    /// <Xg>, m.
    pub driven_arm_m: f64,
}

/// The lumped-parameter model: constant parameters plus the mesh-stiffness engine.
#[derive(Debug, Clone)]
pub struct LumpedModel {
    mesh: MeshStiffness,
    params: DynamicsParams,
    driver_base_radius_m: f64,
    driven_base_radius_m: f64,
    line_of_action_m: f64,
    pitch_point_m: f64,
    mesh_angle_rad: f64,
    reference_angle_rad: f64,
    damping_factor: f64,
    mean_friction: MeanFriction,
    driver_torque_ratio: f64,
    mean_force_per_load_n_per_nm: f64,
    mean_stiffness_n_per_m: f64,
    jumps: JumpPhases,
    /// The jump fractions of the healthy mesh (before the faults' own).
    base_jump_fractions: Vec<f64>,
    /// The teeth named by the faults last set, of any severity (zero included): the samples
    /// where they are in contact are the ones a severity change rebuilds.
    fault_teeth: Vec<(GearSide, u32)>,
    /// 1/m_p, 1/m_g (1/kg): precomputed, the derivative is on the hot path.
    inverse_mass_per_kg: [f64; 2],
    layout: Layout,
    eccentricity: Eccentricity,
    /// z1 / z2: driven angle per driver angle.
    gear_ratio: f64,
    /// The module (m), for the eccentricity's bound.
    module_m: f64,
}

impl LumpedModel {
    /// Builds the model of a gear pair with `cracks` (may be empty).
    pub fn new(
        gears: &GearPairParams,
        material: &MaterialParams,
        cracks: &[ToothCrack],
        dynamics: &DynamicsParams,
    ) -> Result<Self, PhysicsError> {
        let mut mesh = MeshStiffness::new(gears, material, cracks, Quadrature::default())?;
        // The integrators evaluate the stiffness several times per step: interpolate.
        mesh.tabulate();
        Self::from_mesh(mesh, dynamics)
    }

    /// Builds the model around an existing stiffness engine.
    pub fn from_mesh(mesh: MeshStiffness, dynamics: &DynamicsParams) -> Result<Self, PhysicsError> {
        dynamics.validate()?;
        dynamics.housing.validate()?;
        dynamics.band_limit.validate()?;
        dynamics.validate_sensor_filters()?;
        let g: &PairGeometry = mesh.geometry();
        let (ip, ig) = (dynamics.driver_inertia_kg_m2, dynamics.driven_inertia_kg_m2);
        let (rp, rg) = (g.driver.base_radius_m, g.driven.base_radius_m);
        let mut fractions = vec![0.0, g.contact_ratio - 1.0];
        let pitch = g.pitch_point_phase();
        match dynamics.friction_model {
            FrictionModel::PerPair => fractions.push(pitch.rem_euclid(1.0)),
            FrictionModel::Lumped if pitch < 1.0 => fractions.push(pitch),
            _ => {}
        }
        fractions.sort_by(f64::total_cmp);
        fractions.dedup();
        let mut model = Self {
            driver_base_radius_m: rp,
            driven_base_radius_m: rg,
            line_of_action_m: g.line_of_action_m,
            pitch_point_m: g.pitch_point_m,
            mesh_angle_rad: g.mesh_angle_rad(),
            reference_angle_rad: 0.0,
            damping_factor: 2.0
                * dynamics.mesh_damping_ratio
                * (ip * ig / (ip * rg * rg + ig * rp * rp)).sqrt(),
            mean_friction: MeanFriction {
                direction: 0.0,
                driver_arm_m: 0.0,
                driven_arm_m: 0.0,
            },
            driver_torque_ratio: rp / rg,
            mean_force_per_load_n_per_nm: 1.0 / rg,
            mean_stiffness_n_per_m: 0.0,
            base_jump_fractions: fractions.clone(),
            fault_teeth: Vec::new(),
            jumps: JumpPhases { fractions },
            inverse_mass_per_kg: [1.0 / dynamics.driver_mass_kg, 1.0 / dynamics.driven_mass_kg],
            layout: Layout::new(dynamics),
            params: dynamics.clone(),
            eccentricity: Eccentricity::default(),
            gear_ratio: f64::from(g.driver.teeth) / f64::from(g.driven.teeth),
            module_m: 2.0 * g.driver.pitch_radius_m / f64::from(g.driver.teeth),
            mesh,
        };
        model.refresh_jumps();
        model.refresh_means();
        Ok(model)
    }

    /// Replaces the cracks (the crack grows while the gearbox runs). The torque ratio and the
    /// mean stiffness follow; on error nothing changes.
    pub fn set_cracks(&mut self, cracks: &[ToothCrack]) -> Result<(), PhysicsError> {
        self.mesh.set_cracks(cracks)?;
        self.refresh_means();
        Ok(())
    }

    /// Replaces the faults other than cracks (spall, pitting, chip, missing tooth; zero
    /// severity is exactly healthy). The steps are also split where a spall's edge makes the
    /// stiffness jump. On error nothing changes.
    pub fn set_faults(&mut self, faults: &[ToothFault]) -> Result<(), PhysicsError> {
        self.mesh.set_faults(faults)?;
        let mut teeth: Vec<(GearSide, u32)> = faults.iter().map(|f| (f.gear, f.tooth)).collect();
        teeth.sort_by_key(|&(g, t)| (g == GearSide::Driven, t));
        teeth.dedup();
        self.fault_teeth = teeth;
        self.refresh_jumps();
        self.refresh_means();
        Ok(())
    }

    /// The teeth named by the faults last set (any severity), sorted.
    pub fn fault_teeth(&self) -> &[(GearSide, u32)] {
        &self.fault_teeth
    }

    /// The phases of a mesh cycle where the steps are split, sorted fractions in [0, 1).
    pub fn jump_fractions(&self) -> &[f64] {
        &self.jumps.fractions
    }

    /// Sets the gears' eccentricity (zero amplitudes are exactly healthy). A non-zero one makes
    /// the period whole revolutions of both gears (lcm(z1, z2) mesh cycles). On error nothing
    /// changes.
    pub fn set_eccentricity(&mut self, eccentricity: Eccentricity) -> Result<(), PhysicsError> {
        eccentricity.validate(self.module_m)?;
        self.eccentricity = eccentricity;
        Ok(())
    }

    /// The gears' eccentricity.
    pub fn eccentricity(&self) -> &Eccentricity {
        &self.eccentricity
    }

    fn refresh_jumps(&mut self) {
        let g = self.mesh.geometry();
        let (start, pitch) = (g.contact_start_m, g.base_pitch_m);
        let mut fractions = self.base_jump_fractions.clone();
        fractions.extend(
            self.mesh
                .fault_jump_positions_m()
                .into_iter()
                .map(|s| ((s - start) / pitch).rem_euclid(1.0)),
        );
        fractions.sort_by(f64::total_cmp);
        fractions.dedup();
        self.jumps = JumpPhases { fractions };
    }

    fn refresh_means(&mut self) {
        self.reference_angle_rad = self.mesh.reference_pair_index() as f64 * self.mesh_angle_rad;
        self.mean_stiffness_n_per_m = self.mesh.mean_stiffness_n_per_m();
        self.mean_friction = self.compute_mean_friction();
        let mu = self.params.friction_coefficient;
        let (rp, rg) = (self.driver_base_radius_m, self.driven_base_radius_m);
        match self.params.driver_torque_mode {
            DriverTorqueMode::Balanced => {
                let force = 1.0 / (rg - mu * self.mean_friction.driven_arm_m);
                self.mean_force_per_load_n_per_nm = force;
                self.driver_torque_ratio = force * (rp - mu * self.mean_friction.driver_arm_m);
            }
            DriverTorqueMode::Ideal => {
                self.driver_torque_ratio = rp / rg;
                self.mean_force_per_load_n_per_nm = 1.0 / rg;
            }
        }
    }

    /// Time (= angle) average of the friction moments over one period, by Gauss-Legendre on
    /// every smooth piece of every mesh cycle.
    fn compute_mean_friction(&self) -> MeanFriction {
        let rule = GaussRule::new(12);
        let cycles = self.mesh.period_mesh_cycles();
        let mut edges = self.jumps.fractions.clone();
        edges.push(1.0);
        let mut sums = [0.0; 3];
        for cycle in 0..cycles {
            for piece in edges.windows(2) {
                let a = (cycle as f64 + piece[0]) * self.mesh_angle_rad;
                let b = (cycle as f64 + piece[1]) * self.mesh_angle_rad;
                for (k, sum) in sums.iter_mut().enumerate() {
                    *sum += rule.integrate(a, b, |phase| {
                        let f = self.friction_moments(self.reference_angle_rad + phase);
                        [f.0, f.1, f.2][k]
                    });
                }
            }
        }
        let period = cycles as f64 * self.mesh_angle_rad;
        MeanFriction {
            direction: sums[0] / period,
            driver_arm_m: sums[1] / period,
            driven_arm_m: sums[2] / period,
        }
    }

    /// (Z, Xp, Xg) at driver angle `contact_angle_rad` (pair 0 enters at 0); right-hand limits.
    fn friction_moments(&self, contact_angle_rad: f64) -> (f64, f64, f64) {
        let contact = self.mesh.contact_at(contact_angle_rad);
        self.friction_of(&contact)
    }

    fn friction_of(&self, contact: &super::mesh_stiffness::MeshContact) -> (f64, f64, f64) {
        let sign = |s: f64| if s < self.pitch_point_m { 1.0 } else { -1.0 };
        let l = self.line_of_action_m;
        match self.params.friction_model {
            FrictionModel::None => (0.0, 0.0, 0.0),
            FrictionModel::Lumped => {
                let s = contact.position_m[0];
                let z = sign(s);
                (z, z * s, z * (l - s))
            }
            FrictionModel::PerPair => {
                let mut out = (0.0, 0.0, 0.0);
                for i in 0..contact.count {
                    let s = contact.position_m[i];
                    // No pair carries load (a missing tooth's gap): no friction.
                    if contact.stiffness_n_per_m == 0.0 {
                        break;
                    }
                    let w = sign(s) * contact.pair_stiffness_n_per_m[i] / contact.stiffness_n_per_m;
                    out.0 += w;
                    out.1 += w * s;
                    out.2 += w * (l - s);
                }
                out
            }
        }
    }

    /// The coefficients at mesh phase `phase_rad`: the driver angle since the reference (cracked)
    /// tooth's pair entered contact. Right-hand limits at the jumps. The gears are taken at rest
    /// for the eccentricity's damper term (`c_m e'`): the integrators use
    /// [`Self::coefficients_at_speed`].
    pub fn coefficients_at(&self, phase_rad: f64) -> MeshCoefficients {
        self.coefficients_at_speed(phase_rad, 0.0)
    }

    /// [`Self::coefficients_at`] with the driver turning at `speed_rad_s` (which only the
    /// eccentricity's rate `e' = de/dtheta_p speed` needs).
    #[inline]
    pub fn coefficients_at_speed(&self, phase_rad: f64, speed_rad_s: f64) -> MeshCoefficients {
        let contact = self.mesh.contact_at(self.reference_angle_rad + phase_rad);
        let (z, xp, xg) = self.friction_of(&contact);
        let p = &self.params;
        let mu = p.friction_coefficient;
        let (rp, rg) = (self.driver_base_radius_m, self.driven_base_radius_m);
        let (ip, ig) = (p.driver_inertia_kg_m2, p.driven_inertia_kg_m2);
        let k = contact.stiffness_n_per_m;
        let damping = self.damping_factor * k.sqrt();
        let (error_m, error_force_n) = if self.eccentricity.is_zero() {
            (0.0, 0.0)
        } else {
            let e = self
                .eccentricity
                .at(self.reference_angle_rad + phase_rad, self.gear_ratio);
            (
                e.error_m,
                k * e.error_m + damping * e.slope_m_per_rad * speed_rad_s,
            )
        };
        MeshCoefficients {
            stiffness_n_per_m: k,
            damping_n_s_per_m: damping,
            force_gain_per_kg: [
                -mu * z / p.driver_mass_kg,
                -1.0 / p.driver_mass_kg,
                mu * z / p.driven_mass_kg,
                1.0 / p.driven_mass_kg,
                -(rp * rp / ip + rg * rg / ig) + mu * (rp * xp / ip + rg * xg / ig),
            ],
            pairs_in_contact: contact.count as u8,
            pair_index: [
                contact.pair_index[0] - self.mesh.reference_pair_index(),
                contact.pair_index[1] - self.mesh.reference_pair_index(),
            ],
            transmission_error_m: error_m,
            transmission_error_force_n: error_force_n,
        }
    }

    /// `z' = A z + b` for coefficients `c`, with `forcing_mps2` the torque forcing of `u''`
    /// ([`Self::torque_forcing_mps2`]), written to `out` (both of length [`Self::state_len`]).
    #[inline(always)]
    pub fn derivative_into(
        &self,
        c: &MeshCoefficients,
        z: &[f64],
        forcing_mps2: f64,
        out: &mut [f64],
    ) {
        let force = Self::mesh_force_n(c, z);
        let p = &self.params;
        let kb = p.bearing_stiffness_n_per_m;
        let cb = p.bearing_damping_n_s_per_m;
        let [inv_mp, inv_mg] = self.inverse_mass_per_kg;
        let g = &c.force_gain_per_kg;
        out[..5].copy_from_slice(&z[5..10]);
        out[9] = g[4] * force + forcing_mps2;
        let layout = &self.layout;
        if !layout.housing {
            // The seed's model, operation for operation.
            out[5] = -(kb * z[0] + cb * z[5]) * inv_mp + g[0] * force;
            out[6] = -(kb * z[1] + cb * z[6]) * inv_mp + g[1] * force;
            out[7] = -(kb * z[2] + cb * z[7]) * inv_mg + g[2] * force;
            out[8] = -(kb * z[3] + cb * z[8]) * inv_mg + g[3] * force;
            if layout.len > STATE_LEN {
                layout.tail_derivative(z, &[0.0; 4], out);
            }
            return;
        }
        let (xh, yh, vxh, vyh) = (z[10], z[11], z[12], z[13]);
        // Bearing forces on the housing (= minus those on the gears), [p x, p y, g x, g y].
        let bearing = [
            kb * (z[0] - xh) + cb * (z[5] - vxh),
            kb * (z[1] - yh) + cb * (z[6] - vyh),
            kb * (z[2] - xh) + cb * (z[7] - vxh),
            kb * (z[3] - yh) + cb * (z[8] - vyh),
        ];
        out[5] = -bearing[0] * inv_mp + g[0] * force;
        out[6] = -bearing[1] * inv_mp + g[1] * force;
        out[7] = -bearing[2] * inv_mg + g[2] * force;
        out[8] = -bearing[3] * inv_mg + g[3] * force;
        let (kf, cf) = (
            layout.mount_stiffness_n_per_m,
            layout.mount_damping_n_s_per_m,
        );
        let inv_mh = layout.inverse_housing_mass_per_kg;
        out[10] = vxh;
        out[11] = vyh;
        out[12] = (bearing[0] + bearing[2] - kf * xh - cf * vxh) * inv_mh;
        out[13] = (bearing[1] + bearing[3] - kf * yh - cf * vyh) * inv_mh;
        layout.tail_derivative(z, &bearing, out);
    }

    /// [`Self::derivative_into`] into a new state (convenience; allocates).
    pub fn derivative(&self, c: &MeshCoefficients, z: &[f64], forcing_mps2: f64) -> State {
        let mut out = vec![0.0; self.layout.len];
        self.derivative_into(c, z, forcing_mps2, &mut out);
        out
    }

    /// Length of this model's state.
    pub fn state_len(&self) -> usize {
        self.layout.len
    }

    /// The state layout (housing, modes, band-limiting filter).
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Bearing forces on the housing (or on the ground without one), N:
    /// `[driver x, driver y, driven x, driven y]`.
    pub fn bearing_forces_n(&self, z: &[f64]) -> [f64; 4] {
        let p = &self.params;
        let (kb, cb) = (p.bearing_stiffness_n_per_m, p.bearing_damping_n_s_per_m);
        let (xh, yh, vxh, vyh) = if self.layout.housing {
            (z[10], z[11], z[12], z[13])
        } else {
            (0.0, 0.0, 0.0, 0.0)
        };
        [
            kb * (z[0] - xh) + cb * (z[5] - vxh),
            kb * (z[1] - yh) + cb * (z[6] - vyh),
            kb * (z[2] - xh) + cb * (z[7] - vxh),
            kb * (z[3] - yh) + cb * (z[8] - vyh),
        ]
    }

    /// Mesh force `F = k_m (delta + e) + c_m (delta' + e')` (N).
    #[inline(always)]
    pub fn mesh_force_n(c: &MeshCoefficients, z: &[f64]) -> f64 {
        let force = c.stiffness_n_per_m * mesh_deflection_m(z)
            + c.damping_n_s_per_m * mesh_deflection_rate_mps(z);
        // Added only when present, so that the healthy engine's arithmetic is unchanged.
        if c.transmission_error_force_n != 0.0 {
            force + c.transmission_error_force_n
        } else {
            force
        }
    }

    /// [`Self::static_state`] at mesh phase `phase_rad` and driver speed `speed_rad_s`: with an
    /// eccentricity the relative rotation also takes up the transmission error (`u -= e`,
    /// `u' -= e'`), so that the run starts without a jolt of `k_m e`.
    pub fn static_state_at(&self, load_torque_nm: f64, phase_rad: f64, speed_rad_s: f64) -> State {
        let mut z = self.static_state(load_torque_nm);
        if !self.eccentricity.is_zero() {
            let e = self
                .eccentricity
                .at(self.reference_angle_rad + phase_rad, self.gear_ratio);
            z[RELATIVE_ROTATION] -= e.error_m;
            z[RELATIVE_ROTATION + VELOCITY] -= e.slope_m_per_rad * speed_rad_s;
        }
        z
    }

    /// The constant part of `u''` per newton metre of load torque:
    /// `R_bp ratio / I_p + R_bg / I_g` (1/(kg m)).
    pub fn forcing_per_load_mps2_per_nm(&self) -> f64 {
        let p = &self.params;
        self.driver_base_radius_m * self.driver_torque_ratio / p.driver_inertia_kg_m2
            + self.driven_base_radius_m / p.driven_inertia_kg_m2
    }

    /// The torque forcing of `u''` at load torque `load_torque_nm` (m/s^2).
    pub fn torque_forcing_mps2(&self, load_torque_nm: f64) -> f64 {
        load_torque_nm * self.forcing_per_load_mps2_per_nm()
    }

    /// Driver torque T_p for load torque T_g (balanced or ideal, see [`DriverTorqueMode`]).
    pub fn driver_torque_nm(&self, load_torque_nm: f64) -> f64 {
        self.driver_torque_ratio * load_torque_nm
    }

    /// The mean mesh force F_bar for load torque T_g (N).
    pub fn mean_mesh_force_n(&self, load_torque_nm: f64) -> f64 {
        self.mean_force_per_load_n_per_nm * load_torque_nm
    }

    /// The mean mesh stiffness over one period (N/m).
    pub fn mean_stiffness_n_per_m(&self) -> f64 {
        self.mean_stiffness_n_per_m
    }

    /// The load-share weighted mean friction moments.
    pub fn mean_friction(&self) -> MeanFriction {
        self.mean_friction
    }

    /// Static deflection under the mean mesh force with the mean stiffness and mean friction
    /// (the initial state, docs/design/physics.md section 4). The bearing forces on the housing
    /// cancel (the mesh force is internal), so the rigid housing stays at 0; each mode takes its
    /// static deflection `sum_b phi_rb F_b / (m_r w_r^2)`; each filter the value of its input.
    pub fn static_state(&self, load_torque_nm: f64) -> State {
        let force = self.mean_mesh_force_n(load_torque_nm);
        let kb = self.params.bearing_stiffness_n_per_m;
        let friction = self.params.friction_coefficient * force * self.mean_friction.direction;
        let deflection = force / self.mean_stiffness_n_per_m;
        let y_p = -force / kb;
        let y_g = force / kb;
        let mut z = vec![0.0; self.layout.len];
        z[DRIVER_X] = -friction / kb;
        z[DRIVER_Y] = y_p;
        z[DRIVEN_X] = friction / kb;
        z[DRIVEN_Y] = y_g;
        z[RELATIVE_ROTATION] = deflection - y_p + y_g;
        let layout = &self.layout;
        let bearing = self.bearing_forces_n(&z);
        for block in &layout.blocks {
            match block.kind {
                TailKind::Filter { input, design, .. } => {
                    let value = z[input];
                    layout.designs[design].settle(&mut z, block.start, value);
                }
                TailKind::Mode { index } => {
                    let m = &layout.modes[index];
                    let q = (0..4).map(|b| m.gain_per_kg[b] * bearing[b]).sum::<f64>() / m.omega2;
                    z[block.start] = q;
                    for &(design, offset) in &layout.mode_filters {
                        layout.designs[design].settle(&mut z, block.start + offset, q);
                    }
                }
            }
        }
        z
    }

    /// Where in a mesh cycle the coefficients jump.
    pub fn jump_phases(&self) -> &JumpPhases {
        &self.jumps
    }

    /// Driver angle of one mesh cycle, 2 pi / z1 (rad).
    pub fn mesh_angle_rad(&self) -> f64 {
        self.mesh_angle_rad
    }

    /// Mesh cycles after which the coefficients repeat: one revolution of the cracked gear,
    /// or the faults' common period; with an eccentricity, whole revolutions of both gears.
    pub fn period_mesh_cycles(&self) -> u64 {
        let period = self.mesh.period_mesh_cycles();
        if self.eccentricity.is_zero() {
            period
        } else {
            let (z1, z2) = self.teeth();
            lcm(period, lcm(u64::from(z1), u64::from(z2)))
        }
    }

    /// Driver angle of one period (rad).
    pub fn period_angle_rad(&self) -> f64 {
        self.period_mesh_cycles() as f64 * self.mesh_angle_rad
    }

    /// The stiffness engine.
    pub fn mesh(&self) -> &MeshStiffness {
        &self.mesh
    }

    /// The dynamic parameters.
    pub fn params(&self) -> &DynamicsParams {
        &self.params
    }

    /// Teeth of (driver, driven).
    pub fn teeth(&self) -> (u32, u32) {
        let g = self.mesh.geometry();
        (g.driver.teeth, g.driven.teeth)
    }

    /// Driver and driven tooth of pair `pair_index` (in the phase frame of [`Self::coefficients_at`]).
    pub fn teeth_of_pair(&self, pair_index: i64) -> (u32, u32) {
        let (z1, z2) = self.teeth();
        let j = pair_index + self.mesh.reference_pair_index();
        (tooth_of_pair(j, z1), tooth_of_pair(j, z2))
    }

    /// True when pair `pair_index` (phase frame) contains a cracked tooth (any depth).
    pub fn pair_has_cracked_tooth(&self, pair_index: i64) -> bool {
        let (driver, driven) = self.teeth_of_pair(pair_index);
        self.mesh.cracks().any(|c| match c.gear {
            GearSide::Driver => c.tooth == driver,
            GearSide::Driven => c.tooth == driven,
        })
    }

    /// Whether pair `pair_index` has a tooth named by a fault (of any severity).
    pub fn pair_has_faulted_tooth(&self, pair_index: i64) -> bool {
        if self.fault_teeth.is_empty() {
            return false;
        }
        let (driver, driven) = self.teeth_of_pair(pair_index);
        self.fault_teeth.iter().any(|&(gear, tooth)| match gear {
            GearSide::Driver => tooth == driver,
            GearSide::Driven => tooth == driven,
        })
    }

    /// Base radii (driver, driven) in m.
    pub fn base_radii_m(&self) -> (f64, f64) {
        (self.driver_base_radius_m, self.driven_base_radius_m)
    }
}
