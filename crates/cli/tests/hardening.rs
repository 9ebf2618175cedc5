//! What a careless user and a closed pipe must not break (issue 17's
//! reproductions): the demo never replaces a database it did not make, and
//! a reader that stops early ends a command quietly.

mod common;

use common::*;
use std::process::Stdio;

#[test]
fn demo_refuses_a_folder_holding_a_users_database() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("inkine.db");
    ok(&db, &["init"]);
    ok(&db, &player_add("Real", "Athlete", "1.9", "95", &[]));
    let e = fails(&db, &["demo", "--out", dir.path().to_str().unwrap()]);
    assert!(e.contains("was not made by `inkine demo`"), "{e}");
    let players = ok(&db, &["player", "list"]);
    assert!(
        players.contains("Real"),
        "the user's database is intact: {players}"
    );
    assert!(
        !dir.path().join("node1-hand.img").exists(),
        "nothing simulated"
    );
}

#[test]
fn a_closed_standard_output_ends_a_command_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("t.db");
    ok(&db, &["init"]);
    for n in 1..=40u8 {
        ok(&db, &["node", "add", &n.to_string()]);
    }
    for args in [
        vec!["node", "list"],
        vec!["node", "list", "--json"],
        vec!["stats"],
    ] {
        let mut child = inkine()
            .arg("--db")
            .arg(&db)
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // the reader goes away before the command prints
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(out.status.success(), "{args:?}: {:?} {stderr}", out.status);
    }
}

#[test]
fn a_good_copy_replaces_a_damaged_one_on_request_and_the_old_record_stays() {
    let dir = tempfile::tempdir().unwrap();
    let (db, session) = setup(dir.path());
    let rec = session_recording(1, 2);
    let block = inkine_protocol::BLOCK_LEN;
    let scratched = write_card(
        dir.path(),
        "scratched.img",
        &rec,
        &[(60 * block + 100, 0x5A)],
    );
    let good = write_card(dir.path(), "good.img", &rec, &[]);
    let import = |card: &std::path::Path, extra: &[&str]| {
        let mut args = vec!["import", "--session", session.as_str()];
        args.extend(extra);
        args.push(card.to_str().unwrap());
        args.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let args = import(&scratched, &[]);
    let out = ok(&db, &args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(out.contains("1 blocks lost"), "{out}");
    let before = count(&db, "RAW_GESTURE_DATA");
    // without asking, the good copy is refused, naming the earlier card once
    let args = import(&good, &[]);
    let e = fails(&db, &args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(e.contains("scratched.img"), "{e}");
    assert_eq!(count(&db, "RAW_GESTURE_DATA"), before, "nothing written");
    // asked, it replaces the damaged samples
    let args = import(&good, &["--replace"]);
    let out = ok(&db, &args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        out.contains("replaces samples of") && out.contains("scratched.img"),
        "{out}"
    );
    let (high, _, _) = rec.expected_framed();
    assert_eq!(count(&db, "RAW_GESTURE_DATA"), high, "the whole card, once");
    let imports = json(&db, &["session", "show", &session, "--json"])["imports"].clone();
    assert_eq!(
        imports.as_array().unwrap().len(),
        2,
        "the damaged import keeps its record"
    );
    assert_eq!(imports[0]["replaced_by"], imports[1]["id"], "{imports}");
}

#[test]
fn a_card_of_a_node_the_session_does_not_place_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let (db, session) = setup(dir.path());
    let card = write_card(dir.path(), "stray.img", &session_recording(7, 1), &[]);
    let out = inkine()
        .args([
            "--db",
            db.to_str().unwrap(),
            "import",
            "--session",
            &session,
        ])
        .arg(&card)
        .output()
        .unwrap();
    assert!(out.status.success());
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("node 7 is not placed in session"), "{said}");
}
