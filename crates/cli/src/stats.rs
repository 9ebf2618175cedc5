//! `inkine stats`: the fused statistics as stored, per gesture and per
//! session.

use crate::args::StatsArgs;
use crate::fuse::print_table;
use crate::output::{json, table};
use inkine_store::physics::SessionSegmentSummary;
use inkine_store::{
    FlagSeverity, GestureStats, QualityFlag, SessionId, SessionInput, SessionPitchSummary, Spread,
    Store,
};
use serde::Serialize;

/// One session's statistics.
#[derive(Debug, Serialize)]
pub struct SessionStats {
    /// The session.
    pub session: SessionId,
    /// Its fused gestures.
    pub gestures: Vec<GestureStats>,
    /// Its summary, once fused.
    pub summary: Option<SessionPitchSummary>,
    /// Its per-segment peaks over the fused gestures (SESSION_SEGMENT_METADATA).
    pub segments: Vec<SessionSegmentSummary>,
    /// The calibration and mounting versions it records.
    pub inputs: Vec<SessionInput>,
    /// Its plausibility flags.
    pub flags: Vec<QualityFlag>,
}

/// The stored statistics of `session`, or of every session. A session
/// whose flags say its inputs are wrong is refused (for one session asked
/// by id, an error; among all, left out with a line on stderr) unless
/// `insist`.
pub fn collect(
    store: &Store,
    session: Option<SessionId>,
    insist: bool,
) -> anyhow::Result<Vec<SessionStats>> {
    let ids = match session {
        Some(id) => vec![store.session(id)?.id],
        None => store.sessions(None)?.into_iter().map(|s| s.id).collect(),
    };
    let mut out = Vec::new();
    for id in ids {
        let flags = store.session_flags(id)?;
        let wrong: Vec<&QualityFlag> = flags
            .iter()
            .filter(|f| f.severity == FlagSeverity::InputsWrong)
            .collect();
        if !wrong.is_empty() && !insist {
            let first = wrong.first().map_or("", |f| f.message.as_str());
            let why = format!(
                "session {id}: {} flag{} say{} its inputs (calibration, mounting or node placement) are wrong, first: {first}; see `inkine session show {id}`, fix the inputs and re-run, or pass --accept-implausible",
                wrong.len(),
                if wrong.len() == 1 { "" } else { "s" },
                if wrong.len() == 1 { "s" } else { "" },
            );
            if session.is_some() {
                anyhow::bail!("{why}");
            }
            eprintln!("inkine: left out: {why}");
            continue;
        }
        out.push(SessionStats {
            session: id,
            gestures: store.pitch_stats(id)?,
            summary: store.session_summary(id)?,
            segments: store.session_segment_summary(id)?,
            inputs: store.session_inputs(id)?,
            flags,
        });
    }
    Ok(out)
}

/// Prints the per-gesture table and the session summaries, each with the
/// inputs behind it and its flags.
pub fn print(store: &Store, stats: &[SessionStats]) -> anyhow::Result<()> {
    let rows: Vec<_> = stats
        .iter()
        .flat_map(|s| {
            s.gestures
                .iter()
                .map(move |g| (s.session, g.number, g.gesture, &g.stats))
        })
        .collect();
    print_table(&rows);
    for s in stats {
        let Some(sum) = &s.summary else { continue };
        say!();
        say!("session {}: {} pitches", s.session, sum.gestures);
        say!("peaks of the 1 kHz series as fused:");
        peak_table([
            sum.max_external_rotation_rad,
            sum.peak_ir_velocity_rad_s,
            sum.peak_elbow_varus_n_m,
            sum.peak_shoulder_ir_n_m,
            sum.peak_distraction_n,
        ]);
        print_low_passed(&s.gestures);
        print_segments(&s.segments);
        say!();
        crate::provenance::print_inputs(store, s.session)?;
        crate::provenance::print_flags(store, s.session)?;
    }
    Ok(())
}

/// Mean, sd, minimum and maximum of the five pitch peaks, in that order:
/// max ER, peak IR velocity, elbow varus, shoulder IR, distraction.
fn peak_table(peaks: [Option<Spread>; 5]) {
    let deg = 1f64.to_degrees();
    let rows: Vec<Vec<String>> = [
        ("max ER, deg", deg, 1),
        ("peak IR velocity, deg/s", deg, 0),
        ("elbow varus, N·m", 1.0, 1),
        ("shoulder IR, N·m", 1.0, 1),
        ("distraction, N", 1.0, 0),
    ]
    .into_iter()
    .zip(peaks)
    .map(|((name, k, digits), x)| {
        let mut row = vec![name.to_string()];
        match x {
            Some(x) => {
                row.extend([x.mean, x.sd, x.min, x.max].map(|v| format!("{:.digits$}", v * k)))
            }
            None => row.extend(std::iter::repeat_n("-".to_string(), 4)),
        }
        row
    })
    .collect();
    table(&["", "mean", "sd", "min", "max"], &rows);
}

/// The session's peaks after a motion lab's low-pass: the figures to compare
/// with published values (which are peaks of filtered series), over each
/// gesture's stored low-passed peaks.
fn print_low_passed(gestures: &[GestureStats]) {
    let lp: Vec<_> = gestures.iter().filter_map(|g| g.stats.low_passed).collect();
    let Some(first) = lp.first() else { return };
    let of = |f: fn(&inkine_store::LowPassedPeaks) -> f64| {
        inkine_pipeline::fuse::spread(inkine_fusion::stats::Summary::of(lp.iter().map(f)))
    };
    say!();
    say!(
        "low-passed at {} Hz as motion labs report them (compare these with published values):",
        first.cutoff_hz
    );
    peak_table([
        of(|l| l.max_external_rotation_rad.value),
        of(|l| l.peak_ir_velocity_rad_s.value),
        of(|l| l.peak_elbow_varus_n_m.value),
        of(|l| l.peak_shoulder_ir_n_m.value),
        of(|l| l.peak_distraction_n.value),
    ]);
}

/// The per-segment peaks of a session: mean ± sd (min..max) of each
/// gesture's peak speed, specific force and angular rate.
fn print_segments(segments: &[SessionSegmentSummary]) {
    if segments.is_empty() {
        return;
    }
    say!();
    let cell = |x: Option<Spread>, k: f64, digits: usize| match x {
        Some(x) => format!(
            "{:.digits$} ± {:.digits$} ({:.digits$}..{:.digits$})",
            x.mean * k,
            x.sd * k,
            x.min * k,
            x.max * k
        ),
        None => "-".to_string(),
    };
    let rows: Vec<Vec<String>> = segments
        .iter()
        .map(|s| {
            vec![
                s.segment.to_string(),
                crate::output::opt(s.node),
                cell(s.peak_speed_m_s, 1.0, 1),
                cell(s.peak_acc_m_s2, 1.0, 0),
                cell(s.peak_omega_rad_s, 1f64.to_degrees(), 0),
            ]
        })
        .collect();
    table(
        &[
            "segment",
            "node",
            "peak speed, m/s",
            "peak acc, m/s²",
            "peak ω, deg/s",
        ],
        &rows,
    );
}

/// `inkine stats`
pub fn run(db: &std::path::Path, a: &StatsArgs) -> anyhow::Result<()> {
    let store = crate::people::open_read(db)?;
    let stats = collect(&store, a.session.map(SessionId), a.accept_implausible)?;
    if a.json {
        return json(&stats);
    }
    print(&store, &stats)
}
