//! `gearbox_sim reproduce` at the process boundary: the files it promises (PNG and SVG
//! signatures, CSV columns and rows), claims that are computed from the numbers it writes (not
//! hard-coded), determinism whatever the thread count, and usage errors (exit code 2, message
//! naming the flag, no files). A small study keeps it fast in a debug build: depths 0 and
//! 1.2 mm plus a 0.6 mm grid, 0.1 s records (4 revolutions of the cracked gear) after 0.02 s;
//! the housing study with one feature window (0.8 s) per depth and a healthy run of 0.8 s.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gearbox_sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearbox_sim"))
}

const SMALL: [&str; 16] = [
    "--depths-mm",
    "0,1.2",
    "--duration-s",
    "0.1",
    "--settling-s",
    "0.02",
    "--trend-step-mm",
    "0.6",
    "--trend-max-mm",
    "1.2",
    "--stiffness-step-deg",
    "0.25",
    "--housing-windows",
    "1",
    "--healthy-run-s",
    "0.8",
];

fn reproduce(out: &Path, extra: &[&str]) -> Output {
    gearbox_sim()
        .arg("reproduce")
        .arg("--out")
        .arg(out)
        .args(SMALL)
        .args(extra)
        .output()
        .expect("runs")
}

/// The default small study, run once and shared by the tests that only read its files (in
/// cargo's per-target scratch directory, replaced on every test run; the directory does not
/// exist before, so this also checks that `--out` is created).
fn shared_run() -> &'static Path {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_reproduce_shared");
        if dir.exists() {
            std::fs::remove_dir_all(&dir).expect("clean the previous run");
        }
        run_ok(&dir, &["--threads", "2"])
    })
}

fn run_ok(dir: &Path, extra: &[&str]) -> PathBuf {
    let out = reproduce(dir, extra);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir.to_owned()
}

struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path).expect("csv");
        let mut lines = text.lines();
        let header = lines
            .next()
            .expect("header")
            .split(',')
            .map(str::to_owned)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
            .collect();
        Self { header, rows }
    }

    fn column(&self, name: &str) -> Vec<f64> {
        let i = self
            .header
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows.iter().map(|r| r[i]).collect()
    }
}

fn claims(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("reproduction.json")).expect("json"))
        .expect("valid JSON")
}

fn claim<'a>(doc: &'a serde_json::Value, id: &str) -> &'a serde_json::Value {
    doc["claims"]
        .as_array()
        .expect("claims")
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no claim {id}"))
}

#[test]
fn writes_every_figure_as_png_and_svg_and_the_tables() {
    let dir = shared_run();
    for stem in [
        "fig07_mesh_stiffness",
        "fig08_cracked_pair_stiffness",
        "fig09_mean_stiffness_reduction",
        "fig10_driver_y_displacement",
        "fig11_12_spectra",
        "fig13_sideband_zoom",
        "fig14_rms_kurtosis",
        "housing_spectra",
        "housing_indicator_trends",
    ] {
        let png = std::fs::read(dir.join(format!("{stem}.png"))).expect("png");
        // PNG signature (ISO/IEC 15948, 5.2).
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png");
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).expect("svg");
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{stem}.svg"
        );
    }
    for csv in [
        "fig07_mesh_stiffness.csv",
        "fig07_mesh_stiffness_passage.csv",
        "fig08_cracked_pair_stiffness.csv",
        "fig09_mean_stiffness_reduction.csv",
        "fig10_driver_y_displacement.csv",
        "fig11_12_spectra.csv",
        "reproduction.csv",
        "housing_spectra.csv",
        "housing_indicators.csv",
    ] {
        let table = Table::read(&dir.join(csv));
        assert!(!table.rows.is_empty(), "{csv} has no rows");
        assert!(
            table.rows.iter().all(|r| r.len() == table.header.len()),
            "{csv}"
        );
    }
    // Fig. 10 covers the paper's 0.2-0.3 s of simulated time: here 0.02 s settling + 0.1 s.
    let time = Table::read(&dir.join("fig10_driver_y_displacement.csv")).column("simulated_time_s");
    assert_eq!(time.len(), 2000, "0.1 s at 20 kHz");
    assert!((time[0] - 0.02).abs() < 1e-12);
}

