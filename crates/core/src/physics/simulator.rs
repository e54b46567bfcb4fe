//! The dynamics run: the lumped model driven by an input schedule, one output sample at a time.
//!
//! Time `t = 0` is the first output sample; the run starts `settling_time_s` earlier from the
//! static deflection and those samples are not output. The mesh phase (driver angle since the
//! cracked tooth's pair entered contact) is `Omega (t - mesh_phase_s)` at constant speed, so a
//! pair enters at `t = mesh_phase_s + j T_mesh` (half a sample after an output instant by
//! default, so that no jump falls on an output sample). Inputs (torque, crack depth, speed) are
//! read at sample boundaries; a setter takes effect at the next sample boundary and replaces
//! the schedule of that input by the constant it sets. Memory is flat: nothing grows with the
//! length of a run.

use super::PhysicsError;
use super::analog_filter::MAX_SENSOR_FILTERS;
use super::fluctuation::InputFluctuation;
use super::housing::SensorLocation;
use super::inputs::{DRIVER_SPEED_RPM, InputSchedule, LOAD_TORQUE_NM, Profile};
use super::integrator::{SampleSpan, SplitStepRk4};
use super::lumped_model::{
    DRIVEN_X, DRIVEN_Y, DRIVER_X, DRIVER_Y, HOUSING_VELOCITY, HOUSING_X, HOUSING_Y, LumpedModel,
    MeshCoefficients, RELATIVE_ROTATION, STATE_LEN, State, VELOCITY, mesh_deflection_m,
};
use super::off_grid::{
    MAX_CLOCK_DENOMINATOR, OffGridClock, OffGridSample, clock_outputs, partial_integrators,
    partial_spans,
};
use super::params::ToothCrack;
use super::tooth_fault::ToothFault;
use super::transition::TransitionTable;

/// Which integrator produces the samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorMode {
    /// Precomputed per-sample transition maps at constant speed (the split-step RK4 applied to
    /// the identity), general split-step RK4 while the speed changes or when a period does not
    /// hold a whole number of samples (default).
    Fast,
    /// The split-step RK4 run live on every sample.
    Reference,
}

impl IntegratorMode {
    /// The name used in parameters and flags.
    pub fn as_str(self) -> &'static str {
        match self {
            IntegratorMode::Fast => "fast",
            IntegratorMode::Reference => "reference",
        }
    }

    /// Parses `fast` or `reference`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "fast" => Some(IntegratorMode::Fast),
            "reference" => Some(IntegratorMode::Reference),
            _ => None,
        }
    }
}

/// Settings of a dynamics run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimulationParams {
    /// Output sample rate in Hz (default: 20000). A sensor model that wants acceleration on a
    /// finer grid asks for that rate here (e.g. 320000 with `oversampling` 1: the same step).
    pub sample_rate_hz: f64,
    /// Simulated time before the first output sample, dropped from the outputs, in s
    /// (default: 0.2; transients decay in about 10 ms).
    pub settling_time_s: f64,
    /// Time after an output instant at which the cracked tooth's pair enters contact, in s
    /// (default: 25e-6, half a 20 kHz sample).
    pub mesh_phase_s: f64,
    /// Integrator (default: fast).
    pub integrator: IntegratorMode,
    /// RK4 steps per output sample: the step is `1 / (sample_rate_hz * oversampling)`
    /// (default: 16, i.e. h = 1/320 kHz at 20 kHz).
    pub oversampling: u32,
    /// A scheduled crack depth is applied once it differs from the depth in effect by at least
    /// this much, in m (default: 1e-6; each application rebuilds the cracked tooth's tables).
    pub crack_depth_resolution_m: f64,
}

impl Default for SimulationParams {
    fn default() -> Self {
        Self {
            sample_rate_hz: 20_000.0,
            settling_time_s: 0.2,
            mesh_phase_s: 25e-6,
            integrator: IntegratorMode::Fast,
            oversampling: 16,
            crack_depth_resolution_m: 1e-6,
        }
    }
}

impl SimulationParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), PhysicsError> {
        let checks: [(&'static str, f64, f64, f64, &'static str); 4] = [
            (
                "sample_rate_hz",
                self.sample_rate_hz,
                100.0,
                1e8,
                "100..1e8 Hz",
            ),
            (
                "settling_time_s",
                self.settling_time_s,
                0.0,
                1e4,
                "0..1e4 s",
            ),
            ("mesh_phase_s", self.mesh_phase_s, -1e3, 1e3, "-1e3..1e3 s"),
            (
                "crack_depth_resolution_m",
                self.crack_depth_resolution_m,
                0.0,
                1e-3,
                "0..1e-3 m",
            ),
        ];
        for (field, value, min, max, expected) in checks {
            if !(value.is_finite() && value >= min && value <= max) {
                return Err(PhysicsError::OutOfRange {
                    field,
                    value,
                    expected,
                });
            }
        }
        if !(1..=4096).contains(&self.oversampling) {
            return Err(PhysicsError::OutOfRange {
                field: "oversampling",
                value: f64::from(self.oversampling),
                expected: "1..=4096 steps per sample",
            });
        }
        Ok(())
    }

    /// Output sample period (s).
    pub fn sample_period_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }
}

