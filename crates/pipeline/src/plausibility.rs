//! Plausibility of what a run stores, as flags kept with the results: each
//! pitch's metrics and joint angles against physiological bounds
//! (`inkine_fusion::stats::plausibility`), each node's measured mounting and
//! its calibration's fit and age (`inkine_calib::quality`). A session with a
//! flag of severity [`FlagSeverity::InputsWrong`] is refused for statistics
//! unless the user insists.

use inkine_calib::procedure::Alignment;
use inkine_calib::quality::{self, Flag, Severity};
use inkine_calib::{Mounting, NodeCalibration};
use inkine_fusion::angles::JointAngles;
use inkine_fusion::stats::PitchMetrics;
use inkine_fusion::stats::plausibility::{check_joint_angles, check_pitch_metrics};
use inkine_store::{FlagSeverity, QualityFlag};

/// A library flag as the store keeps it, about `node` if given.
pub fn stored(flag: &Flag, node: Option<u8>) -> QualityFlag {
    QualityFlag {
        gesture: None,
        node,
        run: None,
        code: flag.code.to_owned(),
        severity: match flag.severity {
            Severity::Notice => FlagSeverity::Notice,
            Severity::InputsWrong => FlagSeverity::InputsWrong,
        },
        value: Some(flag.value),
        bound: Some(flag.bound),
        message: format!(
            "{}: {} ({} {u}, bound {} {u})",
            flag.subject,
            flag.message,
            short(flag.value),
            short(flag.bound),
            u = flag.unit
        ),
    }
}

fn short(x: f64) -> String {
    if x.is_finite() && x.abs() >= 100.0 {
        format!("{x:.0}")
    } else {
        format!("{x:.2}")
    }
}

/// The flags of one fused pitch: its metrics at 1 kHz and low-passed, and its
/// joint angles sampled every `dt_s`.
pub fn gesture_flags(
    raw: &PitchMetrics,
    low: Option<&PitchMetrics>,
    angles: &[JointAngles],
    dt_s: f64,
) -> Vec<QualityFlag> {
    // without a low-passed set (too short to filter), the raw values stand for both
    let mut flags = check_pitch_metrics(raw, low.unwrap_or(raw));
    flags.extend(check_joint_angles(angles, dt_s));
    flags.iter().map(|f| stored(f, None)).collect()
}

/// The flags of one node's alignment: its mounting against the nominal
/// site, the compass spread and tilt during the pose.
pub fn mounting_flags(node: u8, mounting: &Mounting, alignment: &Alignment) -> Vec<QualityFlag> {
    quality::check_alignment(&format!("node {node}"), alignment, &mounting.axis_map)
        .iter()
        .map(|f| stored(f, Some(node)))
        .collect()
}

/// The flags of one node's calibration for a session on `session_date`:
/// the fit of every channel, and its age at the session (`calibrated_at`,
/// ISO 8601). A date that cannot be read is a notice, not an error.
pub fn calibration_flags(
    cal: &NodeCalibration,
    calibrated_at: &str,
    session_date: &str,
) -> Vec<QualityFlag> {
    let mut flags = quality::check_calibration(cal);
    let what = format!("node {} calibration", cal.node);
    match quality::check_calibration_age(&what, Some(calibrated_at), session_date) {
        Ok(age) => flags.extend(age),
        Err(e) => flags.push(Flag {
            code: "calibration_date_unreadable",
            severity: Severity::Notice,
            subject: what,
            value: f64::NAN,
            bound: f64::NAN,
            unit: "days",
            sample: None,
            message: e.to_string(),
        }),
    }
    flags.iter().map(|f| stored(f, Some(cal.node))).collect()
}

/// The flags of a rig fit: each channel's slope, offset, sigma and precision.
pub fn fit_flags(node: u8, channels: &[inkine_calib::rig::ChannelFit]) -> Vec<QualityFlag> {
    channels
        .iter()
        .flat_map(|c| quality::check_channel_fit(&format!("node {node}"), c))
        .map(|f| stored(&f, Some(node)))
        .collect()
}
