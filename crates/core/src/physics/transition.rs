//! The fast mode: per-sample transition maps `z_{n+1} = Phi_n z_n + g_n f + h_n` (f = torque
//! forcing, `h_n` the response to the eccentricity's force, when there is one).
//!
//! At constant speed the model is linear in its state with coefficients that repeat every
//! period (one revolution of the cracked gear). When `Q` periods hold a whole number `N` of
//! output samples (`Q = 1` at the defaults; up to [`MAX_TABLE_PERIODS`] for speeds such as 1500
//! rpm, 2000 samples in 3 revolutions, within [`MAX_TABLE_SAMPLES`] and [`MAX_TABLE_BYTES`]),
//! the sample grid repeats after them and the maps of the `N` samples are built once by
//! applying the very same
//! split-step RK4 ([`SplitStepRk4`]) to the identity matrix (giving `Phi_n`) and to a zero state
//! with unit forcing (giving `g_n`) and, with an eccentricity, to a zero state with its force
//! alone (giving `h_n`; the force is periodic in both shaft angles, and the period then spans
//! whole revolutions of both gears). The fast mode therefore reproduces the reference RK4 to
//! rounding, and each sample costs one 10 x 10 matrix-vector product. A crack change only
//! rebuilds the maps of the samples during which a cracked tooth is in contact.
//!
//! Samples at the same position of the mesh cycle that touch no cracked or faulted tooth see
//! the same coefficients, so their maps agree to rounding: they share one matrix (checked
//! entry by entry against [`SHARED_MAP_TOLERANCE`] when built: every sample of a one-period
//! table, the second sample at each position of a table over several periods, whose later
//! samples there take the shared map unbuilt). The table then holds about one mesh cycle of
//! matrices (over several periods, one per position of the cycle that the sample grid visits)
//! plus those of the faulted teeth, which keeps the product's working set in the cache of a
//! node that sleeps between chunks (docs/figures.md, "The node").

use super::integrator::{SampleSpan, SplitStepRk4};
use super::lumped_model::{LumpedModel, MeshCoefficients};
use super::mesh_stiffness::gcd;
use super::off_grid::{OffGridClock, clock_outputs, partial_integrators, partial_spans};

/// The map of one output sample. With `n` the state length and `m` the length of the gear
/// pair + rigid housing part, `z_{n+1} = [Phi G] z_n + g f`: the first `m` columns of the map
/// are stored in full (they carry the time-varying mesh), the tail's own columns are block
/// diagonal and shared between samples with the same steps ([`TransitionTable::tail_map`]).
#[derive(Debug, Clone)]
pub struct SampleMap {
    /// Which of the table's mechanical maps ([`MechanicalMap`]) applies.
    pub mechanical_map: usize,
    /// `h_n`: the state change the eccentricity's force makes from a zero state, length `n`
    /// (`None` without an eccentricity).
    pub transmission_error_response: Option<Vec<f64>>,
    /// Which of the table's tail maps applies.
    pub tail_map: usize,
    /// Coefficients at the sample instant (right-hand limit), for the outputs.
    pub coefficients: MeshCoefficients,
    /// Whether a cracked tooth is in contact during the sample (its map depends on the crack).
    pub touches_crack: bool,
    /// Whether a tooth named by a fault (of any severity, zero included) is in contact during
    /// the sample (its map depends on that fault's severity).
    pub touches_fault: bool,
    /// Whether a cracked tooth is in contact at the sample instant.
    pub cracked_in_contact: bool,
}

/// The part of a sample's map that carries the time-varying mesh.
#[derive(Debug, Clone)]
pub struct MechanicalMap {
    /// The first `m` columns of the map, each of length `n`, column after column (column
    /// order vectorises the product as scaled vector additions).
    pub columns: Vec<f64>,
    /// `g_n`: the state change per unit torque forcing of `u''` (s^2), length `n`.
    pub forcing_response: Vec<f64>,
}

