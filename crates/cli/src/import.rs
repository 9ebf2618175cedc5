//! `inkine import`: SD cards into a session. Files decode on every core;
//! the database writes them one transaction per file.

use crate::args::ImportArgs;
use crate::output::{json, progress};
use crate::people::open;
use anyhow::Context;
use inkine_store::{
    FramingParams, GestureType, ImportOutcome, PreparedLog, SessionId, Store, prepare_log,
};
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;

/// One file's result, for `--json`.
#[derive(Debug, Clone, Serialize)]
pub struct FileResult {
    /// The file as given.
    pub file: String,
    /// Whether a file with the same bytes was imported before (nothing added).
    pub already_imported: bool,
    /// The import's id (the earlier one, if already imported).
    pub import_id: i64,
    /// Gestures framed in the file.
    pub gestures_framed: u64,
    /// Of them, gestures new to the session.
    pub gestures_new: u64,
    /// Sample rows written.
    pub samples_stored: u64,
    /// Samples outside every gesture (counted, not stored).
    pub samples_outside_gestures: u64,
    /// Blocks whose records were lost (damaged, blank within the log, duplicate).
    pub blocks_lost: u64,
    /// The damaged regions, one line each (`byte OFFSET: PROBLEM`), when
    /// blocks were lost.
    pub damage: Vec<String>,
}

/// The framing window the arguments ask for, checked.
pub fn framing_params(pre_roll_s: f64, max_len_s: f64) -> anyhow::Result<FramingParams> {
    let ok =
        pre_roll_s.is_finite() && pre_roll_s >= 0.0 && max_len_s.is_finite() && max_len_s > 0.0;
    if !ok {
        anyhow::bail!("--pre-roll-s must be ≥ 0 and --max-len-s > 0");
    }
    Ok(FramingParams {
        pre_roll_s,
        max_len_s,
    })
}

/// The damaged regions of a log that lost records, one line each.
fn damage(log: &PreparedLog) -> Vec<String> {
    log.account
        .issues
        .iter()
        .filter(|i| !i.records_kept())
        .map(|i| {
            format!(
                "bytes {}..{}: {}",
                i.offset,
                i.offset + i.len,
                i.problem.name()
            )
        })
        .collect()
}

/// Imports `files` into `session`: every file is decoded and framed on
/// every core first (a file that cannot be read, or holds no valid block,
/// stops the import before anything is written), then each is written in
/// its own transaction, through the rollback journal when no other
/// connection has the file open ([`Store::alone`]). `progress` is told the
/// sample rows written so far out of the total.
pub fn import_files(
    store: &mut Store,
    session: SessionId,
    files: &[PathBuf],
    params: &FramingParams,
    gesture_type: GestureType,
    progress: &mut dyn FnMut(u64, u64),
) -> anyhow::Result<Vec<FileResult>> {
    store.session(session)?;
    let prepared = prepare_files(files, params)?;
    // the cards come from memory and nothing is read back but their
    // session's gestures, on this connection: each page is written once
    store.alone(|store| commit_files(store, session, &prepared, gesture_type, progress))
}

/// Decodes and frames every file, on every core; fails if any file cannot
/// be read or holds no valid block.
pub fn prepare_files(
    files: &[PathBuf],
    params: &FramingParams,
) -> anyhow::Result<Vec<PreparedLog>> {
    files
        .par_iter()
        .map(|path| {
            let log = prepare_log(path, params)?;
            if log.account.blocks_read == 0 {
                anyhow::bail!(
                    "{}: not an inkine log: no valid block in {} bytes",
                    path.display(),
                    log.bytes
                );
            }
            Ok(log)
        })
        .collect()
}

/// Writes prepared files into `session`, each in its own transaction, in
/// order; one result per file.
pub fn commit_files(
    store: &mut Store,
    session: SessionId,
    prepared: &[PreparedLog],
    gesture_type: GestureType,
    progress: &mut dyn FnMut(u64, u64),
) -> anyhow::Result<Vec<FileResult>> {
    let total: u64 = prepared.iter().map(|p| p.rows()).sum();
    // the import writer checks its parents: no per-row checks in between
    store.bulk(|store| {
        let mut results = Vec::new();
        let mut done_before = 0;
        for log in prepared {
            let outcome = store
                .commit_log(session, log, gesture_type, &mut |n| {
                    progress(done_before + n, total)
                })
                .with_context(|| log.file_name.clone())?;
            done_before += log.rows();
            progress(done_before, total);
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
                    damage: damage(log),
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
                    damage: Vec::new(),
                },
            });
        }
        Ok(results)
    })
}

/// Damaged regions listed per file before the rest are only counted.
const MAX_DAMAGE_LINES: usize = 5;

/// `inkine import --session ID FILES...`
pub fn run(db: &std::path::Path, a: &ImportArgs) -> anyhow::Result<()> {
    let params = framing_params(a.pre_roll_s, a.max_len_s)?;
    let mut store = open(db)?;
    let bar = progress(0, "importing");
    // as `import_files`, with the cards checked between decoding and writing
    let session = SessionId(a.session);
    store.session(session)?;
    let prepared = prepare_files(&a.files, &params)?;
    if !a.all {
        refuse_non_sessions(&prepared)?;
    }
    let results = store.alone(|store| {
        commit_files(
            store,
            session,
            &prepared,
            a.gesture_type,
            &mut |done, total| {
                bar.set_length(total);
                bar.set_position(done);
            },
        )
    })?;
    bar.finish_and_clear();
    if a.json {
        return json(&results);
    }
    for r in &results {
        print_result(r);
    }
    Ok(())
}

/// Refuses, naming each and why, the cards that are not a session's recording
/// ([`inkine_store::not_session_recordings`]); `--all` skips this.
pub(crate) fn refuse_non_sessions(prepared: &[PreparedLog]) -> anyhow::Result<()> {
    let refused = inkine_store::not_session_recordings(prepared);
    if refused.is_empty() {
        return Ok(());
    }
    let each: Vec<String> = refused
        .iter()
        .map(|(file, class)| format!("{file} ({class})"))
        .collect();
    anyhow::bail!(
        "{} of {} cards are not session recordings, nothing imported (--all imports them anyway): {}",
        refused.len(),
        prepared.len(),
        each.join("; ")
    )
}

/// One file's import, as the text output shows it.
pub(crate) fn print_result(r: &FileResult) {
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
        // the damage, where it is: kept short for a badly damaged card
        for d in r.damage.iter().take(MAX_DAMAGE_LINES) {
            println!("  {}: lost {d}", r.file);
        }
        if r.damage.len() > MAX_DAMAGE_LINES {
            println!(
                "  {}: ... and {} more damaged regions (see `inkine log inspect --issues`)",
                r.file,
                r.damage.len() - MAX_DAMAGE_LINES
            );
        }
    }
}
