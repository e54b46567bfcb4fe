//! Parquet encoding of a run's tables (zstd, one row group per file, no timestamps: the same
//! run gives the same bytes).
//!
//! - features: one row per window and sensor; the run's labels repeated on every row, so the
//!   table alone is `X` and `y`.
//! - raw: one row per window and sensor with the samples as `list<float32>` per axis; joins
//!   the features on (`run_index`, `sensor`, `window_index`).
//! - labels: one row per run.
//!
//! Clipping: every features row says how many samples of its window clamped at full scale
//! (`saturated_samples_{x,y,z}`), every row of both tables how many of the run did per sensor
//! (`{driver,driven}_saturated_samples_{x,y,z}` of `{driver,driven}_sensor_samples`).

use std::sync::Arc;

use arrow_array::{
    ArrayRef, Float32Array, Float64Array, Int64Array, ListArray, RecordBatch, StringArray,
    UInt32Array, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;

use super::DatasetError;
use super::nuisance::NuisanceLabels;
use super::run::{FeatureRow, RawWindow, RunLabels, RunOutput};
use gearbox_sim_core::physics::{FAULT_KINDS, FaultLabel, GearSide};
use gearbox_sim_core::signal::{FeatureConfig, FeatureSet};

/// Columns under construction.
#[derive(Default)]
struct Columns {
    fields: Vec<Field>,
    arrays: Vec<ArrayRef>,
}

impl Columns {
    fn f64(&mut self, name: &str, values: impl IntoIterator<Item = f64>) {
        self.fields.push(Field::new(name, DataType::Float64, false));
        self.arrays
            .push(Arc::new(Float64Array::from_iter_values(values)));
    }
    fn u32(&mut self, name: &str, values: impl IntoIterator<Item = u32>) {
        self.fields.push(Field::new(name, DataType::UInt32, false));
        self.arrays
            .push(Arc::new(UInt32Array::from_iter_values(values)));
    }
    fn i64(&mut self, name: &str, values: impl IntoIterator<Item = i64>) {
        self.fields.push(Field::new(name, DataType::Int64, false));
        self.arrays
            .push(Arc::new(Int64Array::from_iter_values(values)));
    }
    fn u64(&mut self, name: &str, values: impl IntoIterator<Item = u64>) {
        self.fields.push(Field::new(name, DataType::UInt64, false));
        self.arrays
            .push(Arc::new(UInt64Array::from_iter_values(values)));
    }
    fn string<S: AsRef<str>>(&mut self, name: &str, values: impl IntoIterator<Item = S>) {
        self.fields.push(Field::new(name, DataType::Utf8, false));
        self.arrays
            .push(Arc::new(StringArray::from_iter_values(values)));
    }
    fn list_f32<'a>(&mut self, name: &str, values: impl IntoIterator<Item = &'a [f32]>) {
        let item = Arc::new(Field::new("item", DataType::Float32, false));
        let mut flat = Vec::new();
        let mut lengths = Vec::new();
        for v in values {
            flat.extend_from_slice(v);
            lengths.push(v.len());
        }
        let list = ListArray::new(
            item.clone(),
            arrow_buffer_offsets(lengths),
            Arc::new(Float32Array::from(flat)),
            None,
        );
        self.fields
            .push(Field::new(name, DataType::List(item), false));
        self.arrays.push(Arc::new(list));
    }

    fn into_parquet(self, table: &'static str) -> Result<Vec<u8>, DatasetError> {
        let parquet_error = |e: parquet::errors::ParquetError| DatasetError::Parquet {
            table,
            reason: e.to_string(),
        };
        let schema = Arc::new(Schema::new(self.fields));
        let batch = RecordBatch::try_new(schema.clone(), self.arrays).map_err(|e| {
            DatasetError::Parquet {
                table,
                reason: e.to_string(),
            }
        })?;
        let properties = WriterProperties::builder()
            .set_compression(Compression::ZSTD(
                ZstdLevel::try_new(3).map_err(parquet_error)?,
            ))
            .build();
        let mut bytes = Vec::new();
        let mut writer =
            ArrowWriter::try_new(&mut bytes, schema, Some(properties)).map_err(parquet_error)?;
        writer.write(&batch).map_err(parquet_error)?;
        writer.close().map_err(parquet_error)?;
        Ok(bytes)
    }
}