impl MechanicalMap {
    /// Whether `other` equals this map within [`SHARED_MAP_TOLERANCE`] of each column's (and
    /// the forcing response's) largest entry.
    fn agrees_with(&self, other: &MechanicalMap, n: usize) -> bool {
        self.columns.len() == other.columns.len()
            && self
                .columns
                .chunks_exact(n)
                .zip(other.columns.chunks_exact(n))
                .all(|(a, b)| agree(a, b))
            && agree(&self.forcing_response, &other.forcing_response)
    }
}

/// Whether `b` equals `a` within [`SHARED_MAP_TOLERANCE`] of `a`'s largest entry.
fn agree(a: &[f64], b: &[f64]) -> bool {
    let scale = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= SHARED_MAP_TOLERANCE * scale)
}

/// Largest difference, relative to a column's largest entry, between the maps of two samples
/// that share one matrix. The maps of the same position in two healthy mesh cycles differ by
/// the rounding of their phases and jump instants (measured over every table `gearbox_sim
/// bench` builds: median 7e-16, largest 1.8e-13); a larger difference means their coefficients
/// differ, and each keeps its own.
pub const SHARED_MAP_TOLERANCE: f64 = 1e-12;

/// Most rows of an off-grid output map: two axes of each sensor filter.
const OUTPUT_ROWS: usize = 2 * super::MAX_SENSOR_FILTERS;

/// Most periods one table spans: a speed whose sample grid repeats only after more periods runs
/// the general RK4.
pub const MAX_TABLE_PERIODS: u64 = 64;

/// Most samples of a table spanning more than one period (1 s of 20 kHz samples): each sample's
/// map is built (and checked against the one it shares) when the speed is set, about 0.1 ms
/// each for the configured model, so this bounds the set-up at a new speed.
pub const MAX_TABLE_SAMPLES: usize = 20_000;

/// Most bytes a table's maps may hold (docs/figures.md, "Speed"): a larger table is abandoned
/// while it is built and the general RK4 runs.
pub const MAX_TABLE_BYTES: usize = 64 << 20;

/// Rows of the map product kept in registers at once.
const ROW_BLOCK: usize = 8;

/// The maps of the samples of one or more periods at one speed and sample rate.
#[derive(Debug, Clone)]
pub struct TransitionTable {
    speed_rad_s: f64,
    /// Periods the table spans (its samples' grid repeats after them).
    periods: u64,
    sample_period_s: f64,
    start_phase_rad: f64,
    phase_step_rad: f64,
    maps: Vec<SampleMap>,
    /// The distinct mechanical maps the samples point to.
    mechanical_maps: Vec<MechanicalMap>,
    /// The tail's block-diagonal maps: each block's `len x len` matrix by columns, blocks in
    /// state order. Entry 0 (when present) is the one of the regular steps.
    tail_maps: Vec<Vec<f64>>,
    regular_tail: Option<usize>,
    state_len: usize,
    mech_len: usize,
    /// (start, len) of each tail block.
    blocks: Vec<(usize, usize)>,
    /// The output maps of the sensor samples between the model samples (an off-grid clock).
    off_grid: Option<OffGridMaps>,
}

/// The sensor values `j / q` of a sample after its start, as a map of the state at the start:
/// `y = M z + m_f f (+ m_h)`, one row per (slot, axis) of the clock (docs: [`super::off_grid`]).
#[derive(Debug, Clone)]
struct OutputMap {
    /// `rows x n`, column after column (the product then sums every row at once).
    matrix: Vec<f64>,
    forcing: Vec<f64>,
    /// The eccentricity's part (its force's response and its direct term), when there is one.
    transmission_error: Option<Vec<f64>>,
}

#[derive(Debug, Clone)]
struct OffGridMaps {
    clock: OffGridClock,
    /// The split-step RK4 of each fraction `j / q` (index `j - 1`).
    integrators: Vec<SplitStepRk4>,
    /// The distinct maps: fractions at the same position of healthy mesh cycles share one, as
    /// the mechanical maps do.
    maps: Vec<OutputMap>,
    /// Which map sample `k`'s fraction `j` uses, at `k (q - 1) + j - 1`.
    map_of: Vec<usize>,
}

