//! Import: SD cards into a session. Files decode and frame on every core;
//! the database writes them one transaction per file.

use crate::error::{PipelineError, Result};
use inkine_protocol::BlockProblem;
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
    /// Blocks lost, by sequence number ([`inkine_protocol::LogAccount::blocks_lost`]).
    pub blocks_lost: u64,
    /// Second copies of blocks already read, dropped (nothing lost).
    pub blocks_duplicate: u64,
    /// Sectors of bytes that were neither a block nor blank.
    pub blocks_garbage: u64,
    /// The damaged regions, one line each (`byte OFFSET: PROBLEM`), when
    /// blocks were lost; duplicates are only counted, as they lose nothing.
    pub damage: Vec<String>,
    /// The earlier cards whose samples of some gesture-node it replaced.
    pub replaced: Vec<String>,
    /// What is odd about it (a node the session does not place).
    pub warnings: Vec<String>,
}

/// The longest pre-roll accepted, s: a gesture's lead-in is a second or
/// two; a minute is already far more than any rest before a pitch.
pub const MAX_PRE_ROLL_S: f64 = 60.0;

/// The longest gesture window accepted, s: one day, more than any session.
pub const MAX_GESTURE_LEN_S: f64 = 86_400.0;

/// The framing window the arguments ask for, checked.
pub fn framing_params(pre_roll_s: f64, max_len_s: f64) -> Result<FramingParams> {
    // Both become integer milliseconds added to node times: bounded here so
    // that an absurd value is refused with its range rather than saturated
    // (the ranges refuse NaN and infinities too).
    let ok = (0.0..=MAX_PRE_ROLL_S).contains(&pre_roll_s)
        && max_len_s > 0.0
        && max_len_s <= MAX_GESTURE_LEN_S;
    if !ok {
        return Err(PipelineError::Framing {
            pre_roll_s,
            max_len_s,
        });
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
        .filter(|i| !i.records_kept() && i.problem != BlockProblem::Duplicate)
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

/// How a session's cards are imported.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImportSettings {
    /// The gesture window around each marker.
    pub framing: FramingParams,
    /// What the framed gestures are.
    pub gesture_type: GestureType,
    /// Import cards that are not session recordings too (bench-rig and
    /// alignment-pose cards, cards with no gesture); without it they are
    /// refused before anything is written.
    pub all_cards: bool,
    /// Take a gesture-node from these cards where an earlier card supplied
    /// it ([`Store::commit_log_replacing`]); without it such a card fails.
    pub replace: bool,
}

impl Default for ImportSettings {
    fn default() -> Self {
        Self {
            framing: FramingParams::default(),
            gesture_type: GestureType::Pitch,
            all_cards: false,
            replace: false,
        }
    }
}

/// Refuses, naming each and why, the cards that are not a session's
/// recording ([`inkine_store::not_session_recordings`]), unless `all`.
pub fn check_cards(prepared: &[PreparedLog], all: bool) -> Result<()> {
    if all {
        return Ok(());
    }
    let refused: Vec<String> = inkine_store::not_session_recordings(prepared)
        .iter()
        .map(|(file, class)| format!("{file} ({class})"))
        .collect();
    if refused.is_empty() {
        return Ok(());
    }
    Err(PipelineError::NotSessionCards {
        total: prepared.len(),
        refused,
    })
}

/// Imports `files` into `session`: every file is decoded and framed on
/// every core first (a file that cannot be read, holds no valid block or,
/// unless `settings.all_cards`, is not a session recording stops the import
/// before anything is written), then each is written in its own
/// transaction, through the rollback journal when no other connection has
/// the file open ([`Store::alone`]). `progress` is told the sample rows
/// written so far out of the total.
pub fn import_files(
    store: &mut Store,
    session: SessionId,
    files: &[PathBuf],
    settings: &ImportSettings,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Vec<FileResult>> {
    store.session(session)?;
    let prepared = prepare_files(files, &settings.framing)?;
    check_cards(&prepared, settings.all_cards)?;
    // the cards come from memory and nothing is read back but their
    // session's gestures, on this connection: each page is written once
    store.alone(|store| commit_files(store, session, &prepared, settings, progress))
}

/// Decodes and frames every file, on every core; fails if any file cannot
/// be read or holds no valid block.
pub fn prepare_files(files: &[PathBuf], params: &FramingParams) -> Result<Vec<PreparedLog>> {
    files
        .par_iter()
        .map(|path| {
            let log = prepare_log(path, params).map_err(|source| PipelineError::Card {
                file: path.display().to_string(),
                source,
            })?;
            if log.account.blocks_read == 0 {
                return Err(PipelineError::NotALog {
                    file: path.display().to_string(),
                    bytes: log.bytes,
                });
            }
            Ok(log)
        })
        .collect()
}

/// A word on each node of a card the session does not place: its samples
/// are stored, but no fusion of the session reads them.
fn unplaced(log: &PreparedLog, placed: &[u8], session: SessionId) -> Vec<String> {
    log.account
        .nodes
        .keys()
        .filter(|n| !placed.contains(n))
        .map(|n| {
            format!(
                "node {n} is not placed in session {session}: its samples are stored, but no fusion uses them (see `inkine session add --help`)"
            )
        })
        .collect()
}

/// Writes prepared files into `session`, each in its own transaction, in
/// order; one result per file.
pub fn commit_files(
    store: &mut Store,
    session: SessionId,
    prepared: &[PreparedLog],
    settings: &ImportSettings,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Vec<FileResult>> {
    let total: u64 = prepared.iter().map(|p| p.rows()).sum();
    let placed: Vec<u8> = store
        .session(session)?
        .info
        .placement
        .nodes()
        .iter()
        .map(|&(_, n)| n)
        .collect();
    let gesture_type = settings.gesture_type;
    // the import writer checks its parents: no per-row checks in between
    store.bulk(|store| {
        let mut results = Vec::new();
        let mut done_before = 0;
        for log in prepared {
            let mut report = |n| progress(done_before + n, total);
            let outcome = if settings.replace {
                store.commit_log_replacing(session, log, gesture_type, &mut report)
            } else {
                store.commit_log(session, log, gesture_type, &mut report)
            };
            let outcome = outcome.map_err(|source| PipelineError::Card {
                file: log.file_name.clone(),
                source,
            })?;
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
                    blocks_duplicate: log.account.blocks_duplicate(),
                    blocks_garbage: log.account.blocks_garbage(),
                    damage: damage(log),
                    replaced: s.replaced,
                    warnings: unplaced(log, &placed, session),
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
                    blocks_duplicate: 0,
                    blocks_garbage: 0,
                    damage: Vec::new(),
                    replaced: Vec::new(),
                    warnings: Vec::new(),
                },
            });
        }
        Ok(results)
    })
}
