//! `inkine process`: a session's cards through import, calibrate and fuse
//! in one pass ([`inkine_pipeline::process`]), with the same tables as the
//! three commands one after the other.

use crate::args::ProcessArgs;
use crate::output::{json, progress};
use crate::people::open;
use inkine_pipeline::{FusionMode, Stage, process_session};
use inkine_store::SessionId;

/// `inkine process --session ID FILES...`
pub fn run(db: &std::path::Path, a: &ProcessArgs) -> anyhow::Result<()> {
    let i = &a.import;
    let settings = crate::import::settings(i)?;
    let mut store = open(db)?;
    let bar = progress(0, "importing");
    let mut stage = Stage::Import;
    let out = process_session(
        &mut store,
        SessionId(i.session),
        &i.files,
        &settings,
        FusionMode::from(a.mode),
        crate::provenance::choice(a.latest_calibration),
        &mut |s, done, total| {
            if s != stage {
                stage = s;
                bar.set_message("calibrating and fusing");
            }
            bar.set_length(total);
            bar.set_position(done);
        },
    )?;
    bar.finish_and_clear();
    crate::provenance::print_changes(SessionId(i.session), &out.changes);
    if i.json {
        return json(&out);
    }
    for r in &out.imports {
        crate::import::print_result(r);
    }
    for r in &out.calibrated {
        crate::calibrate::print_node_result(r);
    }
    for s in &out.fuse.skipped {
        eprintln!("inkine: gesture {} skipped: {}", s.gesture, s.reason);
    }
    say!(
        "{} gestures fused ({}), {} skipped",
        out.fuse.fused.len(),
        a.mode.as_str(),
        out.fuse.skipped.len()
    );
    let rows: Vec<_> = out
        .fuse
        .fused
        .iter()
        .map(|f| (f.session, f.number, f.gesture, &f.stats))
        .collect();
    crate::fuse::print_table(&rows);
    say!("session {}: run {}", i.session, out.run);
    crate::provenance::print_flags(&store, SessionId(i.session))?;
    Ok(())
}