/// One output sample. Displacements in m, velocities in m/s, accelerations in m/s^2 (x along
/// the sliding direction, y along the line of action; `u = R_bp theta_p - R_bg theta_g`).
///
/// Two kinds of values: **point samples** (the response at the sample instant, as the seed
/// paper samples it: `driver_*`, `driven_*`, `housing_point_*`; they alias the content above
/// half the output rate) and **band-limited** values (`band_limited_*`: the response through
/// the model's Butterworth low-pass, whose states are integrated with the model, so they do
/// not depend on the output rate or the integrator's grid; zero when `band_limit.enabled` is
/// false, see `band_limited`). Housing values are zero without a housing.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DynamicsSample {
    /// Time since the first output sample, s.
    pub time_s: f64,
    /// Driver (x, y) displacement.
    pub driver_displacement_m: [f64; 2],
    /// Driven (x, y) displacement.
    pub driven_displacement_m: [f64; 2],
    /// Driver (x, y) velocity.
    pub driver_velocity_mps: [f64; 2],
    /// Driven (x, y) velocity.
    pub driven_velocity_mps: [f64; 2],
    /// Driver (x, y) acceleration.
    pub driver_accel_mps2: [f64; 2],
    /// Driven (x, y) acceleration.
    pub driven_accel_mps2: [f64; 2],
    /// Relative rotation u, its rate and acceleration.
    pub relative_rotation_m: [f64; 3],
    /// Mesh deflection delta (m).
    pub mesh_deflection_m: f64,
    /// Mesh force F (N).
    pub mesh_force_n: f64,
    /// Mesh stiffness k_m (N/m).
    pub mesh_stiffness_n_per_m: f64,
    /// Transmission error of the gears' eccentricity along the line of action, m (0 without
    /// one; the mesh force is `k_m (delta + e) + c_m (delta' + e')`).
    pub transmission_error_m: f64,
    /// Nominal (tachometer) driver angle, unwrapped, from the cracked pair's entry (rad).
    pub driver_angle_rad: f64,
    /// Nominal driven angle, `driver_angle_rad z1 / z2` (rad).
    pub driven_angle_rad: f64,
    /// Driver speed (rad/s).
    pub driver_speed_rad_s: f64,
    /// Pairs in contact (1 or 2).
    pub pairs_in_contact: u8,
    /// (driver tooth, driven tooth) of the newest pair in contact.
    pub newest_pair_teeth: (u32, u32),
    /// (driver tooth, driven tooth) of the older pair (meaningful when 2 pairs are in contact).
    pub older_pair_teeth: (u32, u32),
    /// Whether a cracked tooth is in contact.
    pub cracked_pair_in_contact: bool,
    /// Crack depth in effect (m).
    pub crack_depth_m: f64,
    /// Load torque on the driven gear (N m).
    pub load_torque_nm: f64,
    /// Rigid housing (x, y) displacement, point sample (m).
    pub housing_rigid_displacement_m: [f64; 2],
    /// Rigid housing (x, y) velocity, point sample (m/s).
    pub housing_rigid_velocity_mps: [f64; 2],
    /// Housing (x, y) displacement at `[driver bearing, driven bearing]`: rigid motion plus
    /// the structural modes, point sample (m).
    pub housing_point_displacement_m: [[f64; 2]; 2],
    /// Housing (x, y) acceleration at `[driver bearing, driven bearing]`, point sample (m/s^2).
    pub housing_point_accel_mps2: [[f64; 2]; 2],
    /// Bearing forces on the housing (or ground) `[driver x, driver y, driven x, driven y]` (N).
    pub bearing_forces_n: [f64; 4],
    /// Whether the `band_limited_*` values are computed.
    pub band_limited: bool,
    /// Band-limited driver (x, y) displacement (m).
    pub band_limited_driver_displacement_m: [f64; 2],
    /// Band-limited driven (x, y) displacement (m).
    pub band_limited_driven_displacement_m: [f64; 2],
    /// Band-limited driver (x, y) acceleration (m/s^2).
    pub band_limited_driver_accel_mps2: [f64; 2],
    /// Band-limited driven (x, y) acceleration (m/s^2).
    pub band_limited_driven_accel_mps2: [f64; 2],
    /// Band-limited housing (x, y) displacement at `[driver bearing, driven bearing]` (m).
    pub band_limited_housing_displacement_m: [[f64; 2]; 2],
    /// Band-limited housing (x, y) acceleration at `[driver bearing, driven bearing]` (m/s^2).
    pub band_limited_housing_accel_mps2: [[f64; 2]; 2],
    /// What each sensor filter in the state passes on (`DynamicsParams::sensor_filters`, in
    /// order; zero for filters not modelled): the (x, y) acceleration at the sensor's location
    /// through its analog anti-alias filter, `[value m/s^2, rate m/s^3, second rate m/s^4]`.
    pub sensor_filtered_accel: [[[f64; 3]; 2]; MAX_SENSOR_FILTERS],
}

impl DynamicsSample {
    /// The measured acceleration at `location` (x, y, z = 0: the model is planar), m/s^2:
    /// band-limited when the model band-limits, else the point sample. This is what a sensor
    /// mounted there takes as its input.
    pub fn accel_mps2_at(&self, location: SensorLocation) -> [f64; 3] {
        let [x, y] = if self.band_limited {
            match location {
                SensorLocation::DriverBearing => self.band_limited_housing_accel_mps2[0],
                SensorLocation::DrivenBearing => self.band_limited_housing_accel_mps2[1],
                SensorLocation::DriverGearBody => self.band_limited_driver_accel_mps2,
                SensorLocation::DrivenGearBody => self.band_limited_driven_accel_mps2,
            }
        } else {
            self.point_accel_mps2_at(location)
        };
        [x, y, 0.0]
    }

