//! The simulator's cards through the real binary: `sim`, `node calibrate`,
//! `import`, `calibrate`, checked against the physics of a resting body.

mod common;

use common::*;
use inkine_store::{CalibTable, GestureId, SessionId, Store};

#[test]
fn simulated_cards_import_and_calibrate_to_gravity_at_rest() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("sim.db");
    let cards = dir.path().join("cards");
    ok(&db, &["init"]);
    let out = sim_one_pitch(&db, &cards, &[]);
    assert_eq!(out["cards"].as_array().unwrap().len(), 5);
    ok(&db, &player_add("Sim", "Pitcher", "1.85", "90", &[]));
    for n in 1..=5 {
        let model = cards.join(format!("node{n}-calibration.json"));
        ok(
            &db,
            &[
                "node",
                "calibrate",
                &n.to_string(),
                "--model",
                model.to_str().unwrap(),
            ],
        );
    }
    let session = ok(&db, &session_add("1", "2026-12-14", "sim", &SIM_NODES));
    let session = session.trim();
    let images = card_files(&out);
    let mut args = vec!["import", "--session", session];
    args.extend(images.iter().map(String::as_str));
    ok(&db, &args);
    let calibrated = json(&db, &["calibrate", "--session", session, "--json"]);
    assert_eq!(calibrated["nodes"].as_array().unwrap().len(), 5);
    assert!(
        calibrated["run"].as_i64().is_some(),
        "the run that calibrated: {calibrated}"
    );

    let store = Store::open(&db).unwrap();
    let gestures = store.gestures(SessionId(session.parse().unwrap())).unwrap();
    assert_eq!(gestures.len(), 1, "one marked pitch");
    assert_eq!(gestures[0].nodes, vec![1, 2, 3, 4, 5]);
    let g: GestureId = gestures[0].id;
    for node in 1..=5u8 {
        let s = store.calibrated(g, node, CalibTable::Stream).unwrap();
        // 0.5 s before the marker to at most 5 s after it, at 1 kHz
        assert!(
            s.len() > 3000 && s.len() <= 5500,
            "node {node}: {}",
            s.len()
        );
        // the first 300 ms are the pre-roll: the athlete stands still
        let rest = &s[..300];
        let mean = |f: &dyn Fn(&inkine_store::CalibSample) -> f64| {
            rest.iter().map(|x| f(&x.sample)).sum::<f64>() / rest.len() as f64
        };
        let g_mag = mean(&|x| {
            (x.acc_m_s2[0].powi(2) + x.acc_m_s2[1].powi(2) + x.acc_m_s2[2].powi(2)).sqrt()
        });
        assert!(
            (g_mag - 9.81).abs() < 0.15,
            "node {node}: |f| at rest {g_mag}"
        );
        let w = mean(&|x| {
            (x.gyro_rad_s[0].powi(2) + x.gyro_rad_s[1].powi(2) + x.gyro_rad_s[2].powi(2)).sqrt()
        });
        eprintln!("node {node}: at rest |f| = {g_mag:.3} m/s², |omega| = {w:.4} rad/s");
        assert!(w < 0.05, "node {node}: |omega| at rest {w}");
        // and the pitch itself is violent at the hand
        if node == 1 {
            let peak = s
                .iter()
                .map(|x| {
                    x.sample
                        .gyro_rad_s
                        .iter()
                        .map(|v| v * v)
                        .sum::<f64>()
                        .sqrt()
                })
                .fold(0.0, f64::max);
            assert!(peak > 20.0, "hand peak rate {peak} rad/s");
        }
    }
    // calibrating again replaces, it does not add
    let before = count(&db, "CALIB_GESTURE_DATA");
    ok(&db, &["calibrate", "--session", session]);
    assert_eq!(count(&db, "CALIB_GESTURE_DATA"), before);
}

#[test]
fn calibrate_without_a_model_says_which_node() {
    let dir = tempfile::tempdir().unwrap();
    let (db, session) = setup(dir.path());
    let img = dir.path().join("n1.img");
    std::fs::write(&img, session_recording(1, 1).image()).unwrap();
    ok(
        &db,
        &["import", "--session", &session, img.to_str().unwrap()],
    );
    let before = counts(&db);
    let e = fails(&db, &["calibrate", "--session", &session]);
    assert!(e.contains("node 1 has no calibration"), "{e}");
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"node\": 1}").unwrap();
    let e = fails(
        &db,
        &["node", "calibrate", "1", "--model", bad.to_str().unwrap()],
    );
    assert!(e.contains("not a node calibration"), "{e}");
    assert_eq!(counts(&db), before);
}

#[test]
fn import_refuses_rig_and_alignment_cards_unless_all() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("sim.db");
    let cards = dir.path().join("cards");
    ok(&db, &["init"]);
    let out = sim_one_pitch(&db, &cards, &[]);
    ok(&db, &player_add("Sim", "Pitcher", "1.85", "90", &[]));
    for n in 1..=5 {
        ok(&db, &["node", "add", &n.to_string()]);
    }
    let session = ok(&db, &session_add("1", "2026-12-14", "sim", &SIM_NODES));
    let session = session.trim();
    // everything `sim` wrote, as `inkine import cards/node*.img` gives it
    let mut every: Vec<String> = std::fs::read_dir(&cards)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "img"))
        .map(|p| p.to_str().unwrap().to_string())
        .collect();
    every.sort();
    let sessions = card_files(&out);
    let others: Vec<&String> = every.iter().filter(|f| !sessions.contains(f)).collect();
    assert_eq!(
        others.len(),
        5 * 4,
        "three rig runs and one alignment pose a node"
    );
    let name = |f: &str| {
        std::path::Path::new(f)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned()
    };

    // without --all: refused before anything is written, each card named with why
    for command in ["import", "process"] {
        let mut args = vec![command, "--session", session];
        args.extend(every.iter().map(String::as_str));
        let e = refused(
            &db,
            &args,
            &["20 of 25 cards are not session recordings", "--all"],
        );
        for f in &others {
            let why = if f.contains("-rig-") {
                "a bench-rig recording"
            } else {
                "an alignment-pose recording"
            };
            assert!(e.contains(&format!("{} ({why}", name(f))), "{e} lacks {f}");
        }
        for f in &sessions {
            assert!(!e.contains(&name(f)), "{e} names the session card {f}");
        }
        assert!(e.contains("no gesture marked in"), "{e}");
    }
    assert_eq!(count(&db, "IMPORTED_FILE"), 0);

    // the session's own cards import
    let mut args = vec!["import", "--session", session];
    args.extend(sessions.iter().map(String::as_str));
    ok(&db, &args);
    assert_eq!(count(&db, "IMPORTED_FILE"), 5);
    assert_eq!(count(&db, "PLAYER_GESTURES"), 1);

    // --all takes the rest too, with no gestures
    let mut args = vec!["import", "--session", session, "--all"];
    args.extend(every.iter().map(String::as_str));
    let said = ok(&db, &args);
    assert_eq!(count(&db, "IMPORTED_FILE"), 25, "{said}");
    assert_eq!(count(&db, "PLAYER_GESTURES"), 1);
}
