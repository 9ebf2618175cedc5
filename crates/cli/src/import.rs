//! `inkine import`: SD cards into a session, through the session
//! pipeline's import ([`inkine_pipeline::import`]).

use crate::args::ImportArgs;
use crate::output::{json, progress};
use crate::people::open;
use inkine_pipeline::{FileResult, ImportSettings, framing_params, import_files};
use inkine_store::SessionId;

/// Damaged regions listed per file before the rest are only counted.
const MAX_DAMAGE_LINES: usize = 5;

/// The import settings the arguments ask for, checked.
pub fn settings(a: &ImportArgs) -> anyhow::Result<ImportSettings> {
    Ok(ImportSettings {
        framing: framing_params(a.pre_roll_s, a.max_len_s)?,
        gesture_type: a.gesture_type,
        all_cards: a.all,
        replace: a.replace,
    })
}

/// `inkine import --session ID FILES...`
pub fn run(db: &std::path::Path, a: &ImportArgs) -> anyhow::Result<()> {
    let settings = settings(a)?;
    let mut store = open(db)?;
    let bar = progress(0, "importing");
    let results = import_files(
        &mut store,
        SessionId(a.session),
        &a.files,
        &settings,
        &mut |done, total| {
            bar.set_length(total);
            bar.set_position(done);
        },
    )?;
    bar.finish_and_clear();
    if a.json {
        return json(&results);
    }
    for r in &results {
        print_result(r);
    }
    Ok(())
}

/// One file's import, as the text output shows it.
pub(crate) fn print_result(r: &FileResult) {
    if r.already_imported {
        say!(
            "{}: already imported (import {}), nothing added",
            r.file,
            r.import_id
        );
    } else {
        say!(
            "{}: import {}: {} gestures ({} new), {} samples stored, {} outside gestures, {} blocks lost",
            r.file,
            r.import_id,
            r.gestures_framed,
            r.gestures_new,
            r.samples_stored,
            r.samples_outside_gestures,
            r.blocks_lost
        );
        for old in &r.replaced {
            say!("  {}: replaces samples of {old}", r.file);
        }
        for w in &r.warnings {
            eprintln!("inkine: {}: {w}", r.file);
        }
        // only when there are any, so that a clean card's line stays one line
        if r.blocks_duplicate > 0 || r.blocks_garbage > 0 {
            say!(
                "  {}: {} duplicate blocks dropped (nothing lost), {} sectors of damaged or foreign data",
                r.file,
                r.blocks_duplicate,
                r.blocks_garbage
            );
        }
        // the damage, where it is: kept short for a badly damaged card
        for d in r.damage.iter().take(MAX_DAMAGE_LINES) {
            say!("  {}: lost {d}", r.file);
        }
        if r.damage.len() > MAX_DAMAGE_LINES {
            say!(
                "  {}: ... and {} more damaged regions (see `inkine log inspect --issues`)",
                r.file,
                r.damage.len() - MAX_DAMAGE_LINES
            );
        }
    }
}