    /// The point-sampled (x, y) acceleration at `location`, m/s^2.
    pub fn point_accel_mps2_at(&self, location: SensorLocation) -> [f64; 2] {
        match location {
            SensorLocation::DriverBearing => self.housing_point_accel_mps2[0],
            SensorLocation::DrivenBearing => self.housing_point_accel_mps2[1],
            SensorLocation::DriverGearBody => self.driver_accel_mps2,
            SensorLocation::DrivenGearBody => self.driven_accel_mps2,
        }
    }

    /// The housing's measured (x, y, z = 0) acceleration at `location` (a housing location;
    /// a gear-body location gives that gear's), m/s^2. See [`Self::accel_mps2_at`].
    pub fn housing_accel_mps2(&self, location: SensorLocation) -> [f64; 3] {
        self.accel_mps2_at(location)
    }
}

/// The shape of the primary crack; its depth is an input.
#[derive(Debug, Clone, PartialEq)]
pub struct CrackShape {
    /// The crack as configured; `depth_profile_m` holds the relative depths (max 1) of its
    /// face-width strips.
    pub template: ToothCrack,
    /// Further cracks with fixed depths.
    pub others: Vec<ToothCrack>,
}

impl CrackShape {
    /// The cracks at primary depth `depth_m`.
    pub fn cracks_at(&self, depth_m: f64) -> Vec<ToothCrack> {
        let mut primary = self.template.clone();
        primary.depth_profile_m = primary
            .depth_profile_m
            .iter()
            .map(|r| r * depth_m)
            .collect();
        let mut cracks = vec![primary];
        cracks.extend(self.others.iter().cloned());
        cracks
    }
}

/// Counters of work that is not per-sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SimulatorStats {
    /// Full table builds.
    pub table_builds: u64,
    /// Crack applications.
    pub crack_updates: u64,
    /// Maps rebuilt after crack changes.
    pub maps_rebuilt: u64,
    /// Fault changes applied ([`DynamicsSimulator::set_faults`]).
    pub fault_updates: u64,
    /// Maps rebuilt after fault changes (a whole table counts all its maps).
    pub fault_maps_rebuilt: u64,
    /// Samples produced by the general RK4 in fast mode (speed changing or no table).
    pub fallback_samples: u64,
}

/// Why the fast mode cannot use a table, if it cannot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FastModeStatus {
    /// The table is in use.
    Table,
    /// The speed is changing (general RK4).
    SpeedChanging,
    /// No table fits at this speed (general RK4): no whole number of samples in at most
    /// [`transition::MAX_TABLE_PERIODS`](super::transition::MAX_TABLE_PERIODS) periods (and
    /// [`MAX_TABLE_SAMPLES`](super::transition::MAX_TABLE_SAMPLES)), or maps over
    /// [`MAX_TABLE_BYTES`](super::transition::MAX_TABLE_BYTES).
    NonIntegerPeriod,
    /// Reference mode.
    NotFast,
}

/// The dynamics run.
#[derive(Debug, Clone)]
pub struct DynamicsSimulator {
    model: LumpedModel,
    settings: SimulationParams,
    schedule: InputSchedule,
    /// Seeded nuisances on top of the schedule (and of the setters' values).
    fluctuation: InputFluctuation,
    crack_shape: CrackShape,
    integrator: SplitStepRk4,
    table: Option<TransitionTable>,
    table_index: usize,
    state: State,
    /// Scratch: the state at the sample instant (the fast mode's product writes the next state
    /// here and swaps it with `state`), the derivative.
    previous: State,
    derivative: State,
    /// Global sample index; 0 is the first output sample.
    sample_index: i64,
    /// Mesh phase at the current sample, reduced to [0, period).
    phase_rad: f64,
    /// Whole periods in the reduced phase.
    periods: i64,
    load_torque_nm: f64,
    crack_depth_m: f64,
    speed_rad_s: f64,
    next_speed_rad_s: f64,
    forcing_mps2: f64,
    /// Inputs are re-read at samples >= this index.
    inputs_fixed_until: i64,
    torque_override: Option<f64>,
    crack_override: Option<f64>,
    speed_override: Option<f64>,
    stats: SimulatorStats,
    status: FastModeStatus,
    teeth: (u32, u32),
    tooth_base: (u32, u32),
    tooth_base_periods: i64,
    period_angle_rad: f64,
    gear_ratio: f64,
    /// The sensor samples between the model samples, when a sensor clock is off the grid.
    off_grid: Option<OffGridRuntime>,
}

/// What the simulator keeps for an off-grid clock (see [`super::off_grid`]).
#[derive(Debug, Clone)]
struct OffGridRuntime {
    clock: OffGridClock,
    /// The partial spans' RK4 (index `j - 1`), off the fast path.
    integrators: Vec<SplitStepRk4>,
    /// Scratch: the state advanced over a partial span, its derivative, the outputs.
    side: State,
    side_derivative: State,
    values: Vec<f64>,
    /// The clock's samples produced and not yet taken.
    samples: Vec<OffGridSample>,
}

fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * std::f64::consts::TAU / 60.0
}

