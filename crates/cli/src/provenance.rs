//! What the command line says about the inputs behind the numbers: the
//! calibration and mounting versions a session uses, the run that made its
//! results, the changes a run made to the session's record, and the
//! plausibility flags.

use crate::output::table;
use inkine_pipeline::{InputChange, InputChoice};
use inkine_store::{FlagSeverity, QualityFlag, SessionId, SourceFile, Store};
use sha2::{Digest, Sha256};
use std::path::Path;

/// The inputs a run asks for: the session's recorded ones unless told.
pub fn choice(latest: bool) -> InputChoice {
    if latest {
        InputChoice::Latest
    } else {
        InputChoice::Recorded
    }
}

/// A file an input is made from, with the SHA-256 of the bytes the command
/// read from it (hashed where they were read, not read again).
pub fn source_file(path: &Path, bytes: &[u8]) -> SourceFile {
    SourceFile {
        file: path.display().to_string(),
        sha256: hex::encode(Sha256::digest(bytes)),
    }
}

/// Tells, on stderr, what a run changed in the session's recorded inputs.
pub fn print_changes(session: SessionId, changes: &[InputChange]) {
    for c in changes {
        match c.from {
            None => eprintln!(
                "inkine: session {session} records node {}'s calibration version {}",
                c.node, c.to
            ),
            Some(from) => eprintln!(
                "inkine: session {session}: node {} now uses calibration version {} (was {from})",
                c.node, c.to
            ),
        }
    }
}

/// The flags, one line each, worst first.
pub fn print_flag_list(flags: &[QualityFlag]) {
    let mut sorted: Vec<&QualityFlag> = flags.iter().collect();
    sorted.sort_by_key(|f| f.severity != FlagSeverity::InputsWrong);
    for f in sorted {
        let about = match (f.gesture, f.node) {
            (Some(g), _) => format!("gesture {g}"),
            (None, Some(n)) => format!("node {n}"),
            (None, None) => "session".into(),
        };
        let tag = match f.severity {
            FlagSeverity::InputsWrong => "IMPLAUSIBLE",
            FlagSeverity::Notice => "notice",
        };
        say!("  {tag}: {about}: {} [{}]", f.message, f.code);
    }
}

/// The session's stored flags, and whether they say its inputs are wrong.
pub fn print_flags(store: &Store, session: SessionId) -> anyhow::Result<bool> {
    let flags = store.session_flags(session)?;
    if flags.is_empty() {
        return Ok(false);
    }
    let wrong = flags
        .iter()
        .filter(|f| f.severity == FlagSeverity::InputsWrong)
        .count();
    say!(
        "session {session}: {} flag{} ({wrong} saying the inputs are wrong)",
        flags.len(),
        if flags.len() == 1 { "" } else { "s" }
    );
    print_flag_list(&flags);
    Ok(wrong > 0)
}

/// The inputs behind a session's numbers: its recorded versions per node,
/// and the runs its stored results come from.
pub fn print_inputs(store: &Store, session: SessionId) -> anyhow::Result<()> {
    let inputs = store.session_inputs(session)?;
    let mut rows = Vec::new();
    for i in &inputs {
        let calibration = match i.calibration {
            Some(id) => {
                let v = store.calibration_version(id)?;
                format!("v{id} {} ({})", v.created_at, v.source.how)
            }
            None => "not recorded".into(),
        };
        let mounting = match i.mounting {
            Some(id) => {
                let v = store.mounting_version(id)?;
                format!("v{id} {} ({})", v.created_at, v.source.how)
            }
            None => "the calibration's".into(),
        };
        rows.push(vec![i.node.to_string(), calibration, mounting]);
    }
    if rows.is_empty() {
        say!("session {session}: no inputs recorded yet");
    } else {
        say!("session {session}: inputs");
        table(&["node", "calibration", "mounting"], &rows);
    }
    for (run, gestures) in store.result_runs(session)? {
        let Some(run) = run else {
            say!("  {gestures} gesture results of no recorded run");
            continue;
        };
        let r = store.run(run)?;
        if !r.known {
            say!(
                "  run {run}: {gestures} gesture results stored before inkine recorded provenance (inputs unknown)"
            );
            continue;
        }
        let used: Vec<String> = r
            .run
            .inputs
            .iter()
            .map(|i| match i.mounting {
                Some(m) => format!("node {} cal v{} mount v{m}", i.node, i.calibration),
                None => format!("node {} cal v{}", i.node, i.calibration),
            })
            .collect();
        say!(
            "  run {run} ({}, {}, {}): {gestures} gesture results; {}",
            r.run.kind,
            r.run.mode.as_deref().unwrap_or("-"),
            r.run.software_version,
            used.join(", ")
        );
    }
    Ok(())
}