#[test]
fn summary_has_one_row_per_depth_and_stiffness_falls() {
    let dir = shared_run();
    let table = Table::read(&dir.join("reproduction.csv"));
    for column in [
        "depth_mm",
        "paper_depth",
        "mesh_mean_stiffness_n_per_m",
        "mesh_mean_reduction_pct",
        "cracked_pair_mean_reduction_pct",
        "rms_disp_y_m",
        "kurtosis_disp_y",
        "rms_accel_y_mps2",
        "kurtosis_accel_y",
        "disp_h1_m",
        "disp_h2_m",
        "disp_h3_m",
        "accel_h1_mps2",
        "disp_sb_h1_minus1_m",
        "disp_sb_h1_plus1_m",
    ] {
        assert!(table.header.iter().any(|c| c == column), "missing {column}");
    }
    assert_eq!(table.column("depth_mm"), vec![0.0, 0.6, 1.2]);
    assert_eq!(table.column("paper_depth"), vec![1.0, 0.0, 1.0]);
    let reduction = table.column("cracked_pair_mean_reduction_pct");
    assert_eq!(reduction[0], 0.0);
    assert!(
        reduction[1] > 0.0 && reduction[2] > reduction[1],
        "{reduction:?}"
    );
    // Over a revolution of the cracked gear (z2 = 25, seed Table 2) each of the 25 pairs sweeps
    // the path of contact once and only one carries the crack, so the loss of the revolution
    // mean is 1/25 of the loss of the pair mean over its contact (docs/design/physics.md 2: k_m is the sum
    // of the pair stiffnesses; the eps of both means cancels).
    let mesh = table.column("mesh_mean_reduction_pct");
    let ratio = mesh[2] / reduction[2];
    assert!((ratio - 1.0 / 25.0).abs() < 1e-6, "{ratio}");
}

/// The sidebands n f_mesh +- k f_2 (1000 n +- 40 k Hz for the seed pair, seed Sec. 3.2 and
/// docs/design/physics.md 5) are absent from the healthy spectrum and present in the cracked one.
#[test]
fn sidebands_at_mesh_frequency_plus_minus_forty_hertz_appear_with_the_crack() {
    let dir = shared_run();
    let table = Table::read(&dir.join("fig11_12_spectra.csv"));
    let freq = table.column("frequency_hz");
    let healthy = table.column("disp_amplitude_q0mm_m");
    let cracked = table.column("disp_amplitude_q1.2mm_m");
    let bin = |f: f64| {
        freq.iter()
            .position(|&x| (x - f).abs() < 1e-6)
            .expect("bin")
    };
    let mesh = healthy[bin(1000.0)];
    for f in [960.0, 1040.0, 1960.0, 2040.0] {
        assert!(
            healthy[bin(f)] < 1e-6 * mesh,
            "healthy {f} Hz: {}",
            healthy[bin(f)]
        );
        assert!(
            cracked[bin(f)] > 1e-4 * mesh,
            "cracked {f} Hz: {}",
            cracked[bin(f)]
        );
    }
    // The claim in the JSON is the same statement, computed.
    let doc = claims(dir);
    assert_eq!(claim(&doc, "sidebands_appear_and_grow")["holds"], true);
}

/// Least-squares line through (x, y) by the closed form (independent of the program's SVD).
fn line_r_squared(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let slope = sxy / sxx;
    let ss_res: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| (b - (my + slope * (a - mx))).powi(2))
        .sum();
    let ss_tot: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    1.0 - ss_res / ss_tot
}

#[test]
fn claims_are_computed_from_the_written_numbers() {
    let dir = shared_run();
    let table = Table::read(&dir.join("reproduction.csv"));
    let doc = claims(dir);
    let depth = table.column("depth_mm");

    // RMS linearity: our own line fit of the CSV's RMS gives the JSON's R^2 and verdict.
    let rms = claim(&doc, "rms_linear_in_depth");
    let r2_disp = line_r_squared(&depth, &table.column("rms_disp_y_m"));
    let r2_accel = line_r_squared(&depth, &table.column("rms_accel_y_mps2"));
    let json_r2 = rms["evidence"]["displacement_line"]["r_squared"]
        .as_f64()
        .expect("r2");
    assert!((json_r2 - r2_disp).abs() < 1e-9, "{json_r2} vs {r2_disp}");
    assert_eq!(rms["holds"], r2_disp >= 0.99 && r2_accel >= 0.99);

    // Harmonics: the changes in the JSON are those between the CSV's rows 0 and 1.2 mm.
    let harmonics = claim(&doc, "first_mesh_harmonics_barely_change");
    let changes = harmonics["evidence"]["displacement_change_pct"]
        .as_array()
        .expect("changes");
    for (n, change) in changes.iter().enumerate() {
        let column = table.column(&format!("disp_h{}_m", n + 1));
        let expected = 100.0 * (column[2] - column[0]) / column[0];
        assert!((change.as_f64().expect("number") - expected).abs() < 1e-9);
    }

    // Impulses: one revolution of the 25-tooth cracked gear at 2400 rpm, 60/2400 = 0.025 s
    // (seed Sec. 3.2, with the gear corrected as in docs/design/physics.md 6).
    let impulses = claim(&doc, "impulses_once_per_cracked_gear_revolution");
    let period = impulses["evidence"]["dominant_period_s"]
        .as_f64()
        .expect("period");
    assert!((period - 0.025).abs() < 0.5 / 20_000.0, "{period}");
    assert_eq!(impulses["holds"], true);

    // Stiffness: healthy reduction 0, and the verdict follows the CSV's monotonicity.
    let falls = claim(&doc, "stiffness_falls_with_depth");
    let mesh = table.column("mesh_mean_stiffness_n_per_m");
    assert_eq!(falls["holds"], mesh.windows(2).all(|w| w[1] < w[0]));
    assert_eq!(
        doc["claims_checked"],
        doc["claims"].as_array().expect("claims").len()
    );
}

