//! `inkine import`: SD cards into a session. Files decode on every core;
//! the database writes them one transaction per file.

use crate::args::ImportArgs;
use crate::output::{json, progress};
use crate::people::open;
use anyhow::Context;
use inkine_store::{FramingParams, ImportOutcome, SessionId, prepare_log};
use rayon::prelude::*;
use serde::Serialize;

/// One file's result, for `--json`.
#[derive(Debug, Serialize)]
struct FileResult {
    file: String,
    already_imported: bool,
    import_id: i64,
    gestures_framed: u64,
    gestures_new: u64,
    samples_stored: u64,
    samples_outside_gestures: u64,
    blocks_lost: u64,
}

/// `inkine import --session ID FILES...`
pub fn run(db: &std::path::Path, a: &ImportArgs) -> anyhow::Result<()> {
    let params = FramingParams {
        pre_roll_s: a.pre_roll_s,
        max_len_s: a.max_len_s,
    };
    let ok = params.pre_roll_s.is_finite()
        && params.pre_roll_s >= 0.0
        && params.max_len_s.is_finite()
        && params.max_len_s > 0.0;
    if !ok {
        anyhow::bail!("--pre-roll-s must be ≥ 0 and --max-len-s > 0");
    }
    let mut store = open(db)?;
    let session = SessionId(a.session);
    store.session(session)?;
    // Decode everything first: a bad file stops the import before anything
    // is written.
    let prepared = a
        .files
        .par_iter()
        .map(|path| {
            let log = prepare_log(path, &params)?;
            if log.account.blocks_read == 0 {
                anyhow::bail!(
                    "{}: not an inkine log: no valid block in {} bytes",
                    path.display(),
                    log.bytes
                );
            }
            Ok(log)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let total: u64 = prepared.iter().map(|p| p.rows()).sum();
    let bar = progress(total, "importing");
    let mut results = Vec::new();
    let mut done_before = 0;
    for log in &prepared {
        let outcome = store
            .commit_log(session, log, a.gesture_type, &mut |n| {
                bar.set_position(done_before + n)
            })
            .with_context(|| log.file_name.clone())?;
        done_before += log.rows();
        bar.set_position(done_before);
        results.push(match outcome {
            ImportOutcome::Imported(s) => FileResult {
                file: log.file_name.clone(),
                already_imported: false,
                import_id: s.import.0,
                gestures_framed: s.gestures_framed,
                gestures_new: s.gestures_new,
                samples_stored: s.samples_stored,
                samples_outside_gestures: log.samples_outside_gestures,
                blocks_lost: log.account.blocks_lost(),
            },
            ImportOutcome::AlreadyImported(r) => FileResult {
                file: log.file_name.clone(),
                already_imported: true,
                import_id: r.id.0,
                gestures_framed: 0,
                gestures_new: 0,
                samples_stored: 0,
                samples_outside_gestures: 0,
                blocks_lost: 0,
            },
        });
    }
    bar.finish_and_clear();
    if a.json {
        return json(&results);
    }
    for r in &results {
        if r.already_imported {
            println!(
                "{}: already imported (import {}), nothing added",
                r.file, r.import_id
            );
        } else {
            println!(
                "{}: import {}: {} gestures ({} new), {} samples stored, {} outside gestures, {} blocks lost",
                r.file,
                r.import_id,
                r.gestures_framed,
                r.gestures_new,
                r.samples_stored,
                r.samples_outside_gestures,
                r.blocks_lost
            );
        }
    }
    Ok(())
}