impl OutputMap {
    /// Bytes of its entries.
    fn bytes(&self) -> usize {
        (self.matrix.len()
            + self.forcing.len()
            + self.transmission_error.as_ref().map_or(0, Vec::len))
            * 8
    }

    /// Whether `other` equals this map within [`SHARED_MAP_TOLERANCE`] of each row's largest
    /// entry (matrix, forcing and eccentricity parts).
    fn agrees_with(&self, other: &OutputMap) -> bool {
        let rows = self.forcing.len();
        let row = |m: &'_ OutputMap, r: usize| {
            m.matrix
                .iter()
                .skip(r)
                .step_by(rows)
                .copied()
                .collect::<Vec<f64>>()
        };
        self.matrix.len() == other.matrix.len()
            && agree(&self.forcing, &other.forcing)
            && (0..rows).all(|r| agree(&row(self, r), &row(other, r)))
            && match (&self.transmission_error, &other.transmission_error) {
                (None, None) => true,
                (Some(a), Some(b)) => agree(a, b),
                _ => false,
            }
    }
}

/// The map shared at each position of the mesh cycle while a table is built: the first
/// healthy sample's there, and whether a later sample has matched it. Over several periods a
/// matched position is settled: its later samples take the map without building their own.
struct SharedPositions {
    map_at: Vec<Option<usize>>,
    matched: Vec<bool>,
    settle: bool,
}

impl SharedPositions {
    fn new(positions: usize, periods: u64) -> Self {
        Self {
            map_at: vec![None; positions],
            matched: vec![false; positions],
            settle: periods > 1,
        }
    }

    /// The map a sample at `slot` is checked against.
    fn candidate(&self, slot: Option<usize>) -> Option<usize> {
        slot.and_then(|slot| self.map_at[slot])
    }

    /// The map a sample at `slot` takes unbuilt, once the position is settled.
    fn settled(&self, slot: usize) -> Option<usize> {
        (self.settle && self.matched[slot])
            .then(|| self.map_at[slot])
            .flatten()
    }

    /// A sample at `slot` agreed with its candidate.
    fn matched(&mut self, slot: Option<usize>) {
        if let Some(slot) = slot {
            self.matched[slot] = true;
        }
    }

    /// Map `id` was built for a sample at `slot`: the position's map if it has none yet.
    fn offer(&mut self, slot: Option<usize>, id: usize) {
        if let Some(slot) = slot
            && self.map_at[slot].is_none()
        {
            self.map_at[slot] = Some(id);
        }
    }
}

impl TransitionTable {
    /// The samples and the periods of the shortest table at `speed_rad_s` and
    /// `sample_period_s`: the fewest periods (at most [`MAX_TABLE_PERIODS`]) that hold a whole
    /// number of samples (within 1e-9 relative; at most [`MAX_TABLE_SAMPLES`] when more than
    /// one period), else `None`.
    pub fn table_span(
        model: &LumpedModel,
        speed_rad_s: f64,
        sample_period_s: f64,
    ) -> Option<(usize, u64)> {
        let per_period = model.period_angle_rad() / (speed_rad_s * sample_period_s);
        (1..=MAX_TABLE_PERIODS).find_map(|periods| {
            let samples = per_period * periods as f64;
            let whole = samples.round();
            let limit = if periods == 1 {
                1e7
            } else {
                MAX_TABLE_SAMPLES as f64
            };
            ((samples - whole).abs() <= 1e-9 * samples && (1.0..=limit).contains(&whole))
                .then_some((whole as usize, periods))
        })
    }

