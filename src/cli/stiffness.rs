//! `gearbox_sim stiffness`: the mesh-stiffness table of one revolution of the cracked gear.
//!
//! Contract (other tools parse it): CSV on stdout with a header row, or `--format json`;
//! rows cover one revolution of the cracked gear from the instant its pair enters contact;
//! cells of the cracked pair are empty (CSV) or null (JSON) while it is out of contact.
//! An eccentricity does not change the stiffness: it adds a column with its transmission error
//! `transmission_error_m` at each row's angle (and an `eccentricity` object in JSON).

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::ConfigArgs;
use super::error::{CommandError, ErrorKind, usage_if};
use gearbox_sim_core::config::GearboxConfig;
use gearbox_sim_core::physics::stiffness_table::{StiffnessTable, revolution_table};
use gearbox_sim_core::physics::{MeshStiffness, PairStiffness, Quadrature};
use gearbox_sim_study::plot::{Chart, Series, draw_charts};

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TableFormat {
    /// Comma-separated values with a header row.
    Csv,
    /// One JSON object with a summary and the rows.
    Json,
}

/// Flags of `gearbox_sim stiffness`.
#[derive(Debug, Args)]
pub struct StiffnessArgs {
    #[command(flatten)]
    config: ConfigArgs,
    /// Driver-angle step between rows, degrees.
    #[arg(
        long,
        value_name = "D",
        default_value_t = 0.1,
        allow_negative_numbers = true
    )]
    step_deg: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = TableFormat::Csv)]
    format: TableFormat,
    /// Also draw the curve, healthy vs cracked, into this .png or .svg file.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

