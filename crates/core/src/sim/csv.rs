//! The CSV schema of `simulate` ([`CsvLayout`]: which columns, in which order) and
//! [`CsvWriter`], its [`Sink`].
//!
//! **A column name always means the same thing; the set of columns follows the
//! configuration.** Measured quantities (displacements and accelerations) under plain names are
//! band-limited (the model's Butterworth low-pass, integrated with the model); point samples
//! (the response at the sample instant, as the seed paper samples it) carry a `point` marker.
//! In order:
//!
//! 1. `t_s`;
//! 2. with `band_limit.enabled`: the band-limited gear-body columns `driver_x_m, driver_y_m,
//!    driven_x_m, driven_y_m, driver_accel_x_mps2, driver_accel_y_mps2, driven_accel_x_mps2,
//!    driven_accel_y_mps2`;
//! 3. always: the point-sampled gear-body columns `{driver,driven}_point_{x,y}_m`,
//!    `{driver,driven}_point_vel_{x,y}_mps`, `{driver,driven}_point_accel_{x,y}_mps2`;
//! 4. always: the model's internal quantities (point samples) `relative_rotation_m,
//!    mesh_deflection_m, mesh_force_n, k_mesh_n_per_m, driver_angle_rad, driven_angle_rad,
//!    driver_speed_rad_s, pairs_in_contact, newest_pair_driver_tooth, newest_pair_driven_tooth,
//!    cracked_pair_in_contact, crack_depth_m, load_torque_nm, driver_torque_nm`;
//! 5. with `housing.enabled`, per location `driver_bearing` then `driven_bearing` (on the
//!    housing, rigid motion plus the structural modes): band-limited `<location>_{x,y}_m,
//!    <location>_accel_{x,y}_mps2` (with `band_limit.enabled`), then point-sampled
//!    `<location>_point_{x,y}_m, <location>_point_accel_{x,y}_mps2`; then the bearing forces on
//!    the housing `{driver,driven}_bearing_force_{x,y}_n` (point samples);
//! 6. three per fitted sensor, `sensor_<side>_accel_{x,y,z}_mps2`, driver first.
//!
//! **Numbers.** Every float is written in the shortest decimal form that parses back to the same
//! `f64` bit for bit (the `zmij` crate's Schubfach-based formatter): a decimal point always
//! (`0.0`, `-0.0`, `60.0`, `0.25`, `1234.5`), scientific notation with a signed exponent outside
//! about 1e-5..1e16 (`1.2e-7`, `3.4e+35`), `NaN`, `inf`, `-inf`. Counts and flags are decimal
//! integers. The same run gives the same bytes.
//!
//! The writer formats each row into one reused byte buffer and hands the buffer to the
//! destination in blocks of about [`FLUSH_BYTES`]. [`PipelinedCsvWriter`] does the same on a
//! thread of its own (the engine's thread only copies the rows), so that formatting and the
//! writes run beside the simulation; the bytes are the same.

use std::io::Write;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use super::sink::Sink;
use crate::config::GearboxConfig;
use crate::physics::{DynamicsSample, GearSide};
use crate::sensor::SensorSample;

/// The writer hands its buffer to the destination once it holds this many bytes.
pub const FLUSH_BYTES: usize = 1 << 16;