    /// Builds the maps of the samples of [`Self::table_span`]'s periods, the first starting at
    /// `start_phase_rad`. Returns `None` when no such table exists or its maps would hold more
    /// than [`MAX_TABLE_BYTES`].
    pub fn build(
        model: &LumpedModel,
        integrator: &mut SplitStepRk4,
        speed_rad_s: f64,
        sample_period_s: f64,
        start_phase_rad: f64,
    ) -> Option<Self> {
        let (samples, periods) = Self::table_span(model, speed_rad_s, sample_period_s)?;
        let layout = model.layout();
        let mut table = Self {
            speed_rad_s,
            periods,
            sample_period_s,
            start_phase_rad,
            phase_step_rad: periods as f64 * model.period_angle_rad() / samples as f64,
            maps: Vec::with_capacity(samples),
            mechanical_maps: Vec::new(),
            tail_maps: Vec::new(),
            regular_tail: None,
            state_len: layout.len,
            mech_len: layout.mech_len,
            blocks: layout.blocks.iter().map(|b| (b.start, b.len)).collect(),
            off_grid: None,
        };
        // Samples that far apart fall on the same position of the mesh cycle (and may share a
        // mechanical map), and the map of the first healthy sample at each position.
        let repeat = table.mesh_position_repeat(model, samples);
        let mut shared = SharedPositions::new(repeat.unwrap_or(0), periods);
        let mechanical_bytes = (layout.mech_len + 1) * layout.len * 8;
        for index in 0..samples {
            let tail_map = table.tail_map_of(model, integrator, index);
            if let Some(id) = repeat.and_then(|repeat| shared.settled(index % repeat))
                && let Some(map) = table.healthy_map(model, integrator, index, tail_map, id)
            {
                table.maps.push(map);
                continue;
            }
            let (map, mechanical) = table.build_map(model, integrator, index, tail_map);
            let healthy = !map.touches_crack && !map.touches_fault;
            let slot = repeat.filter(|_| healthy).map(|repeat| index % repeat);
            let id = match shared.candidate(slot) {
                Some(id) if table.mechanical_maps[id].agrees_with(&mechanical, table.state_len) => {
                    shared.matched(slot);
                    id
                }
                _ => {
                    if (table.mechanical_maps.len() + 1) * mechanical_bytes > MAX_TABLE_BYTES {
                        return None;
                    }
                    table.mechanical_maps.push(mechanical);
                    let id = table.mechanical_maps.len() - 1;
                    shared.offer(slot, id);
                    id
                }
            };
            table.maps.push(SampleMap {
                mechanical_map: id,
                ..map
            });
        }
        Some(table)
    }

    /// The map of sample `index` pointing to mechanical map `id` without building its own, if
    /// the sample touches no cracked or faulted tooth (only the eccentricity's response, when
    /// there is one, is integrated: it depends on both gears' angles).
    fn healthy_map(
        &self,
        model: &LumpedModel,
        integrator: &mut SplitStepRk4,
        index: usize,
        tail_map: usize,
        id: usize,
    ) -> Option<SampleMap> {
        let span = self.span_of(index);
        let eccentric = !model.eccentricity().is_zero();
        let (transmission_error_response, (coefficients, touches_crack, touches_fault)) =
            if eccentric {
                let (mut columns, flags) = self.unit_responses(model, integrator, &span, 0);
                (columns.pop(), flags)
            } else {
                (
                    None,
                    integrator.advance_columns(model, &span, &mut [], &[], &[]),
                )
            };
        if touches_crack || touches_fault {
            return None;
        }
        Some(SampleMap {
            mechanical_map: id,
            transmission_error_response,
            tail_map,
            coefficients,
            touches_crack,
            touches_fault,
            cracked_in_contact: false,
        })
    }

    /// The samples after which the sample grid falls on the same position of the mesh cycle
    /// again (`N / gcd(N, Q C)` for `N` samples over `Q` periods of `C` mesh cycles), when that
    /// is fewer than the table's samples.
    fn mesh_position_repeat(&self, model: &LumpedModel, samples: usize) -> Option<usize> {
        let samples = samples as u64;
        let cycles = self.periods * model.period_mesh_cycles();
        if samples == 0 || cycles == 0 {
            return None;
        }
        let repeat = samples / gcd(samples, cycles);
        (repeat < samples).then_some(repeat as usize)
    }

    fn span_of(&self, index: usize) -> SampleSpan {
        SampleSpan::constant_speed(self.phase_of(index), self.speed_rad_s, self.sample_period_s)
    }

