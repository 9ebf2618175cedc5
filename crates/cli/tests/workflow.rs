//! End to end through the real binary: a session's cards inspected,
//! imported, re-imported; an import killed mid-write; bad input.

mod common;

use common::*;
use std::time::{Duration, Instant};

#[test]
fn full_workflow_inspect_import_reimport() {
    let dir = tempfile::tempdir().unwrap();
    let (db, session) = setup(dir.path());
    let hand = session_recording(1, 5);
    let forearm = Recording {
        node: 2,
        base_offset_ms: 249_990,
        loss_at_ms: None,
        ..session_recording(2, 5)
    };
    let hand_path = dir.path().join("hand.img");
    let forearm_path = dir.path().join("forearm.img");
    std::fs::write(&hand_path, hand.image()).unwrap();
    std::fs::write(&forearm_path, forearm.image()).unwrap();

    // log inspect: the decoder's account
    let report = json(
        &db,
        &["log", "inspect", hand_path.to_str().unwrap(), "--json"],
    );
    let records = hand.records();
    assert_eq!(report["records_decoded"], records.len() as u64);
    assert_eq!(report["blocks_lost"], 0);
    assert_eq!(report["trailing_blank_bytes"], 4 * 512);
    let node = &report["nodes"][0];
    assert_eq!(node["node"], 1);
    assert_eq!(node["gesture_markers"], 5);
    assert_eq!(node["records_lost_on_node"]["SD stall"], 17);
    let beacons = records
        .iter()
        .filter(|(_, r)| {
            matches!(
                r,
                inkine_protocol::Record::Meta(m)
                    if matches!(m.meta, inkine_protocol::Meta::BeaconSync { .. })
            )
        })
        .count();
    assert_eq!(node["beacons"], beacons);
    let first_base = node["first_base_s"].as_f64().unwrap();
    assert!((first_base - (1.0 + 250.0)).abs() < 1e-3, "{first_base}");
    let text = ok(&db, &["log", "inspect", hand_path.to_str().unwrap()]);
    assert!(text.contains("no block lost"), "{text}");

    // import both cards
    let out = json(
        &db,
        &[
            "import",
            "--session",
            &session,
            hand_path.to_str().unwrap(),
            forearm_path.to_str().unwrap(),
            "--json",
        ],
    );
    assert_eq!(out[0]["gestures_new"], 5);
    assert_eq!(
        out[1]["gestures_new"], 0,
        "the forearm card joins the same gestures"
    );
    let (h1, l1, c1) = hand.expected_framed();
    let (h2, l2, c2) = forearm.expected_framed();
    assert!(h1 > 0 && l1 > 0 && c1 > 0);
    assert_eq!(count(&db, "RAW_GESTURE_DATA"), h1 + h2);
    assert_eq!(count(&db, "RAW_LOW_GESTURE_DATA"), l1 + l2);
    assert_eq!(count(&db, "RAW_COMPASS_GESTURE_DATA"), c1 + c2);
    assert_eq!(count(&db, "PLAYER_GESTURES"), 5);

    let shown = json(&db, &["session", "show", &session, "--json"]);
    let gestures = shown["gestures"].as_array().unwrap();
    assert_eq!(gestures.len(), 5);
    for (i, g) in gestures.iter().enumerate() {
        assert_eq!(g["number"], i as u64 + 1);
        assert_eq!(g["nodes"], serde_json::json!([1, 2]));
        // marker at 3 s + 4 s·i node time, base = node + 250 s, 0.5 s pre-roll
        let start = g["start_base_s"].as_f64().unwrap();
        let want = 250.0 + 3.0 + 4.0 * i as f64 - 0.5;
        assert!((start - want).abs() < 1e-3, "{start} vs {want}");
    }
    assert_eq!(shown["imports"].as_array().unwrap().len(), 2);
    assert_eq!(
        shown["imports"][0]["samples_stored"],
        h1 + l1 + c1,
        "provenance counts what was written"
    );

    // the same files again add nothing
    let before = counts(&db);
    let again = ok(
        &db,
        &[
            "import",
            "--session",
            &session,
            forearm_path.to_str().unwrap(),
            hand_path.to_str().unwrap(),
        ],
    );
    assert_eq!(again.matches("already imported").count(), 2, "{again}");
    assert_eq!(counts(&db), before);

    // the same card read again with different trailing space: refused, nothing added
    let mut reread = hand.image();
    reread.extend_from_slice(&[0xFF; 512]);
    let reread_path = dir.path().join("hand-again.img");
    std::fs::write(&reread_path, reread).unwrap();
    let err = fails(
        &db,
        &[
            "import",
            "--session",
            &session,
            reread_path.to_str().unwrap(),
        ],
    );
    assert!(err.contains("already has samples"), "{err}");
    assert_eq!(counts(&db), before);

    // exports: a whole table, and one gesture's samples
    let csv = ok(&db, &["export", "--table", "player_info"]);
    assert!(csv.starts_with("PLAYER_SEQ_ID,FIRST_NAME"), "{csv}");
    assert_eq!(csv.lines().count(), 2);
    let g1 = gestures[0]["id"].to_string();
    let raw = ok(&db, &["export", "--gesture", &g1, "--node", "1"]);
    let rows: Vec<&str> = raw.lines().skip(1).collect();
    assert!(!rows.is_empty());
    assert!(rows.iter().all(|r| r.starts_with("1,")));
    let compass = ok(&db, &["export", "--gesture", &g1, "--data", "compass"]);
    assert!(compass.lines().count() > 2);
    let e = fails(&db, &["export", "--table", "NO_SUCH_TABLE"]);
    assert!(e.contains("NO_SUCH_TABLE"), "{e}");
    let e = fails(&db, &["export", "--gesture", &g1, "--node", "7"]);
    assert!(e.contains("no samples of node 7"), "{e}");

    // listing commands work on the result
    assert!(ok(&db, &["player", "list"]).contains("Sam Arm"));
    assert_eq!(
        json(&db, &["node", "list", "--json"])
            .as_array()
            .unwrap()
            .len(),
        2
    );
    assert!(ok(&db, &["session", "list"]).contains("hand=1 forearm=2"));
    assert_eq!(
        json(&db, &["player", "show", "1", "--json"])["mass_kg"],
        90.0
    );
}