/// How a column's value is read from a row.
#[derive(Clone, Copy)]
enum Cell {
    /// A float.
    Float(fn(&CsvRow<'_>) -> f64),
    /// A count or flag.
    Count(fn(&CsvRow<'_>) -> u64),
}

/// A column: its name and how its value is read.
type Column = (&'static str, Cell);

/// Band-limited gear-body columns (with `band_limit.enabled`).
const BAND_LIMITED_GEAR_BODY: [Column; 8] = [
    (
        "driver_x_m",
        Cell::Float(|r| r.model.band_limited_driver_displacement_m[0]),
    ),
    (
        "driver_y_m",
        Cell::Float(|r| r.model.band_limited_driver_displacement_m[1]),
    ),
    (
        "driven_x_m",
        Cell::Float(|r| r.model.band_limited_driven_displacement_m[0]),
    ),
    (
        "driven_y_m",
        Cell::Float(|r| r.model.band_limited_driven_displacement_m[1]),
    ),
    (
        "driver_accel_x_mps2",
        Cell::Float(|r| r.model.band_limited_driver_accel_mps2[0]),
    ),
    (
        "driver_accel_y_mps2",
        Cell::Float(|r| r.model.band_limited_driver_accel_mps2[1]),
    ),
    (
        "driven_accel_x_mps2",
        Cell::Float(|r| r.model.band_limited_driven_accel_mps2[0]),
    ),
    (
        "driven_accel_y_mps2",
        Cell::Float(|r| r.model.band_limited_driven_accel_mps2[1]),
    ),
];

/// Point-sampled gear-body columns (always).
const POINT_GEAR_BODY: [Column; 12] = [
    (
        "driver_point_x_m",
        Cell::Float(|r| r.model.driver_displacement_m[0]),
    ),
    (
        "driver_point_y_m",
        Cell::Float(|r| r.model.driver_displacement_m[1]),
    ),
    (
        "driven_point_x_m",
        Cell::Float(|r| r.model.driven_displacement_m[0]),
    ),
    (
        "driven_point_y_m",
        Cell::Float(|r| r.model.driven_displacement_m[1]),
    ),
    (
        "driver_point_vel_x_mps",
        Cell::Float(|r| r.model.driver_velocity_mps[0]),
    ),
    (
        "driver_point_vel_y_mps",
        Cell::Float(|r| r.model.driver_velocity_mps[1]),
    ),
    (
        "driven_point_vel_x_mps",
        Cell::Float(|r| r.model.driven_velocity_mps[0]),
    ),
    (
        "driven_point_vel_y_mps",
        Cell::Float(|r| r.model.driven_velocity_mps[1]),
    ),
    (
        "driver_point_accel_x_mps2",
        Cell::Float(|r| r.model.driver_accel_mps2[0]),
    ),
    (
        "driver_point_accel_y_mps2",
        Cell::Float(|r| r.model.driver_accel_mps2[1]),
    ),
    (
        "driven_point_accel_x_mps2",
        Cell::Float(|r| r.model.driven_accel_mps2[0]),
    ),
    (
        "driven_point_accel_y_mps2",
        Cell::Float(|r| r.model.driven_accel_mps2[1]),
    ),
];

/// The model's internal quantities (always).
const MODEL: [Column; 14] = [
    (
        "relative_rotation_m",
        Cell::Float(|r| r.model.relative_rotation_m[0]),
    ),
    (
        "mesh_deflection_m",
        Cell::Float(|r| r.model.mesh_deflection_m),
    ),
    ("mesh_force_n", Cell::Float(|r| r.model.mesh_force_n)),
    (
        "k_mesh_n_per_m",
        Cell::Float(|r| r.model.mesh_stiffness_n_per_m),
    ),
    (
        "driver_angle_rad",
        Cell::Float(|r| r.model.driver_angle_rad),
    ),
    (
        "driven_angle_rad",
        Cell::Float(|r| r.model.driven_angle_rad),
    ),
    (
        "driver_speed_rad_s",
        Cell::Float(|r| r.model.driver_speed_rad_s),
    ),
    (
        "pairs_in_contact",
        Cell::Count(|r| u64::from(r.model.pairs_in_contact)),
    ),
    (
        "newest_pair_driver_tooth",
        Cell::Count(|r| u64::from(r.model.newest_pair_teeth.0)),
    ),
    (
        "newest_pair_driven_tooth",
        Cell::Count(|r| u64::from(r.model.newest_pair_teeth.1)),
    ),
    (
        "cracked_pair_in_contact",
        Cell::Count(|r| u64::from(r.model.cracked_pair_in_contact)),
    ),
    ("crack_depth_m", Cell::Float(|r| r.model.crack_depth_m)),
    ("load_torque_nm", Cell::Float(|r| r.model.load_torque_nm)),
    ("driver_torque_nm", Cell::Float(|r| r.driver_torque_nm)),
];

/// Band-limited housing columns per location (with both the housing and band-limiting).
const BAND_LIMITED_HOUSING: [Column; 8] = [
    (
        "driver_bearing_x_m",
        Cell::Float(|r| r.model.band_limited_housing_displacement_m[0][0]),
    ),
    (
        "driver_bearing_y_m",
        Cell::Float(|r| r.model.band_limited_housing_displacement_m[0][1]),
    ),
    (
        "driver_bearing_accel_x_mps2",
        Cell::Float(|r| r.model.band_limited_housing_accel_mps2[0][0]),
    ),
    (
        "driver_bearing_accel_y_mps2",
        Cell::Float(|r| r.model.band_limited_housing_accel_mps2[0][1]),
    ),
    (
        "driven_bearing_x_m",
        Cell::Float(|r| r.model.band_limited_housing_displacement_m[1][0]),
    ),
    (
        "driven_bearing_y_m",
        Cell::Float(|r| r.model.band_limited_housing_displacement_m[1][1]),
    ),
    (
        "driven_bearing_accel_x_mps2",
        Cell::Float(|r| r.model.band_limited_housing_accel_mps2[1][0]),
    ),
    (
        "driven_bearing_accel_y_mps2",
        Cell::Float(|r| r.model.band_limited_housing_accel_mps2[1][1]),
    ),
];

/// Point-sampled housing columns per location (with the housing).
const POINT_HOUSING: [Column; 8] = [
    (
        "driver_bearing_point_x_m",
        Cell::Float(|r| r.model.housing_point_displacement_m[0][0]),
    ),
    (
        "driver_bearing_point_y_m",
        Cell::Float(|r| r.model.housing_point_displacement_m[0][1]),
    ),
    (
        "driver_bearing_point_accel_x_mps2",
        Cell::Float(|r| r.model.housing_point_accel_mps2[0][0]),
    ),
    (
        "driver_bearing_point_accel_y_mps2",
        Cell::Float(|r| r.model.housing_point_accel_mps2[0][1]),
    ),
    (
        "driven_bearing_point_x_m",
        Cell::Float(|r| r.model.housing_point_displacement_m[1][0]),
    ),
    (
        "driven_bearing_point_y_m",
        Cell::Float(|r| r.model.housing_point_displacement_m[1][1]),
    ),
    (
        "driven_bearing_point_accel_x_mps2",
        Cell::Float(|r| r.model.housing_point_accel_mps2[1][0]),
    ),
    (
        "driven_bearing_point_accel_y_mps2",
        Cell::Float(|r| r.model.housing_point_accel_mps2[1][1]),
    ),
];

/// Bearing forces on the housing (with the housing).
const BEARING_FORCES: [Column; 4] = [
    (
        "driver_bearing_force_x_n",
        Cell::Float(|r| r.model.bearing_forces_n[0]),
    ),
    (
        "driver_bearing_force_y_n",
        Cell::Float(|r| r.model.bearing_forces_n[1]),
    ),
    (
        "driven_bearing_force_x_n",
        Cell::Float(|r| r.model.bearing_forces_n[2]),
    ),
    (
        "driven_bearing_force_y_n",
        Cell::Float(|r| r.model.bearing_forces_n[3]),
    ),
];

/// Which columns a CSV has: the model's (following the configuration, see the module docs) and
/// three per fitted sensor.
#[derive(Clone)]
pub struct CsvLayout {
    band_limited: bool,
    housing: bool,
    fitted: Vec<GearSide>,
    model: Vec<Column>,
}

impl std::fmt::Debug for CsvLayout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvLayout")
            .field("band_limited", &self.band_limited)
            .field("housing", &self.housing)
            .field("fitted", &self.fitted)
            .finish_non_exhaustive()
    }
}

impl CsvLayout {
    /// The columns of a model with band-limited outputs or not, with a housing or not, and the
    /// `fitted` sensors (`[driver, driven]` order).
    pub fn new(band_limited: bool, housing: bool, fitted: &[GearSide]) -> Self {
        let mut model: Vec<Column> = vec![("t_s", Cell::Float(|r| r.model.time_s))];
        if band_limited {
            model.extend(BAND_LIMITED_GEAR_BODY);
        }
        model.extend(POINT_GEAR_BODY);
        model.extend(MODEL);
        if housing {
            for location in 0..2 {
                let group = 4 * location..4 * location + 4;
                if band_limited {
                    model.extend_from_slice(&BAND_LIMITED_HOUSING[group.clone()]);
                }
                model.extend_from_slice(&POINT_HOUSING[group]);
            }
            model.extend(BEARING_FORCES);
        }
        Self {
            band_limited,
            housing,
            fitted: fitted.to_vec(),
            model,
        }
    }

    /// The columns of a run of `config` with the `fitted` sensors (`band_limit.enabled`,
    /// `housing.enabled`).
    pub fn for_config(config: &GearboxConfig, fitted: &[GearSide]) -> Self {
        Self::new(
            config.dynamics.band_limit.enabled,
            config.dynamics.housing.enabled,
            fitted,
        )
    }

    /// Whether the plain-named measured columns (band-limited) are present.
    pub fn band_limited(&self) -> bool {
        self.band_limited
    }

    /// Whether the housing columns are present.
    pub fn housing(&self) -> bool {
        self.housing
    }

    /// The fitted sensors, in column order.
    pub fn fitted(&self) -> &[GearSide] {
        &self.fitted
    }

    /// Every column name, in order.
    pub fn columns(&self) -> Vec<String> {
        let mut names: Vec<String> = self.model.iter().map(|(n, _)| (*n).to_owned()).collect();
        for side in &self.fitted {
            for axis in ["x", "y", "z"] {
                names.push(format!("sensor_{}_accel_{axis}_mps2", side.as_str()));
            }
        }
        names
    }

    /// The header line (without newline).
    pub fn header(&self) -> String {
        self.columns().join(",")
    }

    /// Appends one row (with its newline) to `line`. `row.sensors` holds one sample per fitted
    /// sensor.
    pub fn write_row(&self, line: &mut Vec<u8>, row: &CsvRow<'_>) {
        let mut floats = zmij::Buffer::new();
        let mut counts = itoa::Buffer::new();
        for (i, (_, cell)) in self.model.iter().enumerate() {
            if i > 0 {
                line.push(b',');
            }
            match cell {
                Cell::Float(read) => line.extend_from_slice(floats.format(read(row)).as_bytes()),
                Cell::Count(read) => line.extend_from_slice(counts.format(read(row)).as_bytes()),
            }
        }
        for sample in row.sensors {
            for v in sample.accel_mps2 {
                line.push(b',');
                line.extend_from_slice(floats.format(v).as_bytes());
            }
        }
        line.push(b'\n');
    }
}

/// One row: a model sample, the driver torque it implies, and the fitted sensors' samples at
/// its instant.
#[derive(Debug, Clone, Copy)]
pub struct CsvRow<'a> {
    /// The model sample (re-timed onto the sensor clock when sensors are fitted).
    pub model: &'a DynamicsSample,
    /// Driver torque, N m.
    pub driver_torque_nm: f64,
    /// One sample per fitted sensor, in the header's order.
    pub sensors: &'a [SensorSample],
}

/// What a finished CSV holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CsvSummary {
    /// Rows written after the header.
    pub rows: u64,
}

/// Writes the header at creation, then one line per [`CsvRow`].
#[derive(Debug)]
pub struct CsvWriter<W: Write> {
    out: W,
    layout: CsvLayout,
    buffer: Vec<u8>,
    rows: u64,
}

impl<W: Write> CsvWriter<W> {
    /// Writes the header of `layout` into `out`.
    pub fn new(mut out: W, layout: CsvLayout) -> std::io::Result<Self> {
        writeln!(out, "{}", layout.header())?;
        Ok(Self {
            out,
            layout,
            buffer: Vec::with_capacity(FLUSH_BYTES + 4096),
            rows: 0,
        })
    }