    /// The tail map of sample `index`: shared when its steps are the regular ones.
    fn tail_map_of(
        &mut self,
        model: &LumpedModel,
        integrator: &mut SplitStepRk4,
        index: usize,
    ) -> usize {
        if self.blocks.is_empty() {
            return 0;
        }
        let span = self.span_of(index);
        let regular = integrator.regular_steps(model, &span);
        if regular && let Some(shared) = self.regular_tail {
            return shared;
        }
        // The tail's response to its own unit states (the gear pair stays at rest: the tail
        // does not act on it), over this sample's steps.
        let (n, m) = (self.state_len, self.mech_len);
        let mut columns = vec![vec![0.0; n]; n - m];
        for (j, column) in columns.iter_mut().enumerate() {
            column[m + j] = 1.0;
        }
        let forcings = vec![0.0; n - m];
        let errors = vec![false; n - m];
        integrator.advance_columns(model, &span, &mut columns, &forcings, &errors);
        let mut map = Vec::new();
        for &(start, len) in &self.blocks {
            for j in 0..len {
                map.extend_from_slice(&columns[start + j - m][start..start + len]);
            }
        }
        self.tail_maps.push(map);
        let id = self.tail_maps.len() - 1;
        if regular {
            self.regular_tail = Some(id);
        }
        id
    }

    fn build_map(
        &self,
        model: &LumpedModel,
        integrator: &mut SplitStepRk4,
        index: usize,
        tail_map: usize,
    ) -> (SampleMap, MechanicalMap) {
        let span = self.span_of(index);
        let m = self.mech_len;
        let eccentric = !model.eccentricity().is_zero();
        let (mut columns, (coefficients, touches_crack, touches_fault)) =
            self.unit_responses(model, integrator, &span, m);
        let transmission_error_response = eccentric.then(|| columns.pop().expect("the h column"));
        let forcing_response = columns.pop().expect("the forcing column");
        let mechanical = MechanicalMap {
            columns: columns.concat(),
            forcing_response,
        };
        let cracked_in_contact = (0..coefficients.pairs_in_contact as usize)
            .any(|p| model.pair_has_cracked_tooth(coefficients.pair_index[p]));
        let map = SampleMap {
            // Set by the caller.
            mechanical_map: usize::MAX,
            transmission_error_response,
            tail_map,
            coefficients,
            touches_crack,
            touches_fault,
            cracked_in_contact,
        };
        (map, mechanical)
    }

    /// The responses over `span` of the first `units` unit states, then of the unit torque
    /// forcing from a zero state and, with an eccentricity, of its force alone (the columns a
    /// map is made of), with what [`SplitStepRk4::advance_columns`] returns.
    fn unit_responses(
        &self,
        model: &LumpedModel,
        integrator: &mut SplitStepRk4,
        span: &SampleSpan,
        units: usize,
    ) -> (Vec<Vec<f64>>, (MeshCoefficients, bool, bool)) {
        let n = self.state_len;
        let eccentric = !model.eccentricity().is_zero();
        let extra = 1 + usize::from(eccentric);
        let mut columns = vec![vec![0.0; n]; units + extra];
        for (i, column) in columns.iter_mut().take(units).enumerate() {
            column[i] = 1.0;
        }
        let mut forcings = vec![0.0; units + extra];
        forcings[units] = 1.0;
        let mut errors = vec![false; units + extra];
        if eccentric {
            errors[units + 1] = true;
        }
        let flags = integrator.advance_columns(model, span, &mut columns, &forcings, &errors);
        (columns, flags)
    }

    /// Rebuilds the map of sample `index` in place. Only samples that touch a cracked or
    /// faulted tooth are rebuilt, and those never share their mechanical map.
    fn rebuild(&mut self, model: &LumpedModel, integrator: &mut SplitStepRk4, index: usize) {
        // The tail's own map does not depend on the mesh.
        let tail_map = self.maps[index].tail_map;
        let id = self.maps[index].mechanical_map;
        let (map, mechanical) = self.build_map(model, integrator, index, tail_map);
        self.mechanical_maps[id] = mechanical;
        self.maps[index] = SampleMap {
            mechanical_map: id,
            ..map
        };
        if let Some(mut off_grid) = self.off_grid.take() {
            // A cracked or faulted sample's maps are its own.
            let q = off_grid.clock.sensor_samples as usize;
            for j in 1..q {
                let id = off_grid.map_of[index * (q - 1) + j - 1];
                off_grid.maps[id] = self.output_map(model, &mut off_grid, index, j);
            }
            self.off_grid = Some(off_grid);
        }
    }

