//! `demo`, `fuse` and `stats` through the real binary on a simulated
//! session: the summary has a row per pitch with physically plausible
//! loads, `fuse` is idempotent, `stats --json` parses.

mod common;

use common::*;
use inkine_store::Store;

fn counts(db: &std::path::Path) -> Vec<(String, u64)> {
    Store::open(db).unwrap().table_counts().unwrap()
}

fn count(db: &std::path::Path, table: &str) -> u64 {
    counts(db)
        .into_iter()
        .find(|(t, _)| t == table)
        .map_or(0, |(_, n)| n)
}

#[test]
fn demo_fuses_plausible_pitches_and_fuse_is_idempotent() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("demo");
    let pitches = 2;
    let out = inkine()
        .current_dir(dir.path())
        .args(["demo", "--out", "demo", "--pitches", &pitches.to_string()])
        .output()
        .expect("runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "demo failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    // the summary table: a header, then one row per pitch
    let table: Vec<&str> = stdout
        .lines()
        .skip_while(|l| !l.starts_with("session  pitch"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .collect();
    assert_eq!(table.len(), pitches, "{stdout}");
    let db = out_dir.join("inkine.db");
    assert!(db.exists());
    for p in 0..pitches {
        let csv = std::fs::read_to_string(out_dir.join(format!("pitch-{p}-joints.csv"))).unwrap();
        assert!(
            csv.lines().count() > 1000,
            "pitch {p}: {} lines",
            csv.lines().count()
        );
    }

    // the numbers, as stored
    let stats = json(&db, &["stats", "--json"]);
    let gestures = stats[0]["gestures"].as_array().unwrap();
    assert_eq!(gestures.len(), pitches);
    for g in gestures {
        let s = &g["stats"];
        let er_deg = s["max_external_rotation_rad"]["value"]
            .as_f64()
            .unwrap()
            .to_degrees();
        let ir_n_m = s["peak_shoulder_ir_n_m"]["value"].as_f64().unwrap();
        let varus_n_m = s["peak_elbow_varus_n_m"]["value"].as_f64().unwrap();
        let distraction_n = s["peak_distraction_n"]["value"].as_f64().unwrap();
        let ir_velocity_deg_s = s["peak_ir_velocity_rad_s"]["value"]
            .as_f64()
            .unwrap()
            .to_degrees();
        eprintln!(
            "ER {er_deg:.1}°, IR {ir_n_m:.1} N·m, varus {varus_n_m:.1} N·m, distraction {distraction_n:.0} N"
        );
        assert!((120.0..200.0).contains(&er_deg), "max ER {er_deg}°");
        assert!((30.0..400.0).contains(&ir_n_m), "shoulder IR {ir_n_m} N·m");
        assert!(
            (30.0..400.0).contains(&varus_n_m),
            "elbow varus {varus_n_m} N·m"
        );
        // the simulated pitcher's truth: max ER 164-166°, IR velocity about 7000°/s
        assert!(
            (3000.0..12000.0).contains(&ir_velocity_deg_s),
            "IR velocity {ir_velocity_deg_s}°/s"
        );
        assert!(
            (200.0..4000.0).contains(&distraction_n),
            "distraction {distraction_n} N"
        );
    }
    // against the simulator's truth of the same session (same seed and
    // pitch count): shoulder IR moment about the humerus (distal y),
    // distraction along it, elbow varus about the forearm's anterior axis
    let truth_dir = dir.path().join("truth");
    let _ = json(
        &db,
        &[
            "sim",
            "--out",
            truth_dir.to_str().unwrap(),
            "--gestures",
            &pitches.to_string(),
            "--json",
        ],
    );
    for (i, g) in gestures.iter().enumerate() {
        let text =
            std::fs::read_to_string(truth_dir.join(format!("truth-{:03}.csv", i + 1))).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (ir, dist, varus) = (
            col("shoulder_moment_dist_y_n_m"),
            col("shoulder_force_dist_y_n"),
            col("elbow_moment_dist_x_n_m"),
        );
        let mut peak = [f64::MIN; 3];
        for line in lines {
            let v: Vec<&str> = line.split(',').collect();
            for (p, c) in peak.iter_mut().zip([ir, dist, varus]) {
                *p = p.max(v[c].parse::<f64>().unwrap());
            }
        }
        let s = &g["stats"];
        let ours = [
            s["peak_shoulder_ir_n_m"]["value"].as_f64().unwrap(),
            s["peak_distraction_n"]["value"].as_f64().unwrap(),
            s["peak_elbow_varus_n_m"]["value"].as_f64().unwrap(),
        ];
        for ((name, t), o) in ["shoulder IR", "distraction", "elbow varus"]
            .iter()
            .zip(peak)
            .zip(ours)
        {
            let err_pct = 100.0 * (o - t).abs() / t;
            eprintln!("pitch {i}: {name} fused {o:.1}, truth {t:.1} ({err_pct:.1} %)");
            assert!(err_pct < 15.0, "pitch {i}: {name} fused {o}, truth {t}");
        }
    }
    let summary = &stats[0]["summary"];
    assert_eq!(summary["gestures"].as_u64(), Some(pitches as u64));

    // fuse again: every table keeps its row count
    let before = counts(&db);
    assert!(count(&db, "GESTURE_PHYSICS") > 0);
    assert_eq!(count(&db, "SWING_METADATA"), pitches as u64);
    assert_eq!(count(&db, "SWING_SEGMENT_METADATA"), 5 * pitches as u64);
    let fused = json(&db, &["fuse", "--json"]);
    assert_eq!(fused["fused"].as_array().unwrap().len(), pitches);
    ok(&db, &["fuse"]);
    assert_eq!(counts(&db), before);
}

#[test]
fn fuse_with_nothing_to_fuse_fails_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("empty.db");
    ok(&db, &["init"]);
    let err = fails(&db, &["fuse"]);
    assert!(err.contains("nothing could be fused"), "{err}");
    let stats = json(&db, &["stats", "--json"]);
    assert_eq!(stats.as_array().unwrap().len(), 0);
}
