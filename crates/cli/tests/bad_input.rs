//! Bad input, end to end through the real binary: every case is refused
//! (or, for a damaged card, imported as far as it decodes) with one line
//! saying what and where, a non-zero exit where nothing could be done, and
//! the database's row counts exactly as before. The set-up (a database with
//! a player, two nodes, a session and one imported card) is
//! `common::setup_imported`; `common::refused` checks each case.

mod common;

use common::*;

#[test]
fn missing_files_and_unknown_ids_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (db, session, good) = setup_imported(dir.path(), 2);
    let good = good.to_str().unwrap();
    let gesture =
        json(&db, &["session", "show", &session, "--json"])["gestures"][0]["id"].to_string();

    // a missing file, alone or beside a good new one, to import or inspect
    let missing = dir.path().join("nope.img");
    let missing = missing.to_str().unwrap();
    let other = write_card(dir.path(), "forearm.img", &session_recording(2, 2), &[]);
    refused_card(&db, &session, missing, &other, &["nope.img"], &["nope.img"]);

    // unknown player, session, gesture, node
    refused(
        &db,
        &session_add("99", "2026-12-14", "x", &[]),
        &["no player with id 99"],
    );
    refused(&db, &["player", "show", "7"], &["no player with id 7"]);
    refused(
        &db,
        &session_add("1", "2026-12-14", "x", &["--chest-node", "9"]),
        &["no node with id 9"],
    );
    for args in [
        vec!["import", "--session", "42", good],
        vec!["calibrate", "--session", "42"],
        vec!["fuse", "--session", "42"],
        vec!["stats", "--session", "42"],
        vec!["session", "show", "42"],
    ] {
        refused(&db, &args, &["no session with id 42"]);
    }
    refused(
        &db,
        &["export", "--gesture", "999"],
        &["no gesture with id 999"],
    );
    refused(
        &db,
        &["export", "--gesture", &gesture, "--node", "7"],
        &["node 7"],
    );

    // a usage error is one line too
    refused(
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
        &["tall"],
    );

    // a database that does not exist is not silently created
    let nodb = dir.path().join("typo.db");
    let e = fails(&nodb, &["player", "list"]);
    assert!(e.contains("no such database"), "{e}");
    assert!(!nodb.exists());
}

#[test]
fn impossible_bodies_and_placements_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = setup(dir.path());
    let player = |extra: &[&str]| {
        let mut args = vec!["player", "add", "--first", "Bad", "--last", "Body"];
        args.extend_from_slice(extra);
        args.into_iter().map(String::from).collect::<Vec<_>>()
    };
    // a 1.8 m, 80 kg player with these forearm and upper-arm lengths, m
    let limbs = |forearm_m: &str, upper_arm_m: &str| {
        player(&[
            "--height-m",
            "1.8",
            "--mass-kg",
            "80",
            "--forearm-m",
            forearm_m,
            "--upper-arm-m",
            upper_arm_m,
            "--sternum-shoulder-m",
            "0.2",
        ])
    };
    for (args, what) in [
        (
            player(&["--height-m", "3.4", "--mass-kg", "90"]),
            "height_m",
        ),
        (player(&["--height-m", "1.8", "--mass-kg=-3"]), "mass_kg"),
        (
            player(&["--height-m", "NaN", "--mass-kg", "80"]),
            "height_m",
        ),
        (limbs("0.9", "0.3"), "forearm_length_m"),
        (limbs("0.27", "0.01"), "upper_arm_length_m"),
        (
            session_add(
                "1",
                "2026-12-14",
                "x",
                &["--hand-node", "1", "--dist-wrist-m", "7"],
            )
            .into_iter()
            .map(String::from)
            .collect(),
            "dist_wrist_to_node_m",
        ),
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&db, &args, &[what]);
    }
}

#[test]
fn damaged_cards_keep_what_decodes_and_say_where() {
    let dir = tempfile::tempdir().unwrap();
    let (db, session) = setup(dir.path());

    // no valid block at all: one line, nothing written, also beside a good
    // new card; inspecting it says the same
    let junk = junk_card(dir.path());
    let junk = junk.to_str().unwrap();
    let other = write_card(dir.path(), "other.img", &session_recording(2, 1), &[]);
    refused_card(
        &db,
        &session,
        junk,
        &other,
        &["junk.img", "not an inkine log"],
        &["not an inkine log"],
    );

    // a card with two damaged blocks inside the gestures: the rest imports,
    // the damage is reported with its byte range
    let rec = session_recording(1, 2);
    let block = inkine_protocol::BLOCK_LEN;
    let hit = [60 * block + 100, 100 * block + 300];
    let card = write_card(
        dir.path(),
        "scratched.img",
        &rec,
        &[(hit[0], 0x5A), (hit[1], 0x5A)],
    );
    let out = ok(
        &db,
        &["import", "--session", &session, card.to_str().unwrap()],
    );
    assert!(out.contains("2 blocks lost"), "{out}");
    for &at in &hit {
        let start = at / block * block;
        let line = format!("lost bytes {start}..{}: bad CRC", start + block);
        assert!(out.contains(&line), "{out} lacks {line}");
    }
    let (high, low, compass) = rec.expected_framed();
    let stored = count(&db, "RAW_GESTURE_DATA")
        + count(&db, "RAW_LOW_GESTURE_DATA")
        + count(&db, "RAW_COMPASS_GESTURE_DATA");
    assert!(
        stored < high + low + compass && stored > (high + low + compass) * 9 / 10,
        "{stored} of {} samples kept",
        high + low + compass
    );
    let imports = json(&db, &["session", "show", &session, "--json"])["imports"].clone();
    assert_eq!(imports[0]["blocks_lost"], 2, "{imports}");

    // the same card again adds nothing
    let before = counts(&db);
    let again = ok(
        &db,
        &["import", "--session", &session, card.to_str().unwrap()],
    );
    assert!(again.contains("already imported"), "{again}");
    assert_eq!(again.trim_end().lines().count(), 1, "{again}");
    assert_eq!(counts(&db), before);
}

