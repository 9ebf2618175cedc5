//! `inkine process` against `import`, `calibrate` and `fuse` run one after
//! the other on the same simulated cards: every table the same, row for
//! row; run again, the same still; killed halfway and run again, the same
//! too; and a node without a model refused before anything is written.

mod common;

use common::*;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A database with the simulated pitcher, the models of `models` of the
/// five nodes, and a session placing them; returns (db, session id).
fn ready(dir: &Path, name: &str, cards: &Path, models: &[u8]) -> (PathBuf, String) {
    let db = dir.join(name);
    ok(&db, &["init"]);
    ok(&db, &player_add("Sim", "Pitcher", "1.85", "90", &[]));
    for n in 1..=5u8 {
        ok(&db, &["node", "add", &n.to_string()]);
    }
    for n in models {
        let model = cards.join(format!("node{n}-calibration.json"));
        let model = model.to_str().unwrap();
        ok(
            &db,
            &["node", "calibrate", &n.to_string(), "--model", model],
        );
    }
    let session = ok(&db, &session_add("1", "2026-12-14", "sim", &SIM_NODES));
    (db, session.trim().to_string())
}

/// `text` with every UTC timestamp (`YYYY-MM-DDTHH:MM:SSZ`, when a row was
/// written) replaced by `<time>`.
fn without_times(text: &str) -> String {
    let bytes = text.as_bytes();
    let is_time = |w: &[u8]| {
        w.len() == 20
            && w.iter().enumerate().all(|(i, &c)| match i {
                4 | 7 => c == b'-',
                10 => c == b'T',
                13 | 16 => c == b':',
                19 => c == b'Z',
                _ => c.is_ascii_digit(),
            })
    };
    let (mut out, mut i) = (String::new(), 0);
    while i < bytes.len() {
        if bytes.get(i..i + 20).is_some_and(is_time) {
            out.push_str("<time>");
            i += 20;
        } else {
            let c = text[i..].chars().next().unwrap_or_default();
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

/// `csv` with the runs its rows name blanked: one `process` is one run where
/// the three commands are three, and run ids differ, the results do not.
fn without_runs(csv: &str) -> String {
    let mut lines = csv.lines();
    let Some(header) = lines.next() else {
        return String::new();
    };
    let runs: Vec<usize> = header
        .split(',')
        .enumerate()
        .filter(|(_, c)| c.ends_with("RUN_ID"))
        .map(|(i, _)| i)
        .collect();
    let mut out = vec![header.to_string()];
    for line in lines {
        let cells: Vec<&str> = line
            .split(',')
            .enumerate()
            .map(|(i, c)| if runs.contains(&i) { "<run>" } else { c })
            .collect();
        out.push(cells.join(","));
    }
    out.join("\n")
}

/// Every table of `db` as `inkine export --table` writes it, without the
/// times its rows were written and the runs that wrote them (the RUN table
/// itself is left out).
fn tables(db: &Path) -> Vec<(String, String)> {
    counts(db)
        .into_iter()
        .filter(|(table, _)| table != "RUN")
        .map(|(table, _)| {
            let csv = ok(db, &["export", "--table", &table]);
            (table, without_runs(&without_times(&csv)))
        })
        .collect()
}

#[test]
fn process_writes_what_import_calibrate_and_fuse_write() {
    let dir = tempfile::tempdir().unwrap();
    let cards = dir.path().join("cards");
    let scratch = dir.path().join("scratch.db");
    let out = json(
        &scratch,
        &[
            "sim",
            "--out",
            cards.to_str().unwrap(),
            "--gestures",
            "2",
            "--no-truth",
            "--json",
        ],
    );
    let images = card_files(&out);
    assert_eq!(images.len(), 5);
    let all = [1, 2, 3, 4, 5];

    let (steps, session) = ready(dir.path(), "steps.db", &cards, &all);
    let mut import = vec!["import", "--session", &session];
    import.extend(images.iter().map(String::as_str));
    ok(&steps, &import);
    ok(&steps, &["calibrate", "--session", &session]);
    ok(&steps, &["fuse", "--session", &session]);

    let (one, session) = ready(dir.path(), "one.db", &cards, &all);
    let mut process = vec!["process", "--session", &session];
    process.extend(images.iter().map(String::as_str));
    let printed = ok(&one, &process);
    assert!(printed.contains("2 gestures fused"), "{printed}");

    let expected = tables(&steps);
    assert!(
        expected
            .iter()
            .any(|(t, csv)| t == "GESTURE_PHYSICS" && csv.lines().count() > 1000),
        "the steps fused"
    );
    let got = tables(&one);
    assert_eq!(got.len(), expected.len());
    for ((table, want), (_, have)) in expected.iter().zip(&got) {
        assert!(want == have, "{table} differs");
    }

    killed_then_rerun(dir.path(), &cards, &images, &expected);

    // again: the cards are known, the session calibrated and fused anew
    // (each gesture's statistics row replaced in place, keeping its id; the
    // session summaries under new ids)
    let again = ok(&one, &process);
    assert!(again.contains("already imported"), "{again}");
    for ((table, want), (_, have)) in expected.iter().zip(&tables(&one)) {
        if table.ends_with("METADATA") && table != "SWING_METADATA" {
            assert_eq!(want.lines().count(), have.lines().count(), "{table}");
        } else {
            assert!(want == have, "{table} differs after a second pass");
        }
    }
}

/// `process` killed while a transaction of it is open (it writes through
/// the rollback journal: the file is its alone) leaves whole transactions
/// only, and a second run completes the same tables as the steps did.
fn killed_then_rerun(dir: &Path, cards: &Path, images: &[String], expected: &[(String, String)]) {
    let (db, session) = ready(dir, "killed.db", cards, &[1, 2, 3, 4, 5]);
    let mut process = vec!["process", "--session", &session];
    process.extend(images.iter().map(String::as_str));
    let killed = kill_when(
        &db,
        &process,
        Duration::from_secs(120),
        journal_held(&db, Duration::from_millis(20)),
    );
    assert!(killed, "process finished before it could be killed");
    // the kill may land between two transactions as well as in one (the
    // killed import test in workflow.rs checks the journal left behind)

    // whole cards only: every gesture-node holds all the rows it counts
    let open = inkine_store::Store::open(&db).expect("reopen rolls the journal back");
    drop(open);
    let whole = count(&db, "GESTURE_NODE");
    let raw = count(&db, "RAW_GESTURE_DATA");
    let nodes_csv = ok(&db, &["export", "--table", "GESTURE_NODE"]);
    let high: u64 = nodes_csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse::<u64>().unwrap())
        .sum();
    assert_eq!(raw, high, "{whole} gesture-nodes, their rows whole");

    let again = ok(&db, &process);
    assert!(again.contains("2 gestures fused"), "{again}");
    for ((table, want), (_, have)) in expected.iter().zip(&tables(&db)) {
        assert!(want == have, "{table} differs after the killed run's rerun");
    }
}

#[test]
fn process_refuses_a_node_without_a_model_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    let cards = dir.path().join("cards");
    let scratch = dir.path().join("scratch.db");
    let out = sim_one_pitch(&scratch, &cards, &[]);
    let (db, session) = ready(dir.path(), "t.db", &cards, &[1, 2, 3, 4]);
    let images = card_files(&out);
    let mut args = vec!["process", "--session", &session];
    args.extend(images.iter().map(String::as_str));
    let e = fails(&db, &args);
    assert!(e.contains("node 5 has no calibration"), "{e}");
    assert_eq!(count(&db, "IMPORTED_FILE"), 0);
    assert_eq!(count(&db, "RAW_GESTURE_DATA"), 0);
}
