//! Every number traceable: a session re-processed after its nodes were
//! calibrated and aligned for another session gives back its own numbers,
//! bit for bit; the inputs behind them are printed; asking for the nodes'
//! latest calibrations changes them and says so; a session fused with
//! inputs that cannot be right is flagged and refused for statistics.

mod common;

use common::*;
use inkine_store::{SessionId, Store};
use std::path::Path;

/// A simulated session of one pitch under `dir/name` (seed `seed`).
fn simulate(db: &Path, dir: &Path, name: &str, seed: &str) -> serde_json::Value {
    sim_one_pitch(db, &dir.join(name), &["--seed", seed])
}

/// Stores every node's model of a simulated session (its true bench calibration).
fn calibrate_nodes(db: &Path, sim: &serde_json::Value) {
    let out = Path::new(sim["out"].as_str().unwrap());
    for n in 1..=5u8 {
        let model = out.join(format!("node{n}-calibration.json"));
        ok(
            db,
            &[
                "node",
                "calibrate",
                &n.to_string(),
                "--model",
                model.to_str().unwrap(),
            ],
        );
    }
}

/// Adds the simulated session (its placement as taped) for player 1 and
/// aligns its nodes from its pose cards; returns the session id.
fn add_and_align(db: &Path, sim: &serde_json::Value, flags: &[&str]) -> String {
    let mut args = vec!["session", "add", "--player", "1", "--date", "2026-12-14"];
    args.extend(flags);
    let placement: Vec<String> = sim["session_add_flags"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    args.extend(placement.iter().map(String::as_str));
    let id = ok(db, &args).trim().to_string();
    let poses: Vec<String> = sim["alignment_images"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_str().unwrap().to_string())
        .collect();
    let mut align = vec!["session", "align", &id, "--pose"];
    align.extend(poses.iter().map(String::as_str));
    ok(db, &align);
    id
}

fn process(db: &Path, session: &str, sim: &serde_json::Value) -> String {
    let cards = card_files(sim);
    let mut args = vec!["process", "--session", session];
    args.extend(cards.iter().map(String::as_str));
    ok(db, &args)
}

/// Everything stored for a session's gestures: their statistics and every
/// joint sample, exactly.
fn results(
    db: &Path,
    session: &str,
) -> Vec<(inkine_store::PitchStats, Vec<inkine_store::JointSeries>)> {
    let store = Store::open(db).unwrap();
    let stats = store
        .pitch_stats(SessionId(session.parse().unwrap()))
        .unwrap();
    assert!(!stats.is_empty(), "session {session} has results");
    stats
        .into_iter()
        .map(|g| {
            let physics = store.physics(g.gesture).unwrap();
            (g.stats, physics)
        })
        .collect()
}

#[test]
fn a_session_refused_after_others_were_calibrated_and_aligned_gives_back_its_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("team.db");
    ok(&db, &["init"]);
    ok(&db, &player_add("Ada", "Pitcher", "1.85", "90", &[]));
    let first = simulate(&db, dir.path(), "day1", "1");
    calibrate_nodes(&db, &first);
    let one = add_and_align(&db, &first, &["--name", "day1"]);
    let printed = process(&db, &one, &first);
    assert!(printed.contains("run "), "{printed}");
    let before = results(&db, &one);

    // the next day: the same nodes recalibrated and re-taped on another athlete
    let second = simulate(&db, dir.path(), "day2", "2");
    calibrate_nodes(&db, &second);
    let two = add_and_align(&db, &second, &["--name", "day2"]);
    process(&db, &two, &second);
    assert!(results(&db, &two) != before, "the second session differs");

    // the first session, re-processed and re-fused: its own numbers, bit for bit
    process(&db, &one, &first);
    assert!(
        results(&db, &one) == before,
        "process --session {one} changed its results"
    );
    ok(&db, &["calibrate", "--session", &one]);
    ok(&db, &["fuse", "--session", &one]);
    assert!(
        results(&db, &one) == before,
        "fuse --session {one} changed its results"
    );

    // what made them is printed
    let shown = ok(&db, &["session", "show", &one]);
    assert!(shown.contains("inputs"), "{shown}");
    assert!(shown.contains("model file"), "{shown}");
    assert!(shown.contains("alignment pose"), "{shown}");
    assert!(
        shown.contains("inkine-pipeline"),
        "the software version: {shown}"
    );
    let stats = ok(&db, &["stats", "--session", &one]);
    assert!(stats.contains("cal v1"), "the first calibrations: {stats}");

    // asked for explicitly, the latest calibrations change the numbers, and say so
    let out = inkine()
        .args([
            "--db",
            db.to_str().unwrap(),
            "fuse",
            "--session",
            &one,
            "--latest-calibration",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("now uses calibration version"), "{said}");
    assert!(
        results(&db, &one) != before,
        "the latest calibrations moved the numbers"
    );
}

#[test]
fn a_session_whose_nodes_are_on_the_wrong_segments_is_flagged_and_refused() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("t.db");
    ok(&db, &["init"]);
    ok(&db, &player_add("Ada", "Pitcher", "1.85", "90", &[]));
    let sim = simulate(&db, dir.path(), "cards", "1");
    calibrate_nodes(&db, &sim);
    // the hand and upper-arm nodes swapped in the session's placement
    let id = ok(
        &db,
        &session_add(
            "1",
            "2026-12-14",
            "swapped",
            &[
                "--hand-node",
                "3",
                "--forearm-node",
                "2",
                "--upper-arm-node",
                "1",
                "--chest-node",
                "4",
                "--waist-node",
                "5",
            ],
        ),
    );
    let id = id.trim();
    let printed = process(&db, id, &sim);
    assert!(printed.contains("IMPLAUSIBLE"), "{printed}");
    let flags = Store::open(&db)
        .unwrap()
        .session_flags(SessionId(id.parse().unwrap()))
        .unwrap();
    assert!(
        flags
            .iter()
            .any(|f| f.severity == inkine_store::FlagSeverity::InputsWrong && f.gesture.is_some()),
        "{flags:?}"
    );
    let e = fails(&db, &["stats", "--session", id]);
    assert!(
        e.contains("inputs") && e.contains("--accept-implausible"),
        "{e}"
    );
    let insisted = ok(&db, &["stats", "--session", id, "--accept-implausible"]);
    assert!(insisted.contains("IMPLAUSIBLE"), "{insisted}");
    // among all sessions, it is left out with a word on stderr
    let all = inkine()
        .args(["--db", db.to_str().unwrap(), "stats"])
        .output()
        .unwrap();
    assert!(all.status.success());
    assert!(String::from_utf8_lossy(&all.stderr).contains("left out"));
}