#[test]
fn damaged_blocks_are_reported_and_the_rest_imports() {
    let dir = tempfile::tempdir().unwrap();
    let (db, session) = setup(dir.path());
    let rec = session_recording(1, 2);
    let mut image = rec.image();
    image[5 * 512 + 100] ^= 0x40; // a flipped bit in block 5
    let path = dir.path().join("damaged.img");
    std::fs::write(&path, &image).unwrap();
    let report = json(&db, &["log", "inspect", path.to_str().unwrap(), "--json"]);
    assert_eq!(report["blocks_lost"], 1);
    assert_eq!(report["lost_blocks_by_reason"]["bad CRC"], 1);
    assert_eq!(report["nodes"][0]["missing_sequences"], 1);
    let text = ok(&db, &["log", "inspect", path.to_str().unwrap(), "--issues"]);
    assert!(text.contains("bad CRC"), "{text}");
    ok(
        &db,
        &["import", "--session", &session, path.to_str().unwrap()],
    );
    assert_eq!(count(&db, "PLAYER_GESTURES"), 2);
    assert_eq!(count(&db, "IMPORTED_FILE"), 1);
}

#[test]
fn a_killed_import_leaves_the_database_as_before_and_reruns_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let (db, session) = setup(dir.path());
    // a first card goes in completely
    let small = session_recording(2, 2);
    let small_path = dir.path().join("small.img");
    std::fs::write(&small_path, small.image()).unwrap();
    ok(
        &db,
        &[
            "import",
            "--session",
            &session,
            small_path.to_str().unwrap(),
        ],
    );
    let before = counts(&db);

    // a long card, killed once the transaction has spilled into the WAL
    let big = session_recording(1, 150);
    let big_path = dir.path().join("big.img");
    std::fs::write(&big_path, big.image()).unwrap();
    let wal = db.with_extension("db-wal");
    let wal_at_start = std::fs::metadata(&wal).map_or(0, |m| m.len());
    let mut child = inkine()
        .arg("--db")
        .arg(&db)
        .args(["import", "--session", &session, big_path.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut killed = false;
    while Instant::now() < deadline {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        let wal_now = std::fs::metadata(&wal).map_or(0, |m| m.len());
        if wal_now > wal_at_start + (1 << 20) {
            child.kill().unwrap();
            killed = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.wait();
    assert!(killed, "the import finished before it could be killed");
    assert_eq!(
        counts(&db),
        before,
        "a killed import must leave nothing behind"
    );

    // the clean re-run imports the whole card
    ok(
        &db,
        &["import", "--session", &session, big_path.to_str().unwrap()],
    );
    let (h, l, c) = big.expected_framed();
    let (hs, ls, cs) = small.expected_framed();
    assert_eq!(count(&db, "RAW_GESTURE_DATA"), h + hs);
    assert_eq!(count(&db, "RAW_LOW_GESTURE_DATA"), l + ls);
    assert_eq!(count(&db, "RAW_COMPASS_GESTURE_DATA"), c + cs);
    assert_eq!(count(&db, "PLAYER_GESTURES"), 150);
    assert_eq!(count(&db, "IMPORTED_FILE"), 2);
}

#[test]
fn bad_input_is_one_line_and_loses_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (db, session) = setup(dir.path());
    let good = dir.path().join("good.img");
    std::fs::write(&good, session_recording(1, 1).image()).unwrap();
    ok(
        &db,
        &["import", "--session", &session, good.to_str().unwrap()],
    );
    let before = counts(&db);

    // a missing file
    let missing = dir.path().join("nope.img");
    let e = fails(
        &db,
        &["import", "--session", &session, missing.to_str().unwrap()],
    );
    assert!(e.contains("nope.img"), "{e}");
    let e = fails(&db, &["log", "inspect", missing.to_str().unwrap()]);
    assert!(e.contains("nope.img"), "{e}");

    // a corrupt log (no valid block at all), also alongside a good new file
    let junk = dir.path().join("junk.img");
    std::fs::write(
        &junk,
        (0..40_000u32)
            .map(|i| (i * 7919 % 251) as u8)
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let e = fails(&db, &["log", "inspect", junk.to_str().unwrap()]);
    assert!(e.contains("not an inkine log"), "{e}");
    let other = dir.path().join("other.img");
    std::fs::write(&other, session_recording(2, 1).image()).unwrap();
    let e = fails(
        &db,
        &[
            "import",
            "--session",
            &session,
            other.to_str().unwrap(),
            junk.to_str().unwrap(),
        ],
    );
    assert!(
        e.contains("junk.img") && e.contains("not an inkine log"),
        "{e}"
    );

    // an unknown player, session, node
    let e = fails(
        &db,
        &[
            "session",
            "add",
            "--player",
            "99",
            "--date",
            "2026-12-14",
            "--name",
            "x",
        ],
    );
    assert!(e.contains("no player with id 99"), "{e}");
    let e = fails(&db, &["import", "--session", "42", good.to_str().unwrap()]);
    assert!(e.contains("no session with id 42"), "{e}");
    let e = fails(
        &db,
        &[
            "session",
            "add",
            "--player",
            "1",
            "--date",
            "2026-12-14",
            "--name",
            "x",
            "--chest-node",
            "9",
        ],
    );
    assert!(e.contains("no node with id 9"), "{e}");
    let e = fails(&db, &["player", "show", "7"]);
    assert!(e.contains("no player with id 7"), "{e}");

    // impossible anthropometrics
    for (args, field) in [
        (vec!["--height-m", "3.4", "--mass-kg", "90"], "height_m"),
        (vec!["--height-m", "1.8", "--mass-kg=-3"], "mass_kg"),
        (
            vec![
                "--height-m",
                "1.8",
                "--mass-kg",
                "80",
                "--forearm-m",
                "0.9",
                "--upper-arm-m",
                "0.3",
                "--sternum-shoulder-m",
                "0.2",
            ],
            "forearm_length_m",
        ),
    ] {
        let mut full = vec!["player", "add", "--first", "Bad", "--last", "Body"];
        full.extend(args);
        let e = fails(&db, &full);
        assert!(e.contains(field), "{e}");
    }

    // a database that does not exist is not silently created
    let nodb = dir.path().join("typo.db");
    let e = fails(&nodb, &["player", "list"]);
    assert!(e.contains("no such database"), "{e}");
    assert!(!nodb.exists());

    // a usage error is one line too
    let e = fails(
        &db,
        &[
            "player",
            "add",
            "--first",
            "A",
            "--last",
            "B",
            "--height-m",
            "tall",
        ],
    );
    assert!(e.contains("tall"), "{e}");

    assert_eq!(
        counts(&db),
        before,
        "bad input must not change the database"
    );
}

#[test]
fn every_subcommand_explains_itself() {
    for args in [
        vec!["--help"],
        vec!["init", "--help"],
        vec!["player", "add", "--help"],
        vec!["player", "list", "--help"],
        vec!["session", "add", "--help"],
        vec!["session", "show", "--help"],
        vec!["node", "add", "--help"],
        vec!["node", "list", "--help"],
        vec!["log", "inspect", "--help"],
        vec!["import", "--help"],
        vec!["sim", "--help"],
        vec!["node", "calibrate", "--help"],
        vec!["calibrate", "--help"],
        vec!["orient", "--help"],
        vec!["export", "--help"],
    ] {
        let out = inkine().args(&args).output().unwrap();
        assert!(out.status.success(), "{args:?}");
        let help = String::from_utf8(out.stdout).unwrap();
        assert!(help.contains("--db"), "{args:?} lacks --db: {help}");
        assert!(help.len() > 200, "{args:?}: {help}");
    }
}