impl DynamicsSimulator {
    /// Sets up a run: model with the schedule's initial crack, static deflection, fast-mode
    /// table (if any). Call [`Self::settle`] before taking samples (or take them during settling
    /// with [`Self::next_sample`], which starts at the first settling sample).
    pub fn new(
        mut model: LumpedModel,
        settings: SimulationParams,
        schedule: InputSchedule,
        crack_shape: CrackShape,
    ) -> Result<Self, PhysicsError> {
        settings.validate()?;
        schedule.validate()?;
        let h = settings.sample_period_s();
        let settling_samples = (settings.settling_time_s / h).round() as i64;
        let start = -settling_samples;
        let t_start = start as f64 * h;
        let crack_depth_m = schedule.crack_depth_m.value_at(t_start);
        model.set_cracks(&crack_shape.cracks_at(crack_depth_m))?;
        let load = schedule.load_torque_nm.value_at(t_start);
        let speed = rpm_to_rad_s(schedule.driver_speed_rpm.value_at(t_start));
        let period = model.period_angle_rad();
        let phase = (speed * (t_start - settings.mesh_phase_s)).rem_euclid(period);
        let periods = ((speed * (t_start - settings.mesh_phase_s)) / period).floor() as i64;
        let state = model.static_state_at(load, phase, speed);
        let mut sim = Self {
            integrator: SplitStepRk4::new(settings.oversampling),
            table: None,
            table_index: 0,
            previous: state.clone(),
            derivative: state.clone(),
            state,
            sample_index: start,
            phase_rad: phase,
            periods,
            load_torque_nm: load,
            crack_depth_m,
            speed_rad_s: speed,
            next_speed_rad_s: speed,
            forcing_mps2: model.torque_forcing_mps2(load),
            inputs_fixed_until: start,
            torque_override: None,
            crack_override: None,
            speed_override: None,
            stats: SimulatorStats::default(),
            status: FastModeStatus::NotFast,
            teeth: model.teeth(),
            tooth_base: model.teeth_of_pair(periods * model.period_mesh_cycles() as i64),
            tooth_base_periods: periods,
            period_angle_rad: period,
            gear_ratio: f64::from(model.teeth().0) / f64::from(model.teeth().1),
            off_grid: None,
            model,
            settings,
            schedule,
            fluctuation: InputFluctuation::default(),
            crack_shape,
        };
        sim.read_inputs()?;
        Ok(sim)
    }

    /// Adds seeded fluctuations on top of the scheduled speed and load (and of the setters'
    /// values), from the next sample on; re-applies the initial static state when called before
    /// the first sample, so that the run starts at rest under the fluctuated load.
    pub fn set_fluctuation(&mut self, fluctuation: InputFluctuation) -> Result<(), PhysicsError> {
        // Relative deviations: a speed must stay positive, a load must not reverse.
        if fluctuation.speed_peak_bound() >= 0.5 {
            return Err(PhysicsError::InvalidInput {
                field: "speed fluctuation",
                reason: format!(
                    "the peak relative deviation can reach {:.3}; keep it below 0.5",
                    fluctuation.speed_peak_bound()
                ),
            });
        }
        if fluctuation.load_peak_bound() >= 1.0 {
            return Err(PhysicsError::InvalidInput {
                field: "load fluctuation",
                reason: format!(
                    "the peak relative deviation can reach {:.3}; keep it below 1",
                    fluctuation.load_peak_bound()
                ),
            });
        }
        let first_index =
            -((self.settings.settling_time_s / self.settings.sample_period_s()).round() as i64);
        let at_start = self.sample_index == first_index;
        self.fluctuation = fluctuation;
        self.read_inputs()?;
        if at_start {
            self.state = self.model.static_state(self.load_torque_nm);
        }
        Ok(())
    }

    /// The fluctuations in effect.
    pub fn fluctuation(&self) -> &InputFluctuation {
        &self.fluctuation
    }

    /// Runs the settling samples (no output).
    pub fn settle(&mut self) -> Result<(), PhysicsError> {
        while self.sample_index < 0 {
            self.next_sample()?;
        }
        Ok(())
    }

    fn time_of(&self, index: i64) -> f64 {
        index as f64 * self.settings.sample_period_s()
    }

