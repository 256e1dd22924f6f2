//! `compound-sitl validate` end to end on the current plant: the report's structure, its
//! agreement with the built-in published data, and an exit code that follows the table.

use crate::support;
use support::{bin, scratch};

#[test]
fn validate_reports_every_published_quantity_and_exits_by_the_table() {
    let dir = scratch("validate");
    let out = bin()
        .args(["validate", "--json", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let report: serde_json::Value = serde_json::from_str(&stdout)
        .unwrap_or_else(|e| panic!("report is not JSON ({e}): {stdout}\n{stderr}"));

    // One row per [[quantity]] of the built-in file, each with its source and judgement.
    let data: toml::Value =
        toml::from_str(include_str!("../../sim/validation/published.toml")).unwrap();
    let quantities = data["quantity"].as_array().unwrap();
    let rows = report["rows"].as_array().unwrap();
    assert_eq!(rows.len(), quantities.len(), "{stdout}");
    let sources: Vec<&str> = report["sources"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["id"].as_str().unwrap())
        .collect();
    let mut passed = 0;
    for (r, q) in rows.iter().zip(quantities) {
        assert_eq!(r["name"], q["name"].as_str().unwrap(), "{r}");
        assert_eq!(r["aircraft"], q["aircraft"].as_str().unwrap(), "{r}");
        assert!(sources.contains(&r["source"].as_str().unwrap()), "{r}");
        let pass = r["pass"].as_bool().unwrap();
        // pass is exactly error <= tolerance, with a value computed.
        let error = r["error"].as_f64();
        let tol = r["tolerance"].as_f64().unwrap();
        assert_eq!(pass, error.is_some_and(|e| e <= tol), "{r}");
        // The published column is the file's value (trims shown in deg, as filed here).
        let published = r["published"].as_f64().unwrap();
        let filed = q["value"].as_float().unwrap();
        if q["unit"].as_str() == Some("1/s") || q["unit"].as_str() == Some("deg") {
            assert!(
                (published - filed).abs() <= 1e-9 * filed.abs().max(1.0),
                "{r}"
            );
        }
        passed += pass as usize;
    }
    assert_eq!(report["passed"].as_u64().unwrap() as usize, passed);
    assert_eq!(
        report["failed"].as_u64().unwrap() as usize,
        rows.len() - passed
    );

    // Every condition trimmed on the current plant, with its eigenvalues.
    for c in report["conditions"].as_array().unwrap() {
        assert!(c["error"].is_null(), "{c}");
        assert!(c["pitch_deg"].as_f64().unwrap().abs() < 20.0, "{c}");
        assert!(c["eigenvalues"].as_array().unwrap().len() >= 5, "{c}");
    }

    // Exit status: 0 exactly when every quantity is within tolerance.
    assert_eq!(
        out.status.success(),
        passed == rows.len(),
        "exit {:?} with {passed} of {} passing\n{stderr}",
        out.status.code(),
        rows.len()
    );
    if !out.status.success() {
        assert_eq!(out.status.code(), Some(1));
        assert!(stderr.contains("beyond their tolerance"), "{stderr}");
    }

    // The files: CSV with a line per quantity, the JSON report, a figure per group.
    let csv = std::fs::read_to_string(dir.join("validation.csv")).unwrap();
    assert_eq!(csv.lines().count(), rows.len() + 1);
    assert!(csv.starts_with("entry,aircraft,airspeed_kt,kind,quantity,unit,ours"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("validation.json")).unwrap())
            .unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), rows.len());
    let kinds: Vec<&str> = rows.iter().map(|r| r["kind"].as_str().unwrap()).collect();
    for (kind, stem) in [
        ("derivative", "derivatives"),
        ("eigenvalue", "eigenvalues"),
        ("trim", "trim"),
    ] {
        if kinds.contains(&kind) {
            for ext in ["png", "svg"] {
                let f = dir.join(format!("validate_lynx_{stem}.{ext}"));
                assert!(f.is_file(), "{} missing", f.display());
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn validate_refuses_a_bad_data_file_naming_the_field() {
    let dir = scratch("validate-bad");
    let file = dir.join("bad.toml");
    std::fs::write(
        &file,
        "[[source]]\nid = \"T\"\ncitation = \"test\"\n[[quantity]]\naircraft = \"lynx\"\n\
         airspeed_kt = 0.0\nkind = \"derivative\"\nname = \"Lv\"\nvalue = 0.1\nunit = \"1/s\"\n\
         source = \"T\"\nlocation = \"here\"\nreading = \"tabulated\"\ntolerance = 0.25\n",
    )
    .unwrap();
    let out = bin()
        .args(["validate", "--data"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("quantity[1].unit"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