    /// Builds the output maps of `clock`'s samples between the model samples, for every sample
    /// of the table (`q - 1` each), with `steps_per_sample` RK4 steps per whole sample. Returns
    /// false, and builds nothing, when the table would then hold more than [`MAX_TABLE_BYTES`].
    #[must_use]
    pub fn build_off_grid(
        &mut self,
        model: &LumpedModel,
        clock: &OffGridClock,
        steps_per_sample: u32,
    ) -> bool {
        let q = clock.sensor_samples as usize;
        let mut off_grid = OffGridMaps {
            clock: clock.clone(),
            integrators: partial_integrators(steps_per_sample, q as u64),
            maps: Vec::new(),
            map_of: Vec::with_capacity(self.maps.len() * (q - 1)),
        };
        let samples = self.maps.len();
        let repeat = self.mesh_position_repeat(model, samples);
        let mut shared = SharedPositions::new(repeat.unwrap_or(0) * (q - 1), self.periods);
        let mut bytes = self.memory_bytes();
        for index in 0..samples {
            let healthy = !self.maps[index].touches_crack && !self.maps[index].touches_fault;
            for j in 1..q {
                let slot = repeat
                    .filter(|_| healthy)
                    .map(|repeat| (index % repeat) * (q - 1) + j - 1);
                if let Some(id) = slot.and_then(|slot| shared.settled(slot)) {
                    off_grid.map_of.push(id);
                    continue;
                }
                let map = self.output_map(model, &mut off_grid, index, j);
                let id = match shared.candidate(slot) {
                    Some(id) if off_grid.maps[id].agrees_with(&map) => {
                        shared.matched(slot);
                        id
                    }
                    _ => {
                        bytes += map.bytes();
                        if bytes > MAX_TABLE_BYTES {
                            return false;
                        }
                        off_grid.maps.push(map);
                        let id = off_grid.maps.len() - 1;
                        shared.offer(slot, id);
                        id
                    }
                };
                off_grid.map_of.push(id);
            }
        }
        self.off_grid = Some(off_grid);
        true
    }

    /// The output map of fraction `j / q` of sample `index`: the partial span's RK4 applied to
    /// the identity (and to the forcing and the eccentricity's force alone), then the sensor
    /// filters' outputs of each column with the coefficients at the instant.
    fn output_map(
        &self,
        model: &LumpedModel,
        off_grid: &mut OffGridMaps,
        index: usize,
        j: usize,
    ) -> OutputMap {
        let n = self.state_len;
        let q = off_grid.clock.sensor_samples;
        let span = self.span_of(index);
        let (partial, at_instant) = partial_spans(&span, j as u64, q);
        let eccentric = !model.eccentricity().is_zero();
        let integrator = &mut off_grid.integrators[j - 1];
        let (columns, _) = self.unit_responses(model, integrator, &partial, n);
        let c = integrator.start_coefficients(model, &at_instant);
        let layout = model.layout();
        let slots = &off_grid.clock.slots;
        let rows = 2 * slots.len();
        // The outputs are linear in the state and the forcing but for the eccentricity's direct
        // term (the derivative of a zero state), which goes with the eccentricity's column.
        let mut direct = vec![0.0; n];
        model.derivative_into(&c, &vec![0.0; n], 0.0, &mut direct);
        let mut derivative = vec![0.0; n];
        let mut outputs = |z: &[f64], forcing: f64, with_direct: bool| -> Vec<f64> {
            model.derivative_into(&c, z, forcing, &mut derivative);
            if !with_direct {
                for (d, d0) in derivative.iter_mut().zip(&direct) {
                    *d -= d0;
                }
            }
            let mut out = vec![0.0; rows];
            clock_outputs(layout, slots, z, &derivative, &mut out);
            out
        };
        let mut matrix = vec![0.0; rows * n];
        for (i, column) in columns.iter().take(n).enumerate() {
            for (r, y) in outputs(column, 0.0, false).into_iter().enumerate() {
                matrix[i * rows + r] = y;
            }
        }
        let forcing = outputs(&columns[n], 1.0, false);
        let transmission_error = eccentric.then(|| outputs(&columns[n + 1], 0.0, true));
        OutputMap {
            matrix,
            forcing,
            transmission_error,
        }
    }