    /// Reads the inputs for the sample starting now; rebuilds what they change.
    fn read_inputs(&mut self) -> Result<(), PhysicsError> {
        let t = self.time_of(self.sample_index);
        let t_next = self.time_of(self.sample_index + 1);
        let mut torque = self
            .torque_override
            .unwrap_or_else(|| self.schedule.load_torque_nm.value_at(t));
        let depth = self
            .crack_override
            .unwrap_or_else(|| self.schedule.crack_depth_m.value_at(t));
        let (mut speed, mut next_speed) = match self.speed_override {
            Some(s) => (s, s),
            None => (
                rpm_to_rad_s(self.schedule.driver_speed_rpm.value_at(t)),
                rpm_to_rad_s(self.schedule.driver_speed_rpm.value_at(t_next)),
            ),
        };
        // The nuisances scale the scheduled values; none (the default) leaves them untouched.
        let fluctuation = &self.fluctuation;
        let (speed_varies, load_varies) = (fluctuation.speed_varies(), fluctuation.load_varies());
        if speed_varies {
            speed *= 1.0 + fluctuation.speed_deviation_at(t);
            next_speed *= 1.0 + fluctuation.speed_deviation_at(t_next);
        }
        if load_varies {
            let driver_angle_rad = self.periods as f64 * self.period_angle_rad + self.phase_rad;
            torque *= 1.0 + fluctuation.load_deviation_at(t, driver_angle_rad, self.gear_ratio);
        }
        let resolution = self.settings.crack_depth_resolution_m;
        // Apply once the change reaches the resolution, and always where the profile is flat
        // (so that its final value is reached exactly).
        let settled =
            self.crack_override.is_some() || self.schedule.crack_depth_m.constant_until_s(t) > t;
        if depth != self.crack_depth_m
            && ((depth - self.crack_depth_m).abs() >= resolution || settled)
        {
            self.apply_crack(depth)?;
        }
        self.load_torque_nm = torque;
        self.forcing_mps2 = self.model.torque_forcing_mps2(torque);
        self.speed_rad_s = speed;
        self.next_speed_rad_s = next_speed;
        self.update_table();
        // The first sample whose inputs may differ from these: torque and depth are read at
        // t_m, the speed at t_m and t_{m+1}. Re-reading early is harmless, so round down.
        let h = self.settings.sample_period_s();
        let first_index_at = |p: &Profile, overridden: bool, lookahead: i64| {
            if overridden {
                return i64::MAX;
            }
            let horizon = p.constant_until_s(t);
            if horizon.is_infinite() {
                i64::MAX
            } else {
                (horizon / h - 1e-6).ceil() as i64 - lookahead
            }
        };
        let reread = first_index_at(
            &self.schedule.load_torque_nm,
            self.torque_override.is_some(),
            0,
        )
        .min(first_index_at(
            &self.schedule.crack_depth_m,
            self.crack_override.is_some(),
            0,
        ))
        .min(first_index_at(
            &self.schedule.driver_speed_rpm,
            self.speed_override.is_some(),
            1,
        ));
        self.inputs_fixed_until = if speed_varies || load_varies {
            self.sample_index + 1
        } else {
            reread.max(self.sample_index + 1)
        };
        Ok(())
    }

    fn apply_crack(&mut self, depth_m: f64) -> Result<(), PhysicsError> {
        self.model
            .set_cracks(&self.crack_shape.cracks_at(depth_m))?;
        self.crack_depth_m = depth_m;
        self.stats.crack_updates += 1;
        if let Some(table) = &mut self.table {
            self.stats.maps_rebuilt +=
                table.rebuild_cracked(&self.model, &mut self.integrator) as u64;
        }
        Ok(())
    }

    fn update_table(&mut self) {
        if self.settings.integrator != IntegratorMode::Fast {
            self.status = FastModeStatus::NotFast;
            return;
        }
        if self.speed_rad_s != self.next_speed_rad_s {
            self.table = None;
            self.status = FastModeStatus::SpeedChanging;
            return;
        }
        let h = self.settings.sample_period_s();
        if let Some(table) = &self.table
            && table.speed_rad_s() == self.speed_rad_s
        {
            self.status = FastModeStatus::Table;
            return;
        }
        self.table = TransitionTable::build(
            &self.model,
            &mut self.integrator,
            self.speed_rad_s,
            h,
            self.phase_rad,
        );
        if let (Some(table), Some(off_grid)) = (&mut self.table, &self.off_grid)
            && !table.build_off_grid(&self.model, &off_grid.clock, self.settings.oversampling)
        {
            self.table = None;
        }
        self.table_index = 0;
        self.status = if self.table.is_some() {
            self.stats.table_builds += 1;
            FastModeStatus::Table
        } else {
            FastModeStatus::NonIntegerPeriod
        };
    }

    /// Produces the sample at the current instant and advances to the next.
    pub fn next_sample(&mut self) -> Result<DynamicsSample, PhysicsError> {
        let mut sample = DynamicsSample::default();
        self.next_sample_into(&mut sample)?;
        Ok(sample)
    }

    /// [`Self::next_sample`] writing into `slot` (no copy of the sample on the hot path).
    #[inline]
    pub fn next_sample_into(&mut self, slot: &mut DynamicsSample) -> Result<(), PhysicsError> {
        if self.sample_index >= self.inputs_fixed_until {
            self.read_inputs()?;
        }
        let (phase, periods) = (self.phase_rad, self.periods);
        let span = SampleSpan {
            phase_rad: self.phase_rad,
            speed_start_rad_s: self.speed_rad_s,
            speed_end_rad_s: self.next_speed_rad_s,
            duration_s: self.settings.sample_period_s(),
        };
        let mut table_index = None;
        // After the match `self.previous` holds the state at this sample's instant (the
        // outputs' `z`) and `self.state` the next one.
        let (coefficients, cracked) = match (&self.table, self.status) {
            (Some(table), FastModeStatus::Table) => {
                table_index = Some(self.table_index);
                let map = table.map(self.table_index);
                let (c, cracked) = (map.coefficients, map.cracked_in_contact);
                table.step(
                    self.table_index,
                    &self.state,
                    self.forcing_mps2,
                    &mut self.previous,
                );
                std::mem::swap(&mut self.state, &mut self.previous);
                self.table_index += 1;
                if self.table_index == table.len() {
                    self.table_index = 0;
                    self.periods += table.periods() as i64;
                }
                self.phase_rad = table.phase_of(self.table_index);
                (c, cracked)
            }
            _ => {
                self.previous.copy_from_slice(&self.state);
                if self.settings.integrator == IntegratorMode::Fast {
                    self.stats.fallback_samples += 1;
                }
                let c =
                    self.integrator
                        .advance(&self.model, &span, &mut self.state, self.forcing_mps2);
                let period = self.model.period_angle_rad();
                let next = span.phase_rad + span.phase_advance_rad();
                if next >= period {
                    self.periods += (next / period).floor() as i64;
                    self.phase_rad = next.rem_euclid(period);
                } else {
                    self.phase_rad = next;
                }
                let cracked = (0..c.pairs_in_contact as usize)
                    .any(|p| self.model.pair_has_cracked_tooth(c.pair_index[p]));
                (c, cracked)
            }
        };
        if periods != self.tooth_base_periods {
            self.update_tooth_base(periods);
        }
        let z = std::mem::take(&mut self.previous);
        self.output(slot, &z, &coefficients, cracked, phase, periods);
        if self.off_grid.is_some() {
            self.off_grid_samples(slot, &z, &span, table_index, periods);
        }
        self.previous = z;
        self.sample_index += 1;
        Ok(())
    }

