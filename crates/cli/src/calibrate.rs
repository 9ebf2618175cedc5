//! `inkine node calibrate` and `inkine calibrate`: storing a node's
//! calibration model as a new version (known, or fitted from rig
//! recordings in [`rig`], which also holds `session align`), and turning a
//! session's raw gesture samples into calibrated SI samples through the
//! session pipeline ([`inkine_pipeline::calibrate`]).

pub mod rig;

use crate::args::{CalibrateArgs, NodeCalibrateArgs};
use crate::output::{json, progress};
use crate::people::open;
use anyhow::Context;
use inkine_calib::NodeCalibration;
use inkine_pipeline::{NodeResult, calibrate_session, store_model};
use inkine_store::{SessionId, Source};

/// `inkine node calibrate ID --model FILE` (or `--rig SHEET...`)
pub fn node(db: &std::path::Path, a: &NodeCalibrateArgs) -> anyhow::Result<()> {
    let Some(model) = &a.model else {
        return rig::node(db, a);
    };
    let name = model.display().to_string();
    let text = std::fs::read_to_string(model).with_context(|| name.clone())?;
    let mut cal: NodeCalibration =
        serde_json::from_str(&text).with_context(|| format!("{name}: not a node calibration"))?;
    if cal.node != a.id {
        anyhow::bail!(
            "{name}: the model is for node {}, not node {}",
            cal.node,
            a.id
        );
    }
    if let Some(rev) = a.hw_rev {
        cal.hardware_revision = rev;
    }
    let mut store = open(db)?;
    let source = Source {
        how: "model file".into(),
        files: vec![crate::provenance::source_file(model, text.as_bytes())],
    };
    // the message names the file the model came from as well as the node
    let id = store_model(&mut store, &cal, &source).with_context(|| name.clone())?;
    if a.json {
        return json(&cal);
    }
    say!("node {}: calibration stored (version {id})", cal.node);
    Ok(())
}

/// `inkine calibrate --session ID`
pub fn run(db: &std::path::Path, a: &CalibrateArgs) -> anyhow::Result<()> {
    let mut store = open(db)?;
    let session = SessionId(a.session);
    let bar = progress(0, "calibrating");
    let out = calibrate_session(
        &mut store,
        session,
        crate::provenance::choice(a.latest_calibration),
        &mut |done, total| {
            bar.set_length(total);
            bar.set_position(done);
        },
    )?;
    bar.finish_and_clear();
    let gestures = store.gestures(session)?;
    crate::provenance::print_changes(session, &out.changes);
    if a.json {
        return json(&out);
    }
    say!(
        "session {}: {} gestures calibrated (run {})",
        session,
        gestures.len(),
        out.run
    );
    for r in &out.nodes {
        print_node_result(r);
    }
    Ok(())
}

/// One node's calibration, as the text output shows it.
pub(crate) fn print_node_result(r: &NodeResult) {
    say!(
        "  node {}: {} gestures, {} samples at 1 kHz ({} with a saturated axis), {} low-range samples",
        r.node,
        r.gestures,
        r.stream_samples,
        r.saturated_samples,
        r.low_samples
    );
}