/// Errors of the stiffness command.
#[derive(Debug, thiserror::Error)]
pub enum StiffnessCommandError {
    /// Bad configuration.
    #[error(transparent)]
    Config(#[from] gearbox_sim_core::config::ConfigError),
    /// The physics rejected the configuration.
    #[error(transparent)]
    Physics(#[from] gearbox_sim_core::physics::PhysicsError),
    /// Bad flag value.
    #[error("--step-deg {0}: {1}")]
    Step(f64, String),
    /// The plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] gearbox_sim_study::plot::PlotError),
    /// Writing the output failed.
    #[error("writing the output")]
    Io(#[from] std::io::Error),
}

/// Usage unless writing failed.
impl CommandError for StiffnessCommandError {
    fn kind(&self) -> ErrorKind {
        usage_if(!matches!(self, StiffnessCommandError::Io(_)))
    }
}

/// The column names of the CSV (and the keys of JSON rows), in order.
pub const COLUMNS: [&str; 17] = [
    "driver_angle_deg",
    "k_mesh_n_per_m",
    "pairs_in_contact",
    "k_mesh_healthy_n_per_m",
    "cracked_pair_in_contact",
    "cracked_pair_position_m",
    "cracked_pair_k_n_per_m",
    "cracked_pair_hertz_k_n_per_m",
    "cracked_tooth_bending_k_n_per_m",
    "cracked_tooth_shear_k_n_per_m",
    "cracked_tooth_axial_k_n_per_m",
    "cracked_tooth_foundation_k_n_per_m",
    "mating_tooth_bending_k_n_per_m",
    "mating_tooth_shear_k_n_per_m",
    "mating_tooth_axial_k_n_per_m",
    "mating_tooth_foundation_k_n_per_m",
    "cracked_tooth_beam_k_n_per_m",
];

/// One fault beside the crack in the report (zero-severity faults are not listed).
pub struct FaultSummary {
    /// `spall`, `pitting`, `chip` or `missing_tooth`.
    pub kind: &'static str,
    /// Its gear.
    pub gear: gearbox_sim_core::physics::GearSide,
    /// Its tooth.
    pub tooth: u32,
    /// Its severity: depth (spall, m), pit count, chip length (m), 1 for a missing tooth.
    pub severity: f64,
}

/// The per-fault columns appended after [`COLUMNS`] for each active fault, `{kind}_` first.
pub const FAULT_COLUMNS: [&str; 4] = [
    "pair_in_contact",
    "pair_k_n_per_m",
    "pair_hertz_k_n_per_m",
    "tooth_beam_k_n_per_m",
];

/// Everything the command computes.
pub struct StiffnessReport {
    /// The active faults beside the crack, in the order of the rows' fault columns.
    pub faults: Vec<FaultSummary>,
    /// The configuration used.
    pub config: GearboxConfig,
    /// The sampled revolution.
    pub table: StiffnessTable,
    /// Contact ratio.
    pub contact_ratio: f64,
    /// Mesh frequency at the configured speed, Hz.
    pub mesh_frequency_hz: f64,
    /// Mean mesh stiffness over the revolution (quadrature, not the rows), N/m.
    pub mean_n_per_m: f64,
    /// Minimum over the rows, N/m.
    pub min_n_per_m: f64,
    /// Maximum over the rows, N/m.
    pub max_n_per_m: f64,
}

/// Builds the engines and samples the revolution.
pub fn compute(
    config: GearboxConfig,
    step_deg: f64,
) -> Result<StiffnessReport, StiffnessCommandError> {
    let cracks = config.crack.to_cracks();
    let mut engine = MeshStiffness::new(
        &config.gears,
        &config.material,
        &cracks,
        Quadrature::default(),
    )?;
    engine.set_faults(&config.faults.to_faults())?;
    let faults = engine
        .faults()
        .map(|f| {
            let severity = config
                .faults
                .active()
                .into_iter()
                .find(|a| a.1 == f.gear && a.2 == f.tooth)
                .map_or(0.0, |a| a.3);
            FaultSummary {
                kind: f.kind.as_str(),
                gear: f.gear,
                tooth: f.tooth,
                severity,
            }
        })
        .collect();
    let healthy_cracks: Vec<_> = cracks
        .iter()
        .map(|c| gearbox_sim_core::physics::ToothCrack {
            depth_profile_m: vec![0.0],
            ..c.clone()
        })
        .collect();
    let healthy = MeshStiffness::new(
        &config.gears,
        &config.material,
        &healthy_cracks,
        Quadrature::default(),
    )?;
    let period_deg =
        engine.geometry().mesh_angle_rad().to_degrees() * engine.period_mesh_cycles() as f64;
    if !(step_deg.is_finite() && step_deg > 0.0) {
        return Err(StiffnessCommandError::Step(
            step_deg,
            "must be a positive number of degrees".into(),
        ));
    }
    if step_deg > period_deg {
        return Err(StiffnessCommandError::Step(
            step_deg,
            format!(
                "is longer than one revolution of the cracked gear ({period_deg} deg of driver angle)"
            ),
        ));
    }
    if period_deg / step_deg > 1e7 {
        return Err(StiffnessCommandError::Step(
            step_deg,
            "gives more than 10 million rows".into(),
        ));
    }
    let table = revolution_table(&engine, &healthy, step_deg);
    let (min, max) = table
        .rows
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
            (lo.min(r.k_mesh_n_per_m), hi.max(r.k_mesh_n_per_m))
        });
    Ok(StiffnessReport {
        contact_ratio: engine.geometry().contact_ratio,
        mesh_frequency_hz: config.operating.mesh_frequency_hz(&config.gears),
        mean_n_per_m: engine.mean_stiffness_n_per_m(),
        min_n_per_m: min,
        max_n_per_m: max,
        table,
        config,
        faults,
    })
}

/// The column names with the per-fault columns of `report`.
fn columns(report: &StiffnessReport) -> Vec<String> {
    let mut names: Vec<String> = COLUMNS.iter().map(|c| (*c).to_owned()).collect();
    for fault in &report.faults {
        names.extend(FAULT_COLUMNS.iter().map(|c| format!("{}_{c}", fault.kind)));
    }
    if report.eccentric() {
        names.push(TRANSMISSION_ERROR_COLUMN.to_owned());
    }
    names
}

/// The column of the eccentricity's transmission error (only with an eccentricity).
pub const TRANSMISSION_ERROR_COLUMN: &str = "transmission_error_m";

impl StiffnessReport {
    /// Whether an eccentricity is configured (it adds the transmission-error column).
    pub fn eccentric(&self) -> bool {
        !self.config.faults.eccentricity.is_zero()
    }

