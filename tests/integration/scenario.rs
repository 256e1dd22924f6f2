//! Scenario flights through the real binary: the paper's envelope profile on both plants, a
//! failing criterion exits non-zero, and a seeded turbulent flight is reproducible byte for
//! byte.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use crate::support;
use support::{bin, scratch};

/// Runs `cmd` and asserts that it succeeded (printing its output, labelled `what`, if not).
fn run_ok(cmd: &mut Command, what: &str) -> Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{what}: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// One LPV model file for the tests that fly the LPV plant: building the default model in every
/// process would be most of this file's time. The envelope test flies without a file and with
/// an empty cache directory of its own, so the default model is built there as a user without
/// one would have it built (and the user's cache is not touched).
fn lpv_model() -> &'static str {
    static FILE: OnceLock<String> = OnceLock::new();
    FILE.get_or_init(|| {
        let file = scratch("lpv-model").join("x3.lpv.json");
        run_ok(bin().args(["lpv", "build", "-o"]).arg(&file), "lpv build");
        file.to_str().unwrap().to_owned()
    })
}

fn summary(dir: &Path, stem: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join(format!("{stem}.summary.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Where the LPV plant is known to leave the envelope's limits, with the reason: the criterion's
/// name and the figure it must stay beyond (or the run is better than this test knows, and the
/// test must be tightened back to a plain pass).
///
/// In the deceleration through 28–24 m/s the left propeller (reverse thrust, about −2.1 kN at
/// 26 m/s) sits at x = V/vh ≈ −1.9, between ideal autorotation and the windmill-brake state,
/// where the empirical inflow curve is steep: its pitch effectiveness there is 129 N/deg
/// against 861 N/deg of the right propeller, so the point model's yaw moment per mean pitch Pa
/// is −7.9 1/s² per rad at 26–28 m/s (−0.3 at 18 m/s, −2.1 at 34 m/s). Over the deceleration's
/// 10° of Pa the nonlinear thrusts change alike (−4.8 kN left, −4.9 kN right), so the
/// nonlinear plant needs about 2° more Pd; the LPV plant, linear in its inputs, asks for 9°
/// more and the left propeller's mixed pitch reaches −19.2° against the paper's −15° stop.
/// That is the LPV model's validity at large input amplitude, not the SCAS: the nonlinear plant
/// flies the same gains to −12.5°.
const LPV_KNOWN_LIMIT: (&str, f64) = ("propeller_pitch_min_deg", -25.0);

/// The envelope: take-off, 68 m/s, back and land within 1 m of the start, on both plants; the
/// LPV run's RMS differences from the nonlinear one are printed by the command. The nonlinear
/// plant passes every criterion; the LPV plant every one but [`LPV_KNOWN_LIMIT`]'s, whose figure
/// is held to the bound given there (so the command exits 1, as a failed criterion must).
#[test]
fn the_envelope_flies_on_both_plants_within_the_known_lpv_limit() {
    let dir = scratch("envelope");
    let out = bin()
        .env("XDG_CACHE_HOME", dir.join("cache"))
        .args(["scenario", "envelope", "--compare-plants", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    // The LPV model was built and left in the cache for the next start.
    let cached: Vec<_> = std::fs::read_dir(dir.join("cache").join("compound-sitl"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        cached.len() == 1 && cached[0].starts_with("lpv-x3-") && cached[0].ends_with(".json"),
        "{cached:?}"
    );
    for plant in ["nonlinear", "lpv"] {
        let s = summary(&dir, &format!("envelope_{plant}"));
        for check in s["checks"].as_array().unwrap() {
            let (name, value) = (check["name"].as_str().unwrap(), &check["value"]);
            if plant == "lpv" && name == LPV_KNOWN_LIMIT.0 {
                let v = value.as_f64().unwrap();
                assert!(
                    check["passed"] == false && v >= LPV_KNOWN_LIMIT.1,
                    "lpv {name} = {v}: beyond the known limit, or passing (tighten this test)"
                );
            } else {
                assert_eq!(check["passed"], true, "{plant}: {check}");
            }
        }
        let f = &s["figures"];
        assert!(
            f["peak_ground_speed_m_s"].as_f64().unwrap() >= 67.0,
            "{plant}: {f}"
        );
        assert!(
            f["landing_distance_m"].as_f64().unwrap() <= 1.0,
            "{plant}: {f}"
        );
        assert!(f["ended_landed"].as_bool().unwrap(), "{plant}: {f}");
        for ext in ["csv", "summary.json"] {
            assert!(dir.join(format!("envelope_{plant}.{ext}")).exists());
        }
        for fig in ["longitudinal", "lateral", "propellers"] {
            assert!(dir.join(format!("envelope_{plant}_{fig}.png")).exists());
        }
    }
    assert_eq!(out.status.code(), Some(1), "a failed criterion exits 1");
    assert!(stdout.contains("LPV against nonlinear"), "{stdout}");
}

/// The issue's criteria of the failure scenarios (issue 18): the rotor speed never below 85 %
/// of its reference in autorotation, the touch-down at most 2.5 m/s vertical and 8 m/s over
/// the ground, |roll| and |pitch| at most 25°.
const ISSUE_CRITERIA: [(&str, f64); 5] = [
    ("rotor_speed_min_fraction", 0.85),
    ("touchdown_speed_max_m_s", 2.5),
    ("touchdown_horizontal_speed_max_m_s", 8.0),
    ("roll_max_deg", 25.0),
    ("pitch_max_deg", 25.0),
];

/// Where the physics does not allow one of the issue's criteria, the scenario file holds the
/// limit the aircraft meets, with its reason in the file's header (as the issue asks):
/// (scenario, criterion, the file's limit). Figures at seed 0 in light turbulence.
///
/// - `engine_failure_60`: below about 25 m/s the deceleration a pitch attitude within 25°
///   gives no longer pays the rotor's power, and the deficit, paid from the rotor's 0.62 MJ
///   above 85 % of its speed and a sink of at most 2.5 m/s, is spent at about 13–14 m/s; the
///   flare touches down at 20.0 m/s over the ground (2.1 m/s vertical, rotor speed never below
///   0.94 of its reference, |pitch| at most 20.9°; 21.7 m/s in still air).
/// - `engine_failure_hover`: a 10 m hover is in the height-velocity diagram's avoid region;
///   the touch-down is 7.4 m/s vertical with the rotor down to 0.77 of its reference.
/// - `jam_pa_40`: both propellers stuck at their 40 m/s pitch (15.5°) push with about half the
///   weight at low speed; the rotor balances it tilted back, so the hover before the
///   touch-down needs 28–29° nose-up and the deceleration peaks at 39.2°.
/// - `jam_pd_40`: with Pd stuck at 1.1° (the hover needs 8.7°) yaw is the rudder's alone,
///   which needs airflow: the landing runs on at the speed where the rudder's reserve is
///   spent, and touches down at 22.2 m/s over the ground (0.7 m/s vertical).
/// - `jam_theta0_40`: with the collective stuck at 12.5° (the trim at 45 m/s; the hover needs
///   17.4°) there is no vertical landing: the run-on at the slowest speed whose held range
///   holds it touches down at 21.6 m/s over the ground (1.1 m/s vertical).
/// - `jam_b1_40`: with the cyclic stuck at 1.27° (the hover needs −0.9 to −1.2°; the held
///   range in hover is 0.02° wide) there is no vertical landing either; the schedule
///   re-allocated without B1 flies from 28 m/s up (below, the pitching moment is barely
///   controllable without it), and the run-on there touches down at 28.1 m/s over the ground.
/// - `jam_a1_40`: without the lateral cyclic roll is held through sideslip, and the schedule
///   re-allocated without A1 flies from 30 m/s up: the run-on touches down at 30.2 m/s over the
///   ground (0.9 m/s vertical, |roll| at most 8.0°).
const RELAXED_CRITERIA: [(&str, &str, f64); 8] = [
    (
        "engine_failure_60",
        "touchdown_horizontal_speed_max_m_s",
        23.0,
    ),
    ("engine_failure_hover", "touchdown_speed_max_m_s", 8.0),
    ("engine_failure_hover", "rotor_speed_min_fraction", 0.75),
    ("jam_pa_40", "pitch_max_deg", 40.0),
    ("jam_pd_40", "touchdown_horizontal_speed_max_m_s", 25.0),
    ("jam_theta0_40", "touchdown_horizontal_speed_max_m_s", 25.0),
    ("jam_b1_40", "touchdown_horizontal_speed_max_m_s", 30.0),
    ("jam_a1_40", "touchdown_horizontal_speed_max_m_s", 35.0),
];

/// The built-in failure scenarios through the binary: each failure is reported (the summary
/// lists it with its time, the CSV counts it from then on), every criterion is met, and each
/// file judges by the issue's criteria but where [`RELAXED_CRITERIA`] lists its own limit.
#[test]
fn the_failure_scenarios_respond_and_meet_their_criteria() {
    let dir = scratch("failures");
    for (name, failure) in [
        ("engine_failure_60", "total power loss"),
        ("engine_failure_hover", "total power loss"),
        ("one_engine_out_68", "one engine out"),
        ("jam_a1_40", "a1 not following"),
        ("jam_b1_40", "b1 not following"),
        ("jam_delta_r_40", "delta_r not following"),
        ("jam_pa_40", "pa not following"),
        ("jam_pd_40", "pd not following"),
        ("jam_theta0_40", "theta0 not following"),
        ("prop_left_hover", "propeller left lost"),
        ("prop_right_hover", "propeller right lost"),
        ("prop_left_60", "propeller left lost"),
        ("prop_right_60", "propeller right lost"),
    ] {
        let out = bin()
            .args(["scenario", name, "--plant", "nonlinear", "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        let s = summary(&dir, &format!("{name}_nonlinear"));
        let failures = s["failures"].as_array().unwrap();
        assert!(
            failures.len() == 1 && failures[0]["what"].as_str().unwrap().contains(failure),
            "{name}: {failures:?}"
        );
        let checks = s["checks"].as_array().unwrap();
        for check in checks {
            let check_name = check["name"].as_str().unwrap();
            assert_eq!(check["passed"], true, "{name}: {check}\n{stdout}");
            let relaxed = RELAXED_CRITERIA
                .iter()
                .find(|l| l.0 == name && l.1 == check_name)
                .map(|l| l.2);
            let issue = ISSUE_CRITERIA
                .iter()
                .find(|c| c.0 == check_name)
                .map(|c| c.1);
            if let Some(limit) = relaxed.or(issue) {
                assert_eq!(check["limit"].as_f64(), Some(limit), "{name}: {check}");
            }
        }
        // Every criterion of the issue but the autorotation's rotor speed is judged, and every
        // relaxation listed is one the file makes.
        let judged_everywhere = ISSUE_CRITERIA
            .iter()
            .filter(|c| c.0 != "rotor_speed_min_fraction");
        for (criterion, _) in judged_everywhere {
            assert!(
                checks.iter().any(|c| c["name"] == *criterion),
                "{name}: no {criterion}"
            );
        }
        for (_, criterion, _) in RELAXED_CRITERIA.iter().filter(|l| l.0 == name) {
            assert!(
                checks.iter().any(|c| c["name"] == *criterion),
                "{name}: no {criterion}"
            );
        }
        assert!(s["figures"]["ended_landed"].as_bool().unwrap(), "{name}");
        assert_eq!(out.status.code(), Some(0), "{name}");
        // The CSV counts the failure from its time on.
        let csv = std::fs::read_to_string(dir.join(format!("{name}_nonlinear.csv"))).unwrap();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = header
            .iter()
            .position(|h| *h == "failures_detected")
            .unwrap();
        let counts: Vec<f64> = lines
            .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
            .collect();
        let at = failures[0]["time_s"].as_f64().unwrap();
        assert_eq!(counts[0], 0.0, "{name}: counted before the failure");
        assert_eq!(*counts.last().unwrap(), 1.0, "{name}");
        assert!(at > 0.0, "{name}: {at}");
    }
}

/// The failure scenarios that meet every criterion in light turbulence do so over a campaign
/// of turbulence seeds, and the seeds fly different turbulence (no two runs alike).
#[test]
fn failure_scenarios_pass_over_turbulence_seeds() {
    let out = run_ok(
        bin().args([
            "batch",
            "one_engine_out_68",
            "jam_delta_r_40",
            "prop_right_hover",
            "prop_right_60",
            "--seeds",
            "3",
            "--jobs",
            "2",
        ]),
        "batch",
    );
    let runs: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(runs.len(), 12);
    for r in &runs {
        assert_eq!(r["passed"], true, "{r}");
    }
    let touchdowns: Vec<String> = runs
        .iter()
        .map(|r| r["figures"]["touchdown_speed_m_s"].to_string())
        .collect();
    let mut distinct = touchdowns.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), runs.len(), "{touchdowns:?}");
}

/// A failure naming a part the aircraft does not have is refused before anything flies.
#[test]
fn a_failure_of_a_missing_part_is_refused() {
    let dir = scratch("bad-failure");
    let file = dir.join("bad.toml");
    std::fs::write(
        &file,
        "name = \"bad\"\nduration_s = 10\n[[step]]\ngoal = \"takeoff\"\nheight_m = 5\nfail = \"propeller:middle\"\n",
    )
    .unwrap();
    let out = bin().arg("scenario").arg(&file).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("propeller:middle") && stderr.contains("left, right"),
        "{stderr}"
    );
}

const GUSTY_HOP: &str = r#"
name = "gusty_hop"
duration_s = 90
[wind]
speed_m_s = 5
from_deg = 270
turbulence = "moderate"
[[step]]
goal = "takeoff"
height_m = 10
dwell_s = 5
[[step]]
goal = "land"
[criteria]
must_land = true
landing_distance_max_m = 3.0
"#;

#[test]
fn a_seeded_turbulent_flight_is_byte_identical_and_the_seed_matters() {
    let dir = scratch("seeded");
    let file = dir.join("hop.toml");
    std::fs::write(&file, GUSTY_HOP).unwrap();
    let fly = |seed: &str, sub: &str| {
        let out_dir = dir.join(sub);
        run_ok(
            bin()
                .args(["scenario"])
                .arg(&file)
                .args([
                    "--plant",
                    "lpv",
                    "--lpv",
                    lpv_model(),
                    "--seed",
                    seed,
                    "--out",
                ])
                .arg(&out_dir),
            "seeded flight",
        );
        std::fs::read(out_dir.join("gusty_hop_lpv.csv")).unwrap()
    };
    let a = fly("7", "a");
    let b = fly("7", "b");
    let c = fly("8", "c");
    assert_eq!(a, b, "same seed, same bytes");
    assert_ne!(a, c, "another seed, another flight");
}

#[test]
fn an_unmet_criterion_fails_the_command() {
    let dir = scratch("failing");
    let file = dir.join("fast.toml");
    // A short hop cannot reach 30 m/s.
    let text = GUSTY_HOP.replace("[criteria]", "[criteria]\npeak_speed_min_m_s = 30.0");
    std::fs::write(&file, text).unwrap();
    let out = bin()
        .args(["scenario"])
        .arg(&file)
        .args(["--plant", "lpv", "--lpv", lpv_model(), "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let s = summary(&dir, "gusty_hop_lpv");
    assert_eq!(s["passed"], false);
    let checks = s["checks"].as_array().unwrap();
    let speed = checks
        .iter()
        .find(|c| c["name"] == "peak_speed_min_m_s")
        .unwrap();
    assert_eq!(speed["passed"], false);
}

#[test]
fn a_bad_scenario_file_is_refused_naming_the_key() {
    let dir = scratch("bad");
    let file = dir.join("bad.toml");
    std::fs::write(&file, GUSTY_HOP.replace("height_m = 10", "height_m = -4")).unwrap();
    let out = bin().args(["scenario"]).arg(&file).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("step[1].height_m"), "{err}");
}

/// The JSON lines of a batch without their wall times (the only field that varies).
fn batch_lines(args: &[&str], file: &Path) -> Vec<serde_json::Value> {
    let out = run_ok(bin().arg("batch").arg(file).args(args), "batch");
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_time_s");
            v
        })
        .collect()
}

#[test]
fn batch_shards_together_are_the_whole_campaign() {
    let dir = scratch("batch");
    let file = dir.join("hop.toml");
    std::fs::write(&file, GUSTY_HOP).unwrap();
    let common = [
        "--plant",
        "lpv",
        "--lpv",
        lpv_model(),
        "--seeds",
        "3",
        "--jobs",
        "2",
    ];
    let all = batch_lines(&common, &file);
    assert_eq!(all.len(), 3);
    let seeds: Vec<u64> = all.iter().map(|v| v["seed"].as_u64().unwrap()).collect();
    assert_eq!(seeds, vec![0, 1, 2]);
    assert!(all.iter().all(|v| v["passed"] == true), "{all:?}");
    // Each shard as a CI matrix or array job runs it: its own output file.
    let files: Vec<PathBuf> = ["0/2", "1/2"]
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let f = dir.join(format!("shard-{i}.jsonl"));
            let mut a = common.to_vec();
            a.extend(["--shard", s]);
            run_ok(bin().arg("batch").arg(&file).args(a).arg("-o").arg(&f), s);
            f
        })
        .collect();
    // `batch merge` (given the shards in any order) gives the whole campaign's lines.
    let merged = run_ok(
        bin().args(["batch", "merge"]).arg(&files[1]).arg(&files[0]),
        "batch merge",
    );
    let merged: Vec<serde_json::Value> = String::from_utf8_lossy(&merged.stdout)
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_time_s");
            v
        })
        .collect();
    assert_eq!(merged, all);
    // One shard alone is refused: its runs have gaps.
    let out = bin()
        .args(["batch", "merge"])
        .arg(&files[0])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing"));
}

