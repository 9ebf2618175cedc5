//! `inkine fuse`: every gesture with calibrated samples on all five nodes
//! through the session pipeline's fusion ([`inkine_pipeline::fuse`]), and
//! the per-gesture table, the inputs behind it and its plausibility flags.

use crate::args::{FuseArgs, FusionModeArg};
use crate::output::{json, progress, table};
use crate::people::open;
use inkine_pipeline::fuse::{FuseOutput, fuse_gestures};
use inkine_pipeline::{FusionMode, InputChoice};
use inkine_store::{GestureId, PitchStats, SessionId, Store};

/// [`fuse_gestures`] with a progress bar on a terminal; skipped gestures
/// are reported on stderr, one line each.
pub fn fuse_all(
    store: &mut Store,
    session: Option<SessionId>,
    mode: FusionModeArg,
    choice: InputChoice,
) -> anyhow::Result<FuseOutput> {
    let bar = progress(0, "fusing");
    let out = fuse_gestures(
        store,
        session,
        FusionMode::from(mode),
        choice,
        &mut |done, total| {
            bar.set_length(total);
            bar.set_position(done);
        },
    )?;
    bar.finish_and_clear();
    for s in &out.skipped {
        eprintln!("inkine: gesture {} skipped: {}", s.gesture, s.reason);
    }
    for r in &out.runs {
        crate::provenance::print_changes(r.session, &r.changes);
    }
    Ok(out)
}

/// The per-gesture joint-load table.
pub fn print_table(rows: &[(SessionId, u32, GestureId, &PitchStats)]) {
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|(session, number, gesture, s)| {
            vec![
                session.to_string(),
                number.to_string(),
                gesture.to_string(),
                s.mode.clone(),
                format!("{:.1}", s.max_external_rotation_rad.value.to_degrees()),
                format!("{:.0}", s.peak_ir_velocity_rad_s.value.to_degrees()),
                format!("{:.1}", s.peak_elbow_varus_n_m.value),
                format!("{:.1}", s.peak_shoulder_ir_n_m.value),
                format!("{:.0}", s.peak_distraction_n.value),
                format!("{:.3}", s.release_base_s),
                s.foot_plant.map_or("-".to_string(), |(_, t)| {
                    format!("{:.0}", (t - s.release_base_s) * 1e3)
                }),
            ]
        })
        .collect();
    table(
        &[
            "session",
            "pitch",
            "gesture",
            "mode",
            "max_ER_deg",
            "peak_IR_vel_deg_s",
            "elbow_varus_N_m",
            "shoulder_IR_N_m",
            "distraction_N",
            "release_s",
            "foot_plant_ms",
        ],
        &body,
    );
}

/// `inkine fuse`
pub fn run(db: &std::path::Path, a: &FuseArgs) -> anyhow::Result<()> {
    let mut store = open(db)?;
    let out = fuse_all(
        &mut store,
        a.session.map(SessionId),
        a.mode,
        crate::provenance::choice(a.latest_calibration),
    )?;
    if out.fused.is_empty() {
        anyhow::bail!(
            "nothing could be fused ({} gestures skipped)",
            out.skipped.len()
        );
    }
    if a.json {
        return json(&out);
    }
    say!(
        "{} gestures fused ({}), {} skipped",
        out.fused.len(),
        a.mode.as_str(),
        out.skipped.len()
    );
    let rows: Vec<_> = out
        .fused
        .iter()
        .map(|f| (f.session, f.number, f.gesture, &f.stats))
        .collect();
    print_table(&rows);
    for r in &out.runs {
        say!("session {}: run {}", r.session, r.run);
        crate::provenance::print_flags(&store, r.session)?;
    }
    Ok(())
}