    /// The columns written.
    pub fn layout(&self) -> &CsvLayout {
        &self.layout
    }

    /// Writes one row (what [`Sink::send`] does, without the future). Rows reach `out` in
    /// blocks; [`Sink::finish`] writes the rest and flushes.
    pub fn write(&mut self, row: &CsvRow<'_>) -> std::io::Result<()> {
        self.layout.write_row(&mut self.buffer, row);
        self.rows += 1;
        if self.buffer.len() >= FLUSH_BYTES {
            self.out.write_all(&self.buffer)?;
            self.buffer.clear();
        }
        Ok(())
    }
}

impl<'a, W: Write> Sink<CsvRow<'a>> for CsvWriter<W> {
    type Summary = CsvSummary;
    type Error = std::io::Error;

    async fn send(&mut self, row: &CsvRow<'a>) -> Result<(), Self::Error> {
        self.write(row)
    }

    fn finish(mut self) -> Result<CsvSummary, Self::Error> {
        self.out.write_all(&self.buffer)?;
        self.buffer.clear();
        self.out.flush()?;
        Ok(CsvSummary { rows: self.rows })
    }
}

/// Rows per batch handed from the caller's thread to the formatting thread.
pub const PIPELINE_BATCH_ROWS: usize = 2048;

/// A row copied out of the caller's loop.
#[derive(Clone, Copy)]
struct OwnedRow {
    model: DynamicsSample,
    driver_torque_nm: f64,
    sensors: [SensorSample; 2],
    sensor_count: usize,
}

impl OwnedRow {
    fn new(row: &CsvRow<'_>) -> Self {
        let mut sensors = [SensorSample {
            index: 0,
            time_s: 0.0,
            accel_mps2: [0.0; 3],
        }; 2];
        let sensor_count = row.sensors.len().min(2);
        sensors[..sensor_count].copy_from_slice(&row.sensors[..sensor_count]);
        Self {
            model: *row.model,
            driver_torque_nm: row.driver_torque_nm,
            sensors,
            sensor_count,
        }
    }