    /// The clock's sensor values `j / q` (0 < j < q) of sample `index` after its start, from the
    /// state `state` at its start: `out[2 s + axis]` for the clock's slot `s`.
    pub fn off_grid_outputs(
        &self,
        index: usize,
        j: usize,
        state: &[f64],
        forcing_mps2: f64,
        out: &mut [f64],
    ) {
        let off_grid = self
            .off_grid
            .as_ref()
            .expect("built with an off-grid clock");
        let q = off_grid.clock.sensor_samples as usize;
        let map = &off_grid.maps[off_grid.map_of[index * (q - 1) + j - 1]];
        let rows = map.forcing.len();
        // Every row at once in registers (at most 2 axes x MAX_SENSOR_FILTERS rows).
        let mut acc = [0.0; OUTPUT_ROWS];
        for (a, f) in acc.iter_mut().zip(&map.forcing) {
            *a = f * forcing_mps2;
        }
        if let Some(h) = &map.transmission_error {
            for (a, h) in acc.iter_mut().zip(h) {
                *a += h;
            }
        }
        if rows == OUTPUT_ROWS {
            for (column, &x) in map.matrix.chunks_exact(OUTPUT_ROWS).zip(state) {
                let column: &[f64; OUTPUT_ROWS] = column.try_into().expect("a whole column");
                for r in 0..OUTPUT_ROWS {
                    acc[r] += column[r] * x;
                }
            }
        } else {
            for (column, &x) in map.matrix.chunks_exact(rows).zip(state) {
                for (a, v) in acc.iter_mut().zip(column) {
                    *a += v * x;
                }
            }
        }
        out[..rows].copy_from_slice(&acc[..rows]);
    }

    /// Distinct output maps of the off-grid clock held (0 without one).
    pub fn off_grid_map_count(&self) -> usize {
        self.off_grid.as_ref().map_or(0, |o| o.maps.len())
    }

    /// Rebuilds the maps that depend on the crack (after [`LumpedModel::set_cracks`]).
    /// Returns how many were rebuilt.
    pub fn rebuild_cracked(&mut self, model: &LumpedModel, integrator: &mut SplitStepRk4) -> usize {
        let mut rebuilt = 0;
        for index in 0..self.maps.len() {
            if self.maps[index].touches_crack {
                self.rebuild(model, integrator, index);
                rebuilt += 1;
            }
        }
        rebuilt
    }

    /// Rebuilds the maps that depend on the faults (after [`LumpedModel::set_faults`] changed
    /// only their severities: the same teeth, the same step splits). Returns how many were
    /// rebuilt.
    pub fn rebuild_faulted(&mut self, model: &LumpedModel, integrator: &mut SplitStepRk4) -> usize {
        let mut rebuilt = 0;
        for index in 0..self.maps.len() {
            if self.maps[index].touches_fault {
                self.rebuild(model, integrator, index);
                rebuilt += 1;
            }
        }
        rebuilt
    }

    /// Mesh phase at the start of sample `index` of the period (rad).
    #[inline]
    pub fn phase_of(&self, index: usize) -> f64 {
        self.start_phase_rad + index as f64 * self.phase_step_rad
    }

    /// Samples of the table ([`Self::periods`] periods).
    pub fn len(&self) -> usize {
        self.maps.len()
    }

    /// Periods the table spans: after [`Self::len`] samples the sample grid is where it was.
    pub fn periods(&self) -> u64 {
        self.periods
    }

    /// Always false: a table holds at least one sample.
    pub fn is_empty(&self) -> bool {
        self.maps.is_empty()
    }

    /// The driver speed the table was built for (rad/s).
    pub fn speed_rad_s(&self) -> f64 {
        self.speed_rad_s
    }