/// The housing study (issue 9 item 7): its claims follow from `housing_indicators.csv`, its
/// spectra cover 0-5 kHz and the housing sensor reads far less than the gear body.
#[test]
fn housing_claims_are_computed_from_the_written_numbers() {
    let dir = shared_run();
    let table = Table::read(&dir.join("housing_indicators.csv"));
    let doc = claims(dir);
    assert_eq!(table.column("depth_mm"), vec![0.0, 0.6, 1.2]);
    assert_eq!(table.column("windows"), vec![1.0, 1.0, 1.0]);
    let paper = table.column("paper_depth");
    let at_paper = |name: &str| -> Vec<f64> {
        table
            .column(name)
            .into_iter()
            .zip(&paper)
            .filter(|(_, p)| **p == 1.0)
            .map(|(v, _)| v)
            .collect()
    };
    let increasing = |v: &[f64]| v.windows(2).all(|w| w[1] > w[0]);
    let sidebands = at_paper("sideband_sum_mps2");
    assert_eq!(
        claim(&doc, "housing_sidebands_grow_with_depth")["holds"],
        increasing(&sidebands) && sidebands[1] > 2.0 * sidebands[0]
    );
    assert_eq!(
        claim(&doc, "housing_sidebands_grow_with_depth")["holds"],
        true
    );
    let rms_kurtosis =
        increasing(&at_paper("rms_mean_mps2")) && increasing(&at_paper("kurtosis_mean"));
    assert_eq!(
        claim(&doc, "housing_rms_kurtosis_grow_with_depth")["holds"],
        rms_kurtosis
    );
    let fm4_na4 = increasing(&at_paper("fm4_mean")) && increasing(&at_paper("na4_mean"));
    assert_eq!(
        claim(&doc, "housing_fm4_na4_grow_with_depth")["holds"],
        fm4_na4
    );
    // One impulse per revolution at 1.2 mm: every revolution's residual peak in the window.
    let share = table.column("revolutions_peak_in_window_share");
    assert_eq!(share[2], 1.0);
    assert_eq!(
        claim(&doc, "housing_impulse_once_per_revolution")["holds"],
        true
    );
    // The window's min <= mean <= max.
    for name in ["fm4", "na4"] {
        let (lo, mean, hi) = (
            table.column(&format!("{name}_min")),
            table.column(&format!("{name}_mean")),
            table.column(&format!("{name}_max")),
        );
        for i in 0..mean.len() {
            assert!(lo[i] <= mean[i] && mean[i] <= hi[i], "{name} row {i}");
        }
    }
    let record = table.column("record_rms_mps2");
    let body = table.column("gear_body_rms_mps2");
    assert!(record.iter().zip(&body).all(|(h, g)| *h < 0.2 * g));
    let spectra = Table::read(&dir.join("housing_spectra.csv"));
    let freq = spectra.column("frequency_hz");
    assert_eq!(freq[0], 0.0);
    assert!((freq[freq.len() - 1] - 5000.0).abs() < 1e-9);
    assert_eq!(doc["housing"]["healthy_run"]["windows"], 1);
}

#[test]
fn same_flags_give_identical_tables_whatever_the_thread_count() {
    let tmp = tempfile::tempdir().expect("tmp");
    let one = run_ok(&tmp.path().join("one"), &["--threads", "1"]);
    let two = shared_run();
    for file in [
        "reproduction.csv",
        "reproduction.json",
        "fig07_mesh_stiffness.csv",
        "fig10_driver_y_displacement.csv",
        "fig11_12_spectra.csv",
        "housing_indicators.csv",
        "housing_spectra.csv",
    ] {
        let a = std::fs::read(one.join(file)).expect("first");
        let b = std::fs::read(two.join(file)).expect("second");
        assert!(a == b, "{file} differs between --threads 1 and 2");
    }
}

#[test]
fn bad_flags_exit_2_name_the_flag_and_write_nothing() {
    let tmp = tempfile::tempdir().expect("tmp");
    for (extra, flag) in [
        (&["--duration-s", "0.11"][..], "--duration-s"),
        (&["--depths-mm", "0,3.5"][..], "--depths-mm"),
        (&["--depths-mm", "-1"][..], "--depths-mm"),
        (&["--spectrum-depth-mm", "0"][..], "--spectrum-depth-mm"),
        (&["--trend-step-mm", "0"][..], "--trend-step-mm"),
        (&["--settling-s", "-1"][..], "settling"),
        (&["--healthy-run-s", "-1"][..], "--healthy-run-s"),
    ] {
        let dir = tmp.path().join("never");
        let out = reproduce(&dir, extra);
        assert_eq!(out.status.code(), Some(2), "{extra:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(flag), "{extra:?}: {stderr}");
        assert!(!dir.exists(), "{extra:?} created the output directory");
    }
}
