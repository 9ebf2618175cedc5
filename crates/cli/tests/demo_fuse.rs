//! `demo`, `fuse` and `stats` through the real binary on a simulated
//! session: the summary has a row per pitch with physically plausible
//! loads, `fuse` is idempotent, `stats --json` parses.

mod common;

use common::*;
use inkine_sim::filter::Butterworth;
use inkine_store::Store;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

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
    // distraction along it, elbow varus about the forearm's anterior axis.
    // Compared after the lab's 20 Hz low-pass (4th-order zero-lag
    // Butterworth), which is how the pitching envelope is defined: the raw
    // peaks are narrow spikes (the varus ~10 ms before release) that the
    // fusion's input low-passes round off; they are printed too.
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
    let store = Store::open(&db).unwrap();
    for (i, g) in gestures.iter().enumerate() {
        let text =
            std::fs::read_to_string(truth_dir.join(format!("truth-{:03}.csv", i + 1))).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (t_col, ir, dist, varus) = (
            col("t_s"),
            col("shoulder_moment_dist_y_n_m"),
            col("shoulder_force_dist_y_n"),
            col("elbow_moment_dist_x_n_m"),
        );
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
            .collect();
        let truth_dt_s = rows[1][t_col] - rows[0][t_col];
        let truth: [Vec<f64>; 3] = [ir, dist, varus].map(|c| rows.iter().map(|r| r[c]).collect());

        // the fused series as stored: world loads on the humerus' long axis
        // (upper-arm segment y) and the forearm's anterior axis (segment z)
        let id = inkine_store::GestureId(g["gesture"].as_i64().unwrap());
        let physics = store.physics(id).unwrap();
        let poses = store.poses(id).unwrap();
        let joint = |name: &str| &physics.iter().find(|j| j.joint == name).unwrap().samples;
        let pose = |name: &str| &poses.iter().find(|p| p.segment == name).unwrap().samples;
        let (shoulder, elbow) = (joint("shoulder"), joint("elbow"));
        let (upper_arm, forearm) = (pose("upper_arm"), pose("forearm"));
        let axis = |p: &inkine_store::SegmentPose, a: Vector3<f64>| {
            let [w, x, y, z] = p.orientation_wxyz;
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)) * a
        };
        let n = shoulder
            .len()
            .min(elbow.len())
            .min(upper_arm.len())
            .min(forearm.len());
        let fused_dt_s = shoulder[1].base_time_s - shoulder[0].base_time_s;
        let fused: [Vec<f64>; 3] = [
            (0..n)
                .map(|k| {
                    Vector3::from(shoulder[k].torque_n_m).dot(&axis(&upper_arm[k], Vector3::y()))
                })
                .collect(),
            (0..n)
                .map(|k| Vector3::from(shoulder[k].force_n).dot(&axis(&upper_arm[k], Vector3::y())))
                .collect(),
            (0..n)
                .map(|k| Vector3::from(elbow[k].torque_n_m).dot(&axis(&forearm[k], Vector3::z())))
                .collect(),
        ];
        let s = &g["stats"];
        let stored = [
            s["peak_shoulder_ir_n_m"]["value"].as_f64().unwrap(),
            s["peak_distraction_n"]["value"].as_f64().unwrap(),
            s["peak_elbow_varus_n_m"]["value"].as_f64().unwrap(),
        ];
        let peak = |v: &[f64]| v.iter().copied().fold(f64::MIN, f64::max);
        let lab = |v: &[f64], dt_s: f64| Butterworth::lowpass(2, 20.0, 1.0 / dt_s).filtfilt(v);
        let keys = [
            "peak_shoulder_ir_n_m",
            "peak_distraction_n",
            "peak_elbow_varus_n_m",
        ];
        for ((((name, t), o), st), key) in ["shoulder IR", "distraction", "elbow varus"]
            .iter()
            .zip(&truth)
            .zip(&fused)
            .zip(stored)
            .zip(keys)
        {
            // the series rebuilt from the stored rows peak where the stats say
            let raw = peak(o);
            assert!(
                (raw - st).abs() <= 1e-3 * st.abs().max(1.0),
                "pitch {i}: {name} series peak {raw}, stats {st}"
            );
            let raw_pct = 100.0 * (raw - peak(t)).abs() / peak(t);
            let (t_lab, o_lab) = (peak(&lab(t, truth_dt_s)), peak(&lab(o, fused_dt_s)));
            let err_pct = 100.0 * (o_lab - t_lab).abs() / t_lab;
            eprintln!(
                "pitch {i}: {name} 20 Hz: fused {o_lab:.1}, truth {t_lab:.1} ({err_pct:.1} %); raw: fused {raw:.1}, truth {:.1} ({raw_pct:.1} %)",
                peak(t)
            );
            assert!(
                err_pct < 15.0,
                "pitch {i}: {name} at 20 Hz fused {o_lab}, truth {t_lab}"
            );
            // and the low-passed peak `fuse` stored is that of the stored series
            let st_lab = s["low_passed"][key]["value"].as_f64().unwrap();
            assert!(
                (st_lab - o_lab).abs() <= 0.01 * o_lab.abs(),
                "pitch {i}: {name} low-passed peak stored {st_lab}, of the series {o_lab}"
            );
        }
        let lp = &s["low_passed"];
        assert_eq!(lp["cutoff_hz"].as_f64(), Some(20.0));
        // the truth's 20 Hz IR velocity is 4600-4800°/s, its max ER 165-176°
        let lp_ir_deg_s = lp["peak_ir_velocity_rad_s"]["value"]
            .as_f64()
            .unwrap()
            .to_degrees();
        assert!((3500.0..6000.0).contains(&lp_ir_deg_s), "{lp_ir_deg_s}°/s");
        let lp_er_deg = lp["max_external_rotation_rad"]["value"]
            .as_f64()
            .unwrap()
            .to_degrees();
        assert!((150.0..190.0).contains(&lp_er_deg), "{lp_er_deg}°");
    }
    let summary = &stats[0]["summary"];
    assert_eq!(summary["gestures"].as_u64(), Some(pitches as u64));

    // fuse again: every table keeps its row count but the log of runs,
    // which gains one a run
    let without_runs = |db: &std::path::Path| -> Vec<(String, u64)> {
        counts(db).into_iter().filter(|(t, _)| t != "RUN").collect()
    };
    let before = without_runs(&db);
    let runs_before = count(&db, "RUN");
    assert!(count(&db, "GESTURE_PHYSICS") > 0);
    assert_eq!(count(&db, "SWING_METADATA"), pitches as u64);
    assert_eq!(count(&db, "SWING_SEGMENT_METADATA"), 5 * pitches as u64);
    let fused = json(&db, &["fuse", "--json"]);
    assert_eq!(fused["fused"].as_array().unwrap().len(), pitches);
    ok(&db, &["fuse"]);
    assert_eq!(without_runs(&db), before);
    assert_eq!(count(&db, "RUN"), runs_before + 2);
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