    fn row(&self) -> CsvRow<'_> {
        CsvRow {
            model: &self.model,
            driver_torque_nm: self.driver_torque_nm,
            sensors: &self.sensors[..self.sensor_count],
        }
    }
}

/// [`CsvWriter`] on a thread of its own: [`Self::write`] copies the row into a batch of
/// [`PIPELINE_BATCH_ROWS`]; full batches go to the thread, which formats and writes them in
/// order. Memory stays bounded (four batches circulate); the bytes are those of [`CsvWriter`].
/// A write error on the thread comes back from the next [`Self::write`] or from
/// [`Sink::finish`].
#[derive(Debug)]
pub struct PipelinedCsvWriter {
    batch: Vec<OwnedRow>,
    full: Option<SyncSender<Vec<OwnedRow>>>,
    empty: Receiver<Vec<OwnedRow>>,
    worker: Option<JoinHandle<std::io::Result<CsvSummary>>>,
}

impl std::fmt::Debug for OwnedRow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OwnedRow").finish_non_exhaustive()
    }
}

impl PipelinedCsvWriter {
    /// Writes the header of `layout` into `out` (on the caller's thread) and starts the
    /// formatting thread, which owns `out` from then on.
    pub fn new<W: Write + Send + 'static>(out: W, layout: CsvLayout) -> std::io::Result<Self> {
        let mut writer = CsvWriter::new(out, layout)?;
        let (full_tx, full_rx) = sync_channel::<Vec<OwnedRow>>(2);
        let (empty_tx, empty_rx) = sync_channel::<Vec<OwnedRow>>(4);
        for _ in 0..3 {
            // Room for four: never blocks.
            let _ = empty_tx.send(Vec::with_capacity(PIPELINE_BATCH_ROWS));
        }
        let worker = std::thread::Builder::new()
            .name("csv writer".into())
            .spawn(move || {
                for mut batch in full_rx {
                    for row in &batch {
                        writer.write(&row.row())?;
                    }
                    batch.clear();
                    // The caller may have stopped taking batches back; nothing to do then.
                    let _ = empty_tx.send(batch);
                }
                Sink::finish(writer)
            })?;
        Ok(Self {
            batch: Vec::with_capacity(PIPELINE_BATCH_ROWS),
            full: Some(full_tx),
            empty: empty_rx,
            worker: Some(worker),
        })
    }

    /// Queues one row (what [`Sink::send`] does, without the future).
    pub fn write(&mut self, row: &CsvRow<'_>) -> std::io::Result<()> {
        self.batch.push(OwnedRow::new(row));
        if self.batch.len() >= PIPELINE_BATCH_ROWS {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Sends the current batch to the thread and takes an empty one back.
    fn hand_over(&mut self) -> std::io::Result<()> {
        let Some(full) = &self.full else {
            return Err(self.stopped());
        };
        let next = match self.empty.recv() {
            Ok(next) => next,
            Err(_) => return Err(self.stopped()),
        };
        let batch = std::mem::replace(&mut self.batch, next);
        if full.send(batch).is_err() {
            return Err(self.stopped());
        }
        Ok(())
    }

    /// The thread's error once it has stopped early.
    fn stopped(&mut self) -> std::io::Error {
        self.full = None;
        match self.join() {
            Err(e) => e,
            Ok(_) => std::io::Error::other("the CSV writer thread stopped early"),
        }
    }

    fn join(&mut self) -> std::io::Result<CsvSummary> {
        match self.worker.take() {
            Some(worker) => worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            None => Err(std::io::Error::other(
                "the CSV writer thread already stopped",
            )),
        }
    }
}

impl<'a> Sink<CsvRow<'a>> for PipelinedCsvWriter {
    type Summary = CsvSummary;
    type Error = std::io::Error;

    async fn send(&mut self, row: &CsvRow<'a>) -> Result<(), Self::Error> {
        self.write(row)
    }

    fn finish(mut self) -> Result<CsvSummary, Self::Error> {
        if !self.batch.is_empty() {
            let batch = std::mem::take(&mut self.batch);
            let sent = self
                .full
                .as_ref()
                .is_some_and(|full| full.send(batch).is_ok());
            if !sent {
                return Err(self.stopped());
            }
        }
        // Closing the channel ends the thread's loop; it then flushes.
        self.full = None;
        self.join()
    }
}

impl Drop for PipelinedCsvWriter {
    fn drop(&mut self) {
        // Dropped without `finish` (an error elsewhere): let the thread end, ignore its result.
        self.full = None;
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::sink::block_on;

    /// A sample whose every float field holds a distinct value (so a column read from the wrong
    /// field shows), with awkward numbers for the formatter.
    fn distinct_sample() -> DynamicsSample {
        let mut next = 0.0;
        let mut v = || {
            next += 1.0;
            // Distinct, not round in decimal, spanning magnitudes.
            (next * std::f64::consts::PI).powi(3) * 10f64.powi(next as i32 % 23 - 11)
        };
        DynamicsSample {
            time_s: 0.123_456_789,
            driver_displacement_m: [v(), v()],
            driven_displacement_m: [v(), v()],
            driver_velocity_mps: [v(), v()],
            driven_velocity_mps: [v(), v()],
            driver_accel_mps2: [v(), -v()],
            driven_accel_mps2: [v(), v()],
            relative_rotation_m: [v(), v(), v()],
            mesh_deflection_m: v(),
            mesh_force_n: v(),
            mesh_stiffness_n_per_m: v(),
            transmission_error_m: 0.0,
            driver_angle_rad: v(),
            driven_angle_rad: v(),
            driver_speed_rad_s: v(),
            pairs_in_contact: 2,
            newest_pair_teeth: (17, 4),
            older_pair_teeth: (16, 3),
            cracked_pair_in_contact: true,
            crack_depth_m: 1.2e-3,
            load_torque_nm: 60.0,
            housing_rigid_displacement_m: [v(), v()],
            housing_rigid_velocity_mps: [v(), v()],
            housing_point_displacement_m: [[v(), v()], [v(), v()]],
            housing_point_accel_mps2: [[v(), v()], [v(), v()]],
            bearing_forces_n: [v(), v(), v(), v()],
            band_limited: true,
            band_limited_driver_displacement_m: [v(), v()],
            band_limited_driven_displacement_m: [v(), v()],
            band_limited_driver_accel_mps2: [v(), v()],
            band_limited_driven_accel_mps2: [v(), v()],
            band_limited_housing_displacement_m: [[v(), v()], [v(), v()]],
            band_limited_housing_accel_mps2: [[v(), v()], [v(), v()]],
            sensor_filtered_accel: [[[0.0; 3]; 2]; 2],
        }
    }

    fn sensor() -> SensorSample {
        SensorSample {
            index: 0,
            time_s: 0.25,
            accel_mps2: [1.0, -2.5, 1e-300],
        }
    }

    fn layouts() -> Vec<CsvLayout> {
        let mut all = Vec::new();
        for band_limited in [false, true] {
            for housing in [false, true] {
                for fitted in [
                    &[][..],
                    &[GearSide::Driver][..],
                    &[GearSide::Driver, GearSide::Driven][..],
                ] {
                    all.push(CsvLayout::new(band_limited, housing, fitted));
                }
            }
        }
        all
    }

    /// Header and row of `layout` for `model`, as (name, cell) pairs.
    fn table(layout: &CsvLayout, model: &DynamicsSample) -> Vec<(String, String)> {
        let sensors = vec![sensor(); layout.fitted().len()];
        let row = CsvRow {
            model,
            driver_torque_nm: 50.25,
            sensors: &sensors,
        };
        let mut bytes = Vec::new();
        layout.write_row(&mut bytes, &row);
        let line = String::from_utf8(bytes).unwrap();
        assert!(line.ends_with('\n') && !line[..line.len() - 1].contains('\n'));
        let names = layout.columns();
        let cells: Vec<String> = line.trim_end().split(',').map(str::to_owned).collect();
        assert_eq!(cells.len(), names.len(), "one value per column");
        names.into_iter().zip(cells).collect()
    }

    #[test]
    fn the_columns_follow_the_configuration() {
        let plain = CsvLayout::new(false, false, &[]).columns();
        assert_eq!(plain.len(), 1 + 12 + 14);
        assert_eq!(plain[0], "t_s");
        assert!(plain.contains(&"driver_point_accel_y_mps2".to_owned()));
        // Without band-limiting no plain-named measured column: the name would lie.
        assert!(!plain.contains(&"driver_accel_y_mps2".to_owned()));
        assert!(!plain.contains(&"driver_x_m".to_owned()));
        let banded = CsvLayout::new(true, false, &[]).columns();
        assert_eq!(banded.len(), plain.len() + 8);
        assert_eq!(banded[1], "driver_x_m");
        let housing = CsvLayout::new(true, true, &[GearSide::Driven]).columns();
        assert_eq!(housing.len(), banded.len() + 8 + 8 + 4 + 3);
        for name in [
            "driver_bearing_accel_y_mps2",
            "driven_bearing_point_accel_x_mps2",
            "driven_bearing_force_y_n",
            "sensor_driven_accel_z_mps2",
        ] {
            assert!(housing.contains(&name.to_owned()), "{name}");
        }
        let housing_point = CsvLayout::new(false, true, &[]).columns();
        assert!(housing_point.contains(&"driver_bearing_point_y_m".to_owned()));
        assert!(!housing_point.contains(&"driver_bearing_y_m".to_owned()));
        for layout in layouts() {
            let names = layout.columns();
            let unique: std::collections::BTreeSet<&String> = names.iter().collect();
            assert_eq!(unique.len(), names.len(), "{layout:?}: a name twice");
            assert!(names.iter().all(|n| !n.is_empty() && !n.contains(',')));
        }
    }

    // A name means the same value in every layout that has it, and the value under each name is
    // the field the module docs say.
    #[test]
    fn a_column_name_always_means_the_same_value() {
        let model = distinct_sample();
        let mut seen: std::collections::BTreeMap<String, String> = Default::default();
        for layout in layouts() {
            for (name, cell) in table(&layout, &model) {
                if let Some(before) = seen.insert(name.clone(), cell.clone()) {
                    assert_eq!(before, cell, "{name} changed meaning in {layout:?}");
                }
            }
        }
        let value = |name: &str| seen[name].parse::<f64>().unwrap();
        assert_eq!(
            value("driver_point_accel_y_mps2"),
            model.driver_accel_mps2[1]
        );
        assert_eq!(
            value("driver_accel_y_mps2"),
            model.band_limited_driver_accel_mps2[1]
        );
        assert_eq!(
            value("driven_x_m"),
            model.band_limited_driven_displacement_m[0]
        );
        assert_eq!(
            value("driven_point_vel_x_mps"),
            model.driven_velocity_mps[0]
        );
        assert_eq!(
            value("driven_bearing_accel_x_mps2"),
            model.band_limited_housing_accel_mps2[1][0]
        );
        assert_eq!(
            value("driven_bearing_point_y_m"),
            model.housing_point_displacement_m[1][1]
        );
        assert_eq!(value("driven_bearing_force_x_n"), model.bearing_forces_n[2]);
        assert_eq!(value("driver_torque_nm"), 50.25);
        assert_eq!(seen["pairs_in_contact"], "2");
        assert_eq!(seen["newest_pair_driver_tooth"], "17");
        assert_eq!(seen["cracked_pair_in_contact"], "1");
        assert_eq!(seen["sensor_driver_accel_z_mps2"], "1e-300");
        assert_eq!(seen["load_torque_nm"], "60.0");
    }

    // Every float parses back to the same bits, and the format is the one the docs describe.
    #[test]
    fn numbers_round_trip_exactly() {
        let model = distinct_sample();
        let layout = CsvLayout::new(true, true, &[GearSide::Driver]);
        let cells = table(&layout, &model);
        assert_eq!(cells.len(), layout.columns().len());
        for (name, cell) in cells {
            let parsed: f64 = cell.parse().unwrap();
            assert!(parsed.is_finite(), "{name}: {cell}");
        }
        let mut line = Vec::new();
        for v in [
            0.0,
            -0.0,
            0.25,
            1234.5,
            1.2e-7,
            3.4e35,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -1.0 / 3.0,
            0.1 + 0.2,
        ] {
            let sample = DynamicsSample {
                mesh_force_n: v,
                ..DynamicsSample::default()
            };
            let row = CsvRow {
                model: &sample,
                driver_torque_nm: v,
                sensors: &[],
            };
            line.clear();
            CsvLayout::new(false, false, &[]).write_row(&mut line, &row);
            let text = std::str::from_utf8(&line).unwrap().trim_end().to_owned();
            let last = text.rsplit(',').next().unwrap();
            assert_eq!(last.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{v:e}");
        }
        let text = |v: f64| zmij::Buffer::new().format(v).to_owned();
        assert_eq!(
            [
                text(0.0),
                text(60.0),
                text(0.25),
                text(1.2e-7),
                text(3.4e35)
            ],
            ["0.0", "60.0", "0.25", "1.2e-7", "3.4e+35"]
        );
    }

    /// A `Write` whose bytes stay readable after the writer that owns it is gone.
    #[derive(Clone, Default)]
    struct Shared(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// Fails every write after the first `ok` bytes.
    struct Failing {
        ok: usize,
    }

    impl Write for Failing {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if buf.len() > self.ok {
                return Err(std::io::Error::other("disk full"));
            }
            self.ok -= buf.len();
            Ok(buf.len())
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    // The pipelined writer writes the same bytes as the direct one, over many batches and a
    // partial last one, with sensors.
    #[test]
    fn the_pipelined_writer_writes_the_same_bytes() {
        let layout = CsvLayout::new(true, true, &[GearSide::Driver, GearSide::Driven]);
        let rows = 3 * PIPELINE_BATCH_ROWS + 77;
        let samples: Vec<(DynamicsSample, [SensorSample; 2])> = (0..rows)
            .map(|i| {
                let mut model = distinct_sample();
                model.time_s = i as f64 / 20_000.0;
                model.mesh_force_n = i as f64 * 0.1;
                let mut sensor = sensor();
                sensor.accel_mps2[1] = -(i as f64) / 3.0;
                (model, [sensor, sensor])
            })
            .collect();
        let mut direct = CsvWriter::new(Vec::new(), layout.clone()).unwrap();
        let shared = Shared::default();
        let mut pipelined = PipelinedCsvWriter::new(shared.clone(), layout).unwrap();
        for (i, (model, sensors)) in samples.iter().enumerate() {
            let row = CsvRow {
                model,
                driver_torque_nm: 40.0 + i as f64,
                sensors,
            };
            direct.write(&row).unwrap();
            if i % 2 == 0 {
                block_on(pipelined.send(&row)).unwrap();
            } else {
                pipelined.write(&row).unwrap();
            }
        }
        let mut expected = direct.out.clone();
        expected.extend_from_slice(&direct.buffer);
        assert_eq!(Sink::finish(pipelined).unwrap().rows, rows as u64);
        let got = shared.0.lock().unwrap().clone();
        assert_eq!(got.len(), expected.len());
        assert!(got == expected, "the pipelined bytes differ");
    }

    // A failing destination: the error comes back to the caller (from a write or from
    // finish), not lost on the thread.
    #[test]
    fn the_pipelined_writer_reports_write_errors() {
        let layout = CsvLayout::new(false, false, &[]);
        let model = distinct_sample();
        let row = CsvRow {
            model: &model,
            driver_torque_nm: 1.0,
            sensors: &[],
        };
        let mut writer = PipelinedCsvWriter::new(Failing { ok: 1000 }, layout).unwrap();
        let mut error = None;
        for _ in 0..20 * PIPELINE_BATCH_ROWS {
            if let Err(e) = writer.write(&row) {
                error = Some(e);
                break;
            }
        }
        let error = error
            .or_else(|| Sink::finish(writer).err())
            .expect("an error");
        assert_eq!(error.to_string(), "disk full");
    }

    #[test]
    fn the_writer_writes_the_header_then_every_row_in_blocks() {
        let model = DynamicsSample {
            time_s: 0.25,
            pairs_in_contact: 2,
            cracked_pair_in_contact: true,
            mesh_force_n: 1234.5,
            ..DynamicsSample::default()
        };
        let sensors = [sensor()];
        let row = CsvRow {
            model: &model,
            driver_torque_nm: 50.0,
            sensors: &sensors,
        };
        let layout = CsvLayout::new(false, false, &[GearSide::Driver]);
        let mut line = Vec::new();
        layout.write_row(&mut line, &row);
        // Enough rows to pass the flush threshold a few times.
        let rows = 3 * FLUSH_BYTES / line.len() + 7;
        let mut all = Vec::new();
        let mut writer = CsvWriter::new(&mut all, layout.clone()).unwrap();
        for i in 0..rows {
            if i % 2 == 0 {
                block_on(writer.send(&row)).unwrap();
            } else {
                writer.write(&row).unwrap();
            }
        }
        // Before finish, the last rows still sit in the writer's buffer; the earlier ones went
        // out in blocks.
        assert!(writer.out.len() > FLUSH_BYTES);
        assert!(writer.out.len() < layout.header().len() + 1 + rows * line.len());
        let summary = Sink::finish(writer).unwrap();
        assert_eq!(summary.rows, rows as u64);
        assert_eq!(all.len(), layout.header().len() + 1 + rows * line.len());
        let text = String::from_utf8(all).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), rows + 1);
        assert_eq!(lines[0], layout.header());
        let values: Vec<&str> = lines[1].split(',').collect();
        assert_eq!(values[0], "0.25");
        let at = |name: &str| layout.columns().iter().position(|c| c == name).unwrap();
        assert_eq!(values[at("mesh_force_n")], "1234.5");
        assert_eq!(values[at("pairs_in_contact")], "2");
        assert_eq!(values[at("cracked_pair_in_contact")], "1");
        assert_eq!(values[at("driver_torque_nm")], "50.0");
        assert_eq!(&values[values.len() - 3..], ["1.0", "-2.5", "1e-300"]);
        assert!(lines[1..].iter().all(|l| *l == lines[1]));
    }
}
