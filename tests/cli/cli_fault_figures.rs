//! `gearbox_sim fault-figures` at the process boundary: the files it promises, numbers that say
//! what the docs say of each fault (a crack's response is an impulse, the eccentricity's is a
//! small smooth modulation seen only without the sensor noise), and usage errors (exit code 2,
//! the flag named, no files). A short record (0.15 s, one revolution of both gears) keeps it
//! fast in a debug build.

use std::process::{Command, Output};

fn fault_figures(out: &std::path::Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearbox_sim"))
        .arg("fault-figures")
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .expect("run gearbox_sim")
}

#[test]
fn writes_a_figure_per_fault_and_their_signatures() {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path().join("faults");
    let out = fault_figures(&dir, &["--duration-s", "0.15"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let listed = String::from_utf8(out.stdout).unwrap();
    for kind in [
        "crack",
        "spall",
        "pitting",
        "chip",
        "missing_tooth",
        "eccentricity",
    ] {
        for file in [
            format!("fault_{kind}.png"),
            format!("fault_{kind}.svg"),
            format!("fault_{kind}_stiffness.csv"),
            format!("fault_{kind}_spectrum.csv"),
            format!("fault_{kind}_model_spectrum.csv"),
        ] {
            assert!(dir.join(&file).is_file(), "{file} missing");
            assert!(listed.contains(&file), "{file} not listed");
        }
    }
    let png = std::fs::read(dir.join("fault_eccentricity.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fault_signatures.json")).unwrap())
            .unwrap();
    let case = |name: &str| {
        doc["cases"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == name)
            .unwrap()
            .clone()
    };
    let number = |c: &serde_json::Value, key: &str| c[key].as_f64().unwrap();
    let (crack, eccentric) = (case("crack"), case("eccentricity"));
    // The eccentricity leaves the stiffness alone and gives driven-shaft sidebands far above
    // the healthy (numerical) floor without noise, far below the crack's.
    assert_eq!(number(&eccentric, "max_stiffness_loss"), 0.0);
    assert!(
        number(&eccentric, "model_driven_sidebands_mps2")
            > 1e3 * number(&eccentric, "healthy_model_driven_sidebands_mps2")
    );
    assert!(
        number(&eccentric, "model_driven_sidebands_mps2")
            < 0.01 * number(&crack, "model_driven_sidebands_mps2")
    );
    assert!(number(&crack, "added_kurtosis") > 2.0 * number(&eccentric, "added_kurtosis"));
    assert!(number(&case("missing_tooth"), "max_stiffness_loss") == 1.0);
}

#[test]
fn bad_flags_exit_2_name_the_flag_and_write_nothing() {
    let tmp = tempfile::tempdir().expect("tmp");
    for (extra, flag) in [
        (&["--duration-s", "0"][..], "--duration-s"),
        (&["--band-hz", "-5"][..], "--band-hz"),
        (
            &["--set", "eccentricity.driven_m=1"][..],
            "eccentricity.driven_m",
        ),
    ] {
        let dir = tmp.path().join("never");
        let out = fault_figures(&dir, extra);
        assert_eq!(out.status.code(), Some(2), "{extra:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(flag), "{extra:?}: {stderr}");
        assert!(!dir.exists(), "{extra:?} created the output directory");
    }
}