    /// The eccentricity's transmission error at a row (m): the row's angle is counted from the
    /// reference pair's entry, the eccentricity's shaft angles from pair 0's.
    fn transmission_error_m(
        &self,
        row: &gearbox_sim_core::physics::stiffness_table::StiffnessRow,
    ) -> f64 {
        let gears = &self.config.gears;
        let (z1, z2) = (f64::from(gears.driver_teeth), f64::from(gears.driven_teeth));
        let reference_rad = f64::from(self.table.reference_tooth.1) * std::f64::consts::TAU / z1;
        self.config
            .faults
            .eccentricity
            .at(reference_rad + row.driver_angle_deg.to_radians(), z1 / z2)
            .error_m
    }
}

/// The per-fault values of a row (pair in contact 0/1, pair k, Hertz k, the faulty tooth's
/// beam k), after the values of [`row_values`].
fn fault_values(
    report: &StiffnessReport,
    row: &gearbox_sim_core::physics::stiffness_table::StiffnessRow,
) -> Vec<Option<f64>> {
    report
        .faults
        .iter()
        .zip(&row.fault_pairs)
        .flat_map(|(fault, pair)| {
            let tooth = pair.as_ref().map(|p| match fault.gear {
                gearbox_sim_core::physics::GearSide::Driver => &p.driver,
                gearbox_sim_core::physics::GearSide::Driven => &p.driven,
            });
            [
                Some(if pair.is_some() { 1.0 } else { 0.0 }),
                pair.as_ref().map(|p| p.stiffness_n_per_m),
                pair.as_ref().map(|p| p.hertz_n_per_m),
                tooth.map(|t| t.beam_n_per_m),
            ]
        })
        .collect()
}

fn row_values(
    row: &gearbox_sim_core::physics::stiffness_table::StiffnessRow,
    reference_driver: bool,
) -> [Option<f64>; 17] {
    let pair: Option<&PairStiffness> = row.cracked_pair.as_ref();
    let (cracked, mating) = match pair {
        Some(p) if reference_driver => (Some(&p.driver), Some(&p.driven)),
        Some(p) => (Some(&p.driven), Some(&p.driver)),
        None => (None, None),
    };
    [
        Some(row.driver_angle_deg),
        Some(row.k_mesh_n_per_m),
        Some(row.pairs_in_contact as f64),
        Some(row.k_mesh_healthy_n_per_m),
        Some(if pair.is_some() { 1.0 } else { 0.0 }),
        pair.map(|p| p.position_m),
        pair.map(|p| p.stiffness_n_per_m),
        pair.map(|p| p.hertz_n_per_m),
        cracked.map(|t| t.bending_n_per_m),
        cracked.map(|t| t.shear_n_per_m),
        cracked.map(|t| t.axial_n_per_m),
        cracked.map(|t| t.foundation_n_per_m),
        mating.map(|t| t.bending_n_per_m),
        mating.map(|t| t.shear_n_per_m),
        mating.map(|t| t.axial_n_per_m),
        mating.map(|t| t.foundation_n_per_m),
        cracked.map(|t| t.beam_n_per_m),
    ]
}

fn json_number(v: f64) -> serde_json::Value {
    // Infinite stiffness (no foundation in the clamped model) has no JSON number: null.
    serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number)
}

/// The row angle without the float noise of `i * step` (1e-9 deg is far below any step).
fn format_angle(deg: f64) -> String {
    let text = format!("{deg:.9}");
    text.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// Writes the report as CSV.
pub fn write_csv(report: &StiffnessReport, out: &mut dyn Write) -> std::io::Result<()> {
    writeln!(out, "{}", columns(report).join(","))?;
    let fault_cells = report.faults.len() * FAULT_COLUMNS.len();
    let driver = report.table.reference_tooth.0 == gearbox_sim_core::physics::GearSide::Driver;
    let mut line = String::new();
    for row in &report.table.rows {
        line.clear();
        let mut values = row_values(row, driver).to_vec();
        values.extend(fault_values(report, row));
        if report.eccentric() {
            values.push(Some(report.transmission_error_m(row)));
        }
        for (i, value) in values.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            let fault_column = i >= COLUMNS.len() && i < COLUMNS.len() + fault_cells;
            let count_column = i == 2
                || i == 4
                || (fault_column && (i - COLUMNS.len()).is_multiple_of(FAULT_COLUMNS.len()));
            match value {
                Some(v) if count_column => line.push_str(&format!("{}", *v as u32)),
                Some(v) if i == 0 => line.push_str(&format_angle(*v)),
                Some(v) => line.push_str(&format!("{v}")),
                None => {}
            }
        }
        writeln!(out, "{line}")?;
    }
    Ok(())
}