fn arrow_buffer_offsets(lengths: Vec<usize>) -> arrow_buffer::OffsetBuffer<i32> {
    arrow_buffer::OffsetBuffer::from_lengths(lengths)
}

/// Column names of the mesh-harmonic and sideband amplitudes, in [`FeatureSet`] order.
pub fn spectral_column_names() -> (Vec<String>, Vec<String>, Vec<String>) {
    let defaults = FeatureConfig::default();
    let h = defaults.mesh_harmonics;
    let k = defaults.sideband_orders;
    let harmonics = (1..=h).map(|n| format!("mesh_harmonic_{n}_mps2")).collect();
    let sidebands = |family: &str| {
        let mut names = Vec::new();
        for n in 1..=h {
            for order in (1..=k).rev() {
                names.push(format!("sideband_{family}_h{n}_lower{order}_mps2"));
            }
            for order in 1..=k {
                names.push(format!("sideband_{family}_h{n}_upper{order}_mps2"));
            }
        }
        names
    };
    (harmonics, sidebands("tracked"), sidebands("other"))
}

/// The fault columns of the labels, per tooth-fault kind of [`FAULT_KINDS`] after the crack
/// (whose own columns come first): `{kind}_gear` (`none` when absent), `{kind}_tooth` (-1 when
/// absent), then its severity columns (0 when absent). The eccentricity, a fault of a whole
/// gear that both gears may have at once, has its own columns per gear
/// ([`ECCENTRICITY_COLUMNS`]).
pub const FAULT_COLUMNS: &[(&str, &[(&str, FaultField)])] = &[
    (
        "spall",
        &[
            ("spall_depth_m", FaultField::DepthM),
            ("spall_length_m", FaultField::LengthM),
            ("spall_width_m", FaultField::WidthM),
        ],
    ),
    (
        "pitting",
        &[
            ("pitting_count", FaultField::Count),
            ("pitting_depth_m", FaultField::DepthM),
            ("pitting_max_radius_m", FaultField::LengthM),
        ],
    ),
    (
        "chip",
        &[
            ("chip_length_m", FaultField::LengthM),
            ("chip_width_m", FaultField::WidthM),
        ],
    ),
    ("missing_tooth", &[]),
];

/// The eccentricity columns, per gear: amplitude (m) and phase (rad), 0 when that gear runs
/// true.
pub const ECCENTRICITY_COLUMNS: [(GearSide, &str, &str); 2] = [
    (
        GearSide::Driver,
        "eccentricity_driver_m",
        "eccentricity_driver_phase_rad",
    ),
    (
        GearSide::Driven,
        "eccentricity_driven_m",
        "eccentricity_driven_phase_rad",
    ),
];

/// A severity field of a [`FaultLabel`] as a label column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultField {
    /// `depth_m`.
    DepthM,
    /// `length_m`.
    LengthM,
    /// `width_m`.
    WidthM,
    /// `count` (a u32 column).
    Count,
    /// `amplitude_m`.
    AmplitudeM,
    /// `phase_rad`.
    PhaseRad,
}

impl FaultField {
    fn of(self, label: &FaultLabel) -> f64 {
        match self {
            FaultField::DepthM => label.depth_m,
            FaultField::LengthM => label.length_m,
            FaultField::WidthM => label.width_m,
            FaultField::Count => f64::from(label.count),
            FaultField::AmplitudeM => label.amplitude_m,
            FaultField::PhaseRad => label.phase_rad,
        }
    }
}