    /// Produces the off-grid clock's samples in this sample (`z` the state at its start).
    fn off_grid_samples(
        &mut self,
        sample: &DynamicsSample,
        z: &[f64],
        span: &SampleSpan,
        table_index: Option<usize>,
        periods: i64,
    ) {
        let Some(off_grid) = &mut self.off_grid else {
            return;
        };
        let q = off_grid.clock.sensor_samples;
        let h = self.settings.sample_period_s();
        let layout = self.model.layout();
        for (n, j) in off_grid.clock.instants_in(self.sample_index) {
            let mut filtered_mps2 = [[0.0; 2]; MAX_SENSOR_FILTERS];
            let tau_s = j as f64 * h / q as f64;
            if j == 0 {
                for &slot in &off_grid.clock.slots {
                    let f = &sample.sensor_filtered_accel[slot];
                    filtered_mps2[slot] = [f[0][0], f[1][0]];
                }
            } else {
                let values = &mut off_grid.values;
                match (table_index, &self.table) {
                    (Some(index), Some(table)) => {
                        table.off_grid_outputs(index, j as usize, z, self.forcing_mps2, values)
                    }
                    _ => {
                        // The same partial span integrated from the state.
                        let (partial, at_instant) = partial_spans(span, j, q);
                        let integrator = &mut off_grid.integrators[j as usize - 1];
                        off_grid.side.copy_from_slice(z);
                        integrator.advance(
                            &self.model,
                            &partial,
                            &mut off_grid.side,
                            self.forcing_mps2,
                        );
                        let c = integrator.start_coefficients(&self.model, &at_instant);
                        self.model.derivative_into(
                            &c,
                            &off_grid.side,
                            self.forcing_mps2,
                            &mut off_grid.side_derivative,
                        );
                        clock_outputs(
                            layout,
                            &off_grid.clock.slots,
                            &off_grid.side,
                            &off_grid.side_derivative,
                            values,
                        );
                    }
                }
                for (s, &slot) in off_grid.clock.slots.iter().enumerate() {
                    filtered_mps2[slot] = [values[2 * s], values[2 * s + 1]];
                }
            }
            let driver_angle_rad = periods as f64 * self.period_angle_rad + span.phase_at(tau_s);
            off_grid.samples.push(OffGridSample {
                sensor_index: n,
                filtered_mps2,
                driver_angle_rad,
                driven_angle_rad: driver_angle_rad * self.gear_ratio,
            });
        }
    }

    /// Samples a sensor clock off the model grid from now on ([`super::off_grid`]): each model
    /// sample then also produces the clock's samples in it, taken with
    /// [`Self::take_off_grid_samples`]. The clock's slots must be sensor filters of the model
    /// (without rates: values only).
    pub fn set_off_grid_clock(&mut self, clock: OffGridClock) -> Result<(), PhysicsError> {
        let filters = self.model.layout().sensor_filter_count();
        if clock.sensor_samples < 2
            || clock.sensor_samples > MAX_CLOCK_DENOMINATOR
            || clock.model_samples == 0
            || clock.slots.is_empty()
            || clock.slots.iter().any(|&slot| slot >= filters)
        {
            return Err(PhysicsError::InvalidInput {
                field: "off-grid clock",
                reason: format!(
                    "{} model samples per {} sensor samples on filter slots {:?} (the model has {filters} sensor filters; 2 to {MAX_CLOCK_DENOMINATOR} sensor samples)",
                    clock.model_samples, clock.sensor_samples, clock.slots
                ),
            });
        }
        let n = self.model.state_len();
        let q = clock.sensor_samples;
        if let Some(table) = &mut self.table
            && !table.build_off_grid(&self.model, &clock, self.settings.oversampling)
        {
            self.table = None;
            self.status = FastModeStatus::NonIntegerPeriod;
        }
        self.off_grid = Some(OffGridRuntime {
            integrators: partial_integrators(self.settings.oversampling, q),
            side: vec![0.0; n],
            side_derivative: vec![0.0; n],
            values: vec![0.0; 2 * clock.slots.len()],
            samples: Vec::new(),
            clock,
        });
        Ok(())
    }

    /// The off-grid clock's samples produced since the last call, in order (empty without a
    /// clock).
    pub fn take_off_grid_samples(&mut self, into: &mut Vec<OffGridSample>) {
        if let Some(off_grid) = &mut self.off_grid {
            into.append(&mut off_grid.samples);
        }
    }

    /// Tooth numbers of pair 0 of the phase frame after `periods` periods.
    fn update_tooth_base(&mut self, periods: i64) {
        let cycles = self.model.period_mesh_cycles() as i64;
        self.tooth_base = self.model.teeth_of_pair(periods * cycles);
        self.tooth_base_periods = periods;
    }