#[test]
fn a_csv_without_a_column_is_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = setup(dir.path());
    let csv = dir.path().join("imu.csv");
    std::fs::write(&csv, "t,gx,gy,gz,ax,az\n0,0,0,0,0,9.8\n0.01,0,0,0,0,9.8\n").unwrap();
    refused(
        &db,
        &["orient", csv.to_str().unwrap()],
        &["imu.csv", "accelerometer"],
    );
    refused(
        &db,
        &["orient", csv.to_str().unwrap(), "--acc-cols", "ax,ay,az"],
        &["imu.csv", "no column \"ay\""],
    );
}

#[test]
fn dates_that_are_not_iso_8601_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = setup(dir.path());
    assert_eq!(count(&db, "PLAYER_SESSIONS"), 1);
    for date in [
        "14/12/2026",
        "yesterday",
        "2026-2-3",
        "2026-02-30",
        "2026-13-01",
    ] {
        let e = refused(&db, &session_add("1", date, "x", &[]), &[date]);
        assert!(
            e.contains("YYYY-MM-DD"),
            "{date}: {e:?} does not name the form"
        );
        refused(
            &db,
            &player_add("Bad", "Date", "1.8", "80", &["--born", date]),
            &[date, "YYYY-MM-DD"],
        );
    }
    assert_eq!(count(&db, "PLAYER_SESSIONS"), 1);
    // a real date, a leap day, is taken as given
    let id = ok(&db, &session_add("1", "2028-02-29", "leap", &[]));
    let shown = json(&db, &["session", "show", id.trim(), "--json"]);
    assert_eq!(shown["session"]["date"], "2028-02-29", "{shown}");
}

#[test]
fn a_failed_export_leaves_no_file_and_keeps_the_old_one() {
    let dir = tempfile::tempdir().unwrap();
    let (db, session, _) = setup_imported(dir.path(), 2);
    let gesture =
        json(&db, &["session", "show", &session, "--json"])["gestures"][0]["id"].to_string();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let names = || {
        let mut v: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    // A failure after the output was opened (an unknown --data, table or gesture:
    // the CSV writers find out while writing), and before (nothing fused to write).
    let cases: [(&str, Vec<&str>, &str); 7] = [
        (
            "a.csv",
            vec!["--gesture", &gesture, "--data", "bogus"],
            "bogus",
        ),
        (
            "b.csv",
            vec!["--gesture", &gesture, "--node", "9"],
            "node 9",
        ),
        ("c.csv", vec!["--table", "NO_SUCH_TABLE"], "NO_SUCH_TABLE"),
        ("d.csv", vec!["--gesture", "999"], "no gesture with id 999"),
        ("e.mcap", vec!["--gesture", "999"], "no gesture with id 999"),
        ("f.sto", vec!["--gesture", &gesture], "inkine fuse"),
        ("g.mot", vec!["--gesture", &gesture], "inkine fuse"),
    ];
    for (file, args, what) in &cases {
        let path = out.join(file);
        let path = path.to_str().unwrap();
        let export = [&["export"][..], args, &["-o", path]].concat();
        refused(&db, &export, &[what]);
        assert!(names().is_empty(), "{export:?} left {:?}", names());
    }
    let png = out.join("h.png");
    let plot = ["plot", "--gesture", &gesture, "--what", "forces", "-o"];
    refused(&db, &[&plot[..], &[png.to_str().unwrap()]].concat(), &[]);
    assert!(names().is_empty(), "plot left {:?}", names());

    // a file already there stays as it was
    for (file, _, _) in &cases {
        std::fs::write(out.join(file), "kept").unwrap();
    }
    std::fs::write(&png, "kept").unwrap();
    for (file, args, what) in &cases {
        let path = out.join(file);
        let export = [&["export"][..], args, &["-o", path.to_str().unwrap()]].concat();
        refused(&db, &export, &[what]);
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "kept",
            "{export:?}"
        );
    }
    refused(&db, &[&plot[..], &[png.to_str().unwrap()]].concat(), &[]);
    assert_eq!(std::fs::read_to_string(&png).unwrap(), "kept");
    let mut expected: Vec<String> = cases.iter().map(|c| c.0.to_string()).collect();
    expected.push("h.png".into());
    expected.sort();
    assert_eq!(names(), expected, "a temporary file was left behind");

    // and a good export replaces it whole
    let csv = out.join("a.csv");
    ok(
        &db,
        &["export", "--gesture", &gesture, "-o", csv.to_str().unwrap()],
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("node,sample_index,"), "{text:.80}");
    assert_eq!(names(), expected);
}
