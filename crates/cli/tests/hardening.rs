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