/// Writes the report as JSON.
pub fn write_json(report: &StiffnessReport, out: &mut dyn Write) -> std::io::Result<()> {
    let fault_cells = report.faults.len() * FAULT_COLUMNS.len();
    let driver = report.table.reference_tooth.0 == gearbox_sim_core::physics::GearSide::Driver;
    let rows: Vec<serde_json::Value> = report
        .table
        .rows
        .iter()
        .map(|row| {
            let mut values = row_values(row, driver).to_vec();
            values.extend(fault_values(report, row));
            if report.eccentric() {
                values.push(Some(report.transmission_error_m(row)));
            }
            let map: serde_json::Map<String, serde_json::Value> = columns(report)
                .into_iter()
                .zip(values)
                .enumerate()
                .map(|(i, (name, value))| {
                    let flag = i == 4
                        || (i >= COLUMNS.len()
                            && i < COLUMNS.len() + fault_cells
                            && (i - COLUMNS.len()).is_multiple_of(FAULT_COLUMNS.len()));
                    let v = match value {
                        Some(v) if i == 2 => serde_json::Value::from(v as u32),
                        Some(v) if flag => serde_json::Value::Bool(v > 0.0),
                        Some(v) => json_number(v),
                        None => serde_json::Value::Null,
                    };
                    (name, v)
                })
                .collect();
            serde_json::Value::Object(map)
        })
        .collect();
    let crack = &report.config.crack;
    let mut doc = serde_json::json!({
        "contact_ratio": report.contact_ratio,
        "mesh_frequency_hz": report.mesh_frequency_hz,
        "k_mesh_mean_n_per_m": report.mean_n_per_m,
        "k_mesh_min_n_per_m": report.min_n_per_m,
        "k_mesh_max_n_per_m": report.max_n_per_m,
        "period_driver_deg": report.table.period_deg,
        "crack": {
            "gear": crack.gear.as_str(),
            "tooth": crack.tooth,
            "depth_m": crack.depth_m,
            "angle_deg": crack.angle_deg,
            "width_profile": crack.width_profile,
        },
        "rows": rows,
    });
    // Only with faults beside the crack, so that the crack-only document stays as it was.
    if !report.faults.is_empty() {
        doc["faults"] = report
            .faults
            .iter()
            .map(|f| {
                serde_json::json!({
                    "kind": f.kind,
                    "gear": f.gear.as_str(),
                    "tooth": f.tooth,
                    "severity": f.severity,
                })
            })
            .collect();
    }
    if report.eccentric() {
        let e = &report.config.faults.eccentricity;
        doc["eccentricity"] = serde_json::json!({
            "driver_m": e.driver_m,
            "driver_phase_rad": e.driver_phase_rad,
            "driven_m": e.driven_m,
            "driven_phase_rad": e.driven_phase_rad,
            "changes_stiffness": false,
            "note": "an eccentricity leaves the mesh stiffness unchanged; it adds the transmission error transmission_error_m along the line of action, and the dynamics the force k_mesh (delta + e) + c_mesh (delta' + e')",
        });
    }
    serde_json::to_writer(&mut *out, &doc)?;
    writeln!(out)
}

/// Draws healthy vs cracked mesh stiffness over the revolution.
pub fn plot(
    report: &StiffnessReport,
    path: &std::path::Path,
) -> Result<(), gearbox_sim_study::plot::PlotError> {
    let rows = &report.table.rows;
    let to_series = |label: &str,
                     f: &dyn Fn(
        &gearbox_sim_core::physics::stiffness_table::StiffnessRow,
    ) -> f64| Series {
        label: label.into(),
        points: rows
            .iter()
            .map(|r| (r.driver_angle_deg, f(r) / 1e8))
            .collect(),
    };
    let crack = &report.config.crack;
    let mut title = format!(
        "Mesh stiffness over one revolution of the {} gear (tooth {} cracked, q0 = {} mm, {} deg)",
        crack.gear.as_str(),
        crack.tooth,
        crack.depth_m * 1e3,
        crack.angle_deg
    );
    if !report.faults.is_empty() {
        let list: Vec<String> = report
            .faults
            .iter()
            .map(|f| format!("{} on {} tooth {}", f.kind, f.gear.as_str(), f.tooth))
            .collect();
        title = format!(
            "Mesh stiffness over {:.0} deg of driver angle (q0 = {} mm; {})",
            report.table.period_deg,
            crack.depth_m * 1e3,
            list.join(", ")
        );
    }
    let chart = Chart::new(
        &title,
        "driver angle from the cracked pair's entry [deg]",
        "k_mesh [1e8 N/m]",
        vec![
            to_series("healthy", &|r| r.k_mesh_healthy_n_per_m),
            to_series(
                if report.faults.is_empty() {
                    "cracked"
                } else {
                    "faulty"
                },
                &|r| r.k_mesh_n_per_m,
            ),
        ],
    );
    draw_charts(path, &[chart], 1400, 600)
}

/// Runs the command.
pub fn run(args: &StiffnessArgs, out: &mut dyn Write) -> Result<(), StiffnessCommandError> {
    let config = args.config.load()?;
    let report = compute(config, args.step_deg)?;
    if let Some(path) = &args.plot {
        plot(&report, path)?;
    }
    match args.format {
        TableFormat::Csv => write_csv(&report, out)?,
        TableFormat::Json => write_json(&report, out)?,
    }
    out.flush()?;
    Ok(())
}