/// The active kinds of a run joined by `+` in [`FAULT_KINDS`] order (`none` when healthy), e.g.
/// `crack+spall`.
pub fn fault_kinds(labels: &RunLabels) -> String {
    let mut kinds: Vec<&str> = labels.faults.iter().map(|f| f.kind).collect();
    kinds.sort_by_key(|k| {
        FAULT_KINDS
            .iter()
            .position(|x| x == k)
            .unwrap_or(usize::MAX)
    });
    kinds.dedup();
    if kinds.is_empty() {
        "none".to_string()
    } else {
        kinds.join("+")
    }
}

fn fault_columns<'a>(columns: &mut Columns, labels: impl Iterator<Item = &'a RunLabels> + Clone) {
    let kinds: Vec<String> = labels.clone().map(fault_kinds).collect();
    columns.string("fault_kinds", kinds.iter().map(String::as_str));
    columns.u32("fault_count", labels.clone().map(|l| l.faults.len() as u32));
    for (kind, fields) in FAULT_COLUMNS {
        // The first fault of the kind (a tooth carries one fault; a second one of a kind is
        // in `fault_kinds` and `fault_count` only).
        let first = |l: &'a RunLabels| l.faults.iter().find(|f| f.kind == *kind);
        columns.string(
            &format!("{kind}_gear"),
            labels
                .clone()
                .map(|l| first(l).map_or("none", |f| f.gear.as_str())),
        );
        columns.i64(
            &format!("{kind}_tooth"),
            labels
                .clone()
                .map(|l| first(l).and_then(|f| f.tooth).map_or(-1, i64::from)),
        );
        for &(name, field) in fields.iter() {
            if field == FaultField::Count {
                columns.u32(
                    name,
                    labels.clone().map(|l| first(l).map_or(0, |f| f.count)),
                );
            } else {
                columns.f64(
                    name,
                    labels
                        .clone()
                        .map(|l| first(l).map_or(0.0, |f| field.of(f))),
                );
            }
        }
    }
    for (gear, amplitude_column, phase_column) in ECCENTRICITY_COLUMNS {
        let of_gear = move |l: &'a RunLabels| {
            l.faults
                .iter()
                .find(|f| f.kind == "eccentricity" && f.gear == gear)
        };
        columns.f64(
            amplitude_column,
            labels
                .clone()
                .map(move |l| of_gear(l).map_or(0.0, |f| f.amplitude_m)),
        );
        columns.f64(
            phase_column,
            labels
                .clone()
                .map(move |l| of_gear(l).map_or(0.0, |f| f.phase_rad)),
        );
    }
}

fn label_columns<'a>(columns: &mut Columns, labels: impl Iterator<Item = &'a RunLabels> + Clone) {
    columns.u64("run_index", labels.clone().map(|l| l.run_index));
    columns.string("label", labels.clone().map(|l| l.label.as_str()));
    columns.u32("group", labels.clone().map(|l| l.group));
    columns.f64("crack_depth_m", labels.clone().map(|l| l.crack_depth_m));
    columns.f64("crack_angle_deg", labels.clone().map(|l| l.crack_angle_deg));
    columns.string("crack_gear", labels.clone().map(|l| l.crack_gear.as_str()));
    columns.u32("crack_tooth", labels.clone().map(|l| l.crack_tooth));
    fault_columns(columns, labels.clone());
    columns.f64("load_torque_nm", labels.clone().map(|l| l.load_torque_nm));
    columns.f64(
        "driver_speed_rpm",
        labels.clone().map(|l| l.driver_speed_rpm),
    );
    columns.string(
        "driver_sensor",
        labels.clone().map(|l| l.driver_sensor.as_str()),
    );
    columns.string(
        "driven_sensor",
        labels.clone().map(|l| l.driven_sensor.as_str()),
    );
    columns.string(
        "driver_location",
        labels.clone().map(|l| l.driver_location.as_str()),
    );
    columns.string(
        "driven_location",
        labels.clone().map(|l| l.driven_location.as_str()),
    );
    for (i, side) in ["driver", "driven"].iter().enumerate() {
        columns.u64(
            &format!("{side}_sensor_samples"),
            labels.clone().map(|l| l.sensor_samples[i]),
        );
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            columns.u64(
                &format!("{side}_saturated_samples_{name}"),
                labels.clone().map(|l| l.saturated_samples[i][axis]),
            );
        }
    }
    columns.u64("noise_seed", labels.clone().map(|l| l.noise_seed));
    columns.u64("run_seed", labels.clone().map(|l| l.run_seed));
    columns.f64("duration_s", labels.clone().map(|l| l.duration_s));
    nuisance_columns(columns, labels);
}