    #[inline]
    fn teeth_of(&self, pair_index: i64) -> (u32, u32) {
        let wrap = |base: u32, teeth: u32| {
            let mut t = pair_index + i64::from(base);
            let z = i64::from(teeth);
            while t < 0 {
                t += z;
            }
            while t >= z {
                t -= z;
            }
            t as u32
        };
        (
            wrap(self.tooth_base.0, self.teeth.0),
            wrap(self.tooth_base.1, self.teeth.1),
        )
    }

    #[inline]
    fn output(
        &mut self,
        slot: &mut DynamicsSample,
        z: &[f64],
        c: &MeshCoefficients,
        cracked: bool,
        phase: f64,
        periods: i64,
    ) {
        self.model
            .derivative_into(c, z, self.forcing_mps2, &mut self.derivative);
        let a = &self.derivative;
        let layout = self.model.layout();
        let housing = layout.housing;
        let mut housing_point_displacement_m = [[0.0; 2]; 2];
        let mut housing_point_accel_mps2 = [[0.0; 2]; 2];
        let mut band_limited_housing_displacement_m = [[0.0; 2]; 2];
        let mut band_limited_housing_accel_mps2 = [[0.0; 2]; 2];
        if housing {
            for location in 0..2 {
                for axis in 0..2 {
                    let (point, filtered) = layout.housing_at(location, axis, z, a);
                    housing_point_displacement_m[location][axis] = point[0];
                    housing_point_accel_mps2[location][axis] = point[1];
                    if let Some([x, acc]) = filtered {
                        band_limited_housing_displacement_m[location][axis] = x;
                        band_limited_housing_accel_mps2[location][axis] = acc;
                    }
                }
            }
        }
        let band = layout.band_limited();
        let filtered = |slot: usize| layout.filtered(slot, z, a).unwrap_or((0.0, 0.0));
        let f = [filtered(0), filtered(1), filtered(2), filtered(3)];
        let mut sensor_filtered_accel = [[[0.0; 3]; 2]; MAX_SENSOR_FILTERS];
        for (j, sensor) in sensor_filtered_accel
            .iter_mut()
            .enumerate()
            .take(layout.sensor_filter_count())
        {
            for (axis, value) in sensor.iter_mut().enumerate() {
                *value = layout.sensor_kinematics(j, axis, z, a);
            }
        }
        let newest = self.teeth_of(c.pair_index[0]);
        let older = self.teeth_of(c.pair_index[1]);
        let driver_angle = periods as f64 * self.period_angle_rad + phase;
        *slot = DynamicsSample {
            time_s: self.time_of(self.sample_index),
            driver_displacement_m: [z[DRIVER_X], z[DRIVER_Y]],
            driven_displacement_m: [z[DRIVEN_X], z[DRIVEN_Y]],
            driver_velocity_mps: [z[DRIVER_X + VELOCITY], z[DRIVER_Y + VELOCITY]],
            driven_velocity_mps: [z[DRIVEN_X + VELOCITY], z[DRIVEN_Y + VELOCITY]],
            driver_accel_mps2: [a[DRIVER_X + VELOCITY], a[DRIVER_Y + VELOCITY]],
            driven_accel_mps2: [a[DRIVEN_X + VELOCITY], a[DRIVEN_Y + VELOCITY]],
            relative_rotation_m: [
                z[RELATIVE_ROTATION],
                z[RELATIVE_ROTATION + VELOCITY],
                a[RELATIVE_ROTATION + VELOCITY],
            ],
            mesh_deflection_m: mesh_deflection_m(z),
            mesh_force_n: LumpedModel::mesh_force_n(c, z),
            mesh_stiffness_n_per_m: c.stiffness_n_per_m,
            transmission_error_m: c.transmission_error_m,
            driver_angle_rad: driver_angle,
            driven_angle_rad: driver_angle * self.gear_ratio,
            driver_speed_rad_s: self.speed_rad_s,
            pairs_in_contact: c.pairs_in_contact,
            newest_pair_teeth: newest,
            older_pair_teeth: older,
            cracked_pair_in_contact: cracked,
            crack_depth_m: self.crack_depth_m,
            load_torque_nm: self.load_torque_nm,
            housing_rigid_displacement_m: if housing {
                [z[HOUSING_X], z[HOUSING_Y]]
            } else {
                [0.0; 2]
            },
            housing_rigid_velocity_mps: if housing {
                [
                    z[HOUSING_X + HOUSING_VELOCITY],
                    z[HOUSING_Y + HOUSING_VELOCITY],
                ]
            } else {
                [0.0; 2]
            },
            housing_point_displacement_m,
            housing_point_accel_mps2,
            bearing_forces_n: self.model.bearing_forces_n(z),
            band_limited: band,
            band_limited_driver_displacement_m: [f[0].0, f[1].0],
            band_limited_driven_displacement_m: [f[2].0, f[3].0],
            band_limited_driver_accel_mps2: [f[0].1, f[1].1],
            band_limited_driven_accel_mps2: [f[2].1, f[3].1],
            band_limited_housing_displacement_m,
            band_limited_housing_accel_mps2,
            sensor_filtered_accel,
        };
    }
}

impl DynamicsSimulator {
    /// Fills `out` with the next samples.
    pub fn fill(&mut self, out: &mut [DynamicsSample]) -> Result<(), PhysicsError> {
        for slot in out {
            self.next_sample_into(slot)?;
        }
        Ok(())
    }