    /// The sample period the table was built for (s).
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }

    /// The map of sample `index`.
    #[inline]
    pub fn map(&self, index: usize) -> &SampleMap {
        &self.maps[index]
    }

    /// Tail map `id` (blocks' matrices by columns, blocks in state order).
    pub fn tail_map(&self, id: usize) -> &[f64] {
        &self.tail_maps[id]
    }

    /// Distinct tail maps held.
    pub fn tail_map_count(&self) -> usize {
        self.tail_maps.len()
    }

    /// Bytes held by the maps (memory use).
    pub fn memory_bytes(&self) -> usize {
        let per_map = self.maps.first().map_or(0, |m| {
            m.transmission_error_response.as_ref().map_or(0, Vec::len)
        }) * 8
            + std::mem::size_of::<SampleMap>();
        let mechanical: usize = self
            .mechanical_maps
            .iter()
            .map(|m| (m.columns.len() + m.forcing_response.len()) * 8)
            .sum();
        let off_grid: usize = self
            .off_grid
            .as_ref()
            .map_or(0, |o| o.maps.iter().map(OutputMap::bytes).sum());
        self.maps.len() * per_map
            + mechanical
            + self.tail_maps.iter().map(|t| t.len() * 8).sum::<usize>()
            + off_grid
    }

    /// Distinct mechanical maps held (samples at the same position of healthy mesh cycles
    /// share one).
    pub fn mechanical_map_count(&self) -> usize {
        self.mechanical_maps.len()
    }

    /// Samples whose maps depend on the crack.
    pub fn cracked_samples(&self) -> usize {
        self.maps.iter().filter(|m| m.touches_crack).count()
    }

    /// `next <- Phi_index state + g_index forcing (+ h_index)`; `state` is left as it was (the
    /// caller swaps the two buffers, which saves copying the state back on the hot path).
    #[inline(always)]
    pub fn step(&self, index: usize, state: &[f64], forcing_mps2: f64, next: &mut [f64]) {
        let map = &self.maps[index];
        let mechanical = &self.mechanical_maps[map.mechanical_map];
        let n = self.state_len;
        let m = self.mech_len;
        let g = &mechanical.forcing_response;
        let h = map.transmission_error_response.as_deref();
        // Rows in blocks held in registers across all the columns (the state's next value is
        // written once, not once per column); each entry sums in the same order as a column
        // after the other would, so the result is the same to the bit.
        let mut row = 0;
        while row < n {
            let rows = ROW_BLOCK.min(n - row);
            let mut acc = [0.0; ROW_BLOCK];
            for (i, a) in acc.iter_mut().enumerate().take(rows) {
                *a = g[row + i] * forcing_mps2;
                if let Some(h) = h {
                    *a += h[row + i];
                }
            }
            let columns = mechanical.columns.chunks_exact(n).zip(&state[..m]);
            if rows == ROW_BLOCK {
                for (column, &x) in columns {
                    let block: &[f64; ROW_BLOCK] = column[row..row + ROW_BLOCK]
                        .try_into()
                        .expect("a whole block");
                    for i in 0..ROW_BLOCK {
                        acc[i] += block[i] * x;
                    }
                }
                // A copy of constant length: register moves, not a call to memcpy.
                let out: &mut [f64; ROW_BLOCK] = (&mut next[row..row + ROW_BLOCK])
                    .try_into()
                    .expect("a whole block");
                *out = acc;
            } else {
                for (column, &x) in columns {
                    for (a, v) in acc.iter_mut().zip(&column[row..row + rows]) {
                        *a += v * x;
                    }
                }
                next[row..row + rows].copy_from_slice(&acc[..rows]);
            }
            row += rows;
        }
        if !self.blocks.is_empty() {
            let mut tail = self.tail_maps[map.tail_map].as_slice();
            for &(start, len) in &self.blocks {
                let (block, rest) = tail.split_at(len * len);
                tail = rest;
                let out = &mut next[start..start + len];
                for (column, &x) in block.chunks_exact(len).zip(&state[start..start + len]) {
                    for (o, a) in out.iter_mut().zip(column) {
                        *o += a * x;
                    }
                }
            }
        }
    }
}