/// The nuisance block (docs/design/nuisances.md): present when the run's labels have it (every
/// run of a spec that names a `nuisance.*` parameter).
fn nuisance_columns<'a>(
    columns: &mut Columns,
    labels: impl Iterator<Item = &'a RunLabels> + Clone,
) {
    let Some(nuisances) = labels
        .clone()
        .map(|l| l.nuisance.as_ref())
        .collect::<Option<Vec<&NuisanceLabels>>>()
    else {
        return;
    };
    let all = || nuisances.iter().copied();
    columns.u64("nuisance_seed", all().map(|n| n.seed));
    columns.f64(
        "nuisance_speed_mean_offset_rpm",
        all().map(|n| n.speed_mean_offset_rpm),
    );
    columns.f64(
        "nuisance_speed_drift_rms_rpm",
        all().map(|n| n.speed_drift_rms_rpm),
    );
    columns.f64(
        "nuisance_speed_jitter_rms_rpm",
        all().map(|n| n.speed_jitter_rms_rpm),
    );
    columns.f64(
        "nuisance_load_noise_rms_nm",
        all().map(|n| n.load_noise_rms_nm),
    );
    columns.f64(
        "nuisance_load_ripple_amplitude_nm",
        all().map(|n| n.load_ripple_amplitude_nm),
    );
    for (i, side) in ["driver", "driven"].iter().enumerate() {
        columns.f64(
            &format!("sensor_gain_{side}"),
            all().map(|n| n.sensor_gain[i]),
        );
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            columns.f64(
                &format!("sensor_misalignment_{side}_{name}_rad"),
                all().map(|n| n.sensor_misalignment_rad[i][axis]),
            );
        }
    }
}