    /// Sets the load torque from the next sample on (replaces its schedule).
    pub fn set_load_torque_nm(&mut self, load_torque_nm: f64) -> Result<(), PhysicsError> {
        if !LOAD_TORQUE_NM.contains(load_torque_nm) {
            return Err(PhysicsError::OutOfRange {
                field: "load_torque_nm",
                value: load_torque_nm,
                expected: LOAD_TORQUE_NM.text,
            });
        }
        self.torque_override = Some(load_torque_nm);
        self.inputs_fixed_until = self.sample_index;
        Ok(())
    }

    /// Sets the primary crack depth from the next sample on (replaces its schedule). The depth
    /// is checked (severed-tooth limit) here; on error nothing changes.
    pub fn set_crack_depth_m(&mut self, depth_m: f64) -> Result<(), PhysicsError> {
        let crack = &self.crack_shape.template;
        let limit = self
            .model
            .mesh()
            .severed_depth_limit_m(crack.gear, crack.angle_deg);
        let deepest = depth_m * crack.max_depth_m();
        if !(depth_m.is_finite() && depth_m >= 0.0) {
            return Err(PhysicsError::InvalidCrack(format!(
                "crack depth {depth_m} m is not a finite non-negative length"
            )));
        }
        if deepest >= limit {
            return Err(PhysicsError::CrackTooDeep {
                depth_m: deepest,
                limit_m: limit,
                angle_deg: crack.angle_deg,
            });
        }
        self.crack_override = Some(depth_m);
        self.inputs_fixed_until = self.sample_index;
        Ok(())
    }

    /// Replaces the faults other than the crack from the next sample on (spall, pitting, chip,
    /// missing tooth; [`LumpedModel::set_faults`]). In fast mode the transition maps follow:
    /// when only severities change (the same teeth, the same step splits) just the maps of the
    /// samples where a faulted tooth is in contact are rebuilt, as for a crack; otherwise the
    /// whole table. On error nothing changes.
    pub fn set_faults(&mut self, faults: &[ToothFault]) -> Result<(), PhysicsError> {
        let old_teeth = self.model.fault_teeth().to_vec();
        let old_jumps = self.model.jump_fractions().to_vec();
        self.model.set_faults(faults)?;
        self.stats.fault_updates += 1;
        // The torque forcing follows the mean mesh (the driver's torque ratio).
        self.forcing_mps2 = self.model.torque_forcing_mps2(self.load_torque_nm);
        let period = self.model.period_angle_rad();
        let same_period = period == self.period_angle_rad;
        if !same_period {
            // A fault on the other gear appeared or went: the coefficients now repeat after
            // another number of mesh cycles. Re-express the driver's angle in the new frame.
            let angle = self.periods as f64 * self.period_angle_rad + self.phase_rad;
            self.periods = (angle / period).floor() as i64;
            self.phase_rad = (angle - self.periods as f64 * period).clamp(0.0, period);
            if self.phase_rad >= period {
                self.phase_rad = 0.0;
                self.periods += 1;
            }
            self.period_angle_rad = period;
            self.update_tooth_base(self.periods);
        }
        let same_layout = same_period
            && old_teeth == self.model.fault_teeth()
            && old_jumps == self.model.jump_fractions();
        if let Some(table) = &mut self.table {
            if same_layout {
                self.stats.fault_maps_rebuilt +=
                    table.rebuild_faulted(&self.model, &mut self.integrator) as u64;
            } else {
                self.table = None;
                self.update_table();
                self.stats.fault_maps_rebuilt += self.table.as_ref().map_or(0, |t| t.len() as u64);
            }
        }
        Ok(())
    }

    /// Sets the driver speed from the next sample on (replaces its schedule).
    pub fn set_driver_speed_rpm(&mut self, speed_rpm: f64) -> Result<(), PhysicsError> {
        if !DRIVER_SPEED_RPM.contains(speed_rpm) {
            return Err(PhysicsError::OutOfRange {
                field: "driver_speed_rpm",
                value: speed_rpm,
                expected: DRIVER_SPEED_RPM.text,
            });
        }
        self.speed_override = Some(rpm_to_rad_s(speed_rpm));
        self.inputs_fixed_until = self.sample_index;
        Ok(())
    }

    /// Replaces the whole schedule from the next sample on (clears the setters' overrides).
    pub fn set_schedule(&mut self, schedule: InputSchedule) -> Result<(), PhysicsError> {
        schedule.validate()?;
        self.schedule = schedule;
        self.torque_override = None;
        self.crack_override = None;
        self.speed_override = None;
        self.inputs_fixed_until = self.sample_index;
        Ok(())
    }

    /// Time of the next sample (s; negative while settling).
    pub fn time_s(&self) -> f64 {
        self.time_of(self.sample_index)
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The model.
    pub fn model(&self) -> &LumpedModel {
        &self.model
    }

    /// The settings.
    pub fn settings(&self) -> &SimulationParams {
        &self.settings
    }

    /// Work counters.
    pub fn stats(&self) -> SimulatorStats {
        self.stats
    }

    /// Whether the fast mode uses its table now, and why not.
    pub fn fast_mode_status(&self) -> FastModeStatus {
        self.status
    }

    /// The fast-mode table, when one is in use.
    pub fn table(&self) -> Option<&TransitionTable> {
        self.table.as_ref()
    }

    /// Crack depth in effect (m).
    pub fn crack_depth_m(&self) -> f64 {
        self.crack_depth_m
    }

    /// State length of the gear pair alone (the model's own: [`LumpedModel::state_len`]).
    pub const STATE_LEN: usize = STATE_LEN;
}