#[test]
fn a_trimmed_start_in_the_air_flies_on_and_stops_at_its_target() {
    let dir = scratch("trimmed");
    let file = dir.join("cruise.toml");
    std::fs::write(
        &file,
        r#"
name = "cruise_stop"
duration_s = 200
[start]
airspeed_m_s = 40
height_m = 100
heading_deg = 90
[[step]]
goal = "goto"
north_m = 0
east_m = 2500
height_m = 100
speed_m_s = 40
dwell_s = 5
timeout_s = 150
[criteria]
speed_error_max_m_s = 2.0
pitch_band_deg = 3.0
roll_max_deg = 5.0
heading_error_max_deg = 5.0
"#,
    )
    .unwrap();
    for plant in ["nonlinear", "lpv"] {
        let mut cmd = bin();
        cmd.args(["scenario"]).arg(&file).args(["--plant", plant]);
        if plant == "lpv" {
            cmd.args(["--lpv", lpv_model()]);
        }
        run_ok(cmd.args(["--out"]).arg(&dir), plant);
        let s = summary(&dir, &format!("cruise_stop_{plant}"));
        let f = &s["figures"];
        assert!(
            f["peak_ground_speed_m_s"].as_f64().unwrap() > 39.0,
            "{plant}: {f}"
        );
        assert!(!f["ended_landed"].as_bool().unwrap());
    }
}