/// The features table of a run (labels repeated on every row).
pub fn features_parquet(output: &RunOutput) -> Result<Vec<u8>, DatasetError> {
    let rows = &output.features;
    let (harmonic_names, tracked_names, other_names) = spectral_column_names();
    for row in rows {
        let f = &row.features;
        if f.mesh_harmonic_amplitudes.len() != harmonic_names.len()
            || f.sideband_amplitudes_tracked.len() != tracked_names.len()
            || f.sideband_amplitudes_other.len() != other_names.len()
        {
            return Err(DatasetError::Parquet {
                table: "features",
                reason: format!(
                    "window {} has {} harmonics, expected {}",
                    row.window_index,
                    f.mesh_harmonic_amplitudes.len(),
                    harmonic_names.len()
                ),
            });
        }
    }
    let mut c = Columns::default();
    label_columns(&mut c, std::iter::repeat_n(&output.labels, rows.len()));
    c.string("sensor", rows.iter().map(|r| r.side.as_str()));
    c.u32("window_index", rows.iter().map(|r| r.window_index));
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        c.u64(
            &format!("saturated_samples_{name}"),
            rows.iter().map(|r| r.saturated_samples[axis]),
        );
    }
    let scalar = |c: &mut Columns, name: &str, get: fn(&FeatureSet) -> f64| {
        c.f64(name, rows.iter().map(|r: &FeatureRow| get(&r.features)));
    };
    scalar(&mut c, "window_start_s", |f| f.window_start_s);
    scalar(&mut c, "window_duration_s", |f| f.window_duration_s);
    c.u32("sample_count", rows.iter().map(|r| r.features.sample_count));
    scalar(&mut c, "sample_rate_hz", |f| f.sample_rate_hz);
    scalar(&mut c, "rms_mps2", |f| f.rms);
    scalar(&mut c, "kurtosis", |f| f.kurtosis);
    scalar(&mut c, "crest_factor", |f| f.crest_factor);
    scalar(&mut c, "peak_to_peak_mps2", |f| f.peak_to_peak);
    scalar(&mut c, "skewness", |f| f.skewness);
    scalar(&mut c, "mesh_frequency_hz", |f| f.mesh_frequency_hz);
    scalar(&mut c, "tracked_shaft_frequency_hz", |f| {
        f.tracked_shaft_frequency_hz
    });
    scalar(&mut c, "other_shaft_frequency_hz", |f| {
        f.other_shaft_frequency_hz
    });
    for (i, name) in harmonic_names.iter().enumerate() {
        c.f64(
            name,
            rows.iter().map(|r| r.features.mesh_harmonic_amplitudes[i]),
        );
    }
    for (i, name) in tracked_names.iter().enumerate() {
        c.f64(
            name,
            rows.iter()
                .map(|r| r.features.sideband_amplitudes_tracked[i]),
        );
    }
    for (i, name) in other_names.iter().enumerate() {
        c.f64(
            name,
            rows.iter().map(|r| r.features.sideband_amplitudes_other[i]),
        );
    }
    scalar(&mut c, "sideband_energy_ratio", |f| f.sideband_energy_ratio);
    scalar(&mut c, "fm0", |f| f.fm0);
    scalar(&mut c, "fm4", |f| f.fm4);
    scalar(&mut c, "m6a", |f| f.m6a);
    scalar(&mut c, "m8a", |f| f.m8a);
    scalar(&mut c, "na4", |f| f.na4);
    scalar(&mut c, "nb4", |f| f.nb4);
    scalar(&mut c, "energy_ratio", |f| f.energy_ratio);
    scalar(&mut c, "sideband_level_factor", |f| f.sideband_level_factor);
    scalar(&mut c, "sideband_index_mps2", |f| f.sideband_index);
    scalar(&mut c, "envelope_tracked_shaft_amplitude_mps2", |f| {
        f.envelope_tracked_shaft_amplitude
    });
    c.u32(
        "tsa_revolutions",
        rows.iter().map(|r| r.features.tsa_revolutions),
    );
    c.into_parquet("features")
}

/// The raw-window table of a run.
pub fn raw_parquet(output: &RunOutput) -> Result<Vec<u8>, DatasetError> {
    let rows: &[RawWindow] = &output.raw;
    let mut c = Columns::default();
    c.u64("run_index", rows.iter().map(|_| output.labels.run_index));
    c.string("label", rows.iter().map(|_| output.labels.label.as_str()));
    c.string("sensor", rows.iter().map(|r| r.side.as_str()));
    c.u32("window_index", rows.iter().map(|r| r.window_index));
    c.u64(
        "first_sample_index",
        rows.iter().map(|r| r.first_sample_index),
    );
    c.f64(
        "first_sample_time_s",
        rows.iter().map(|r| r.first_sample_time_s),
    );
    c.f64("sample_rate_hz", rows.iter().map(|r| r.sample_rate_hz));
    for (axis, name) in ["accel_x_mps2", "accel_y_mps2", "accel_z_mps2"]
        .iter()
        .enumerate()
    {
        c.list_f32(name, rows.iter().map(|r| r.accel_mps2[axis].as_slice()));
    }
    c.into_parquet("raw")
}

/// The one-row labels table of a run, with its window count.
pub fn labels_parquet(output: &RunOutput) -> Result<Vec<u8>, DatasetError> {
    let mut c = Columns::default();
    label_columns(&mut c, std::iter::once(&output.labels));
    c.u32("feature_rows", [output.features.len() as u32]);
    c.into_parquet("labels")
}
