//! Whether a pitch's metrics and a gesture's joint angles are physiologically possible:
//! the plausibility flags of issue #16. A session fused with the wrong nodes'
//! calibration printed 630° of external rotation and 31 699 °/s of internal-rotation
//! velocity as ordinary rows; these checks say so.
//!
//! Flags are [`inkine_calib::quality::Flag`]s (one type for calibration quality and
//! plausibility): a [`Severity::Notice`] is outside the published envelope of pitchers
//! but possible, a [`Severity::InputsWrong`] is beyond what a human joint does, so the
//! calibration, mounting or node placement must be wrong; [`inputs_wrong`] tells the
//! caller to refuse the session's statistics.
//!
//! # The bounds
//!
//! | metric | checked on | notice above | inputs wrong above |
//! |---|---|---|---|
//! | max shoulder external rotation | 1 kHz | [`MAX_ER_NOTICE_DEG`] 200° (below [`MAX_ER_LOW_NOTICE_DEG`] 120°) | [`MAX_ER_LIMIT_DEG`] 230° |
//! | peak internal-rotation velocity | 20 Hz | [`IR_VELOCITY_NOTICE_DEG_S`] 10 000 °/s | [`IR_VELOCITY_LIMIT_DEG_S`] 12 000 °/s |
//! | peak internal-rotation velocity | 1 kHz | — | [`IR_VELOCITY_RAW_LIMIT_DEG_S`] 20 000 °/s |
//! | peak elbow varus moment | 20 Hz | [`ELBOW_VARUS_NOTICE_N_M`] 150 N·m | [`ELBOW_VARUS_LIMIT_N_M`] 250 N·m |
//! | peak shoulder IR moment | 20 Hz | [`SHOULDER_IR_NOTICE_N_M`] 150 N·m | [`SHOULDER_IR_LIMIT_N_M`] 250 N·m |
//! | peak elbow varus / shoulder IR moment | 1 kHz | — | [`RAW_MOMENT_LIMIT_N_M`] 500 N·m |
//! | peak shoulder distraction force | 20 Hz | [`DISTRACTION_NOTICE_N`] 1 800 N | [`DISTRACTION_LIMIT_N`] 3 000 N |
//! | peak shoulder distraction force | 1 kHz | — | [`DISTRACTION_RAW_LIMIT_N`] 6 000 N |
//!
//! "20 Hz" is [`super::pitch_metrics_low_passed`] at [`super::LAB_LOW_PASS_HZ`], what
//! the literature's envelopes are peaks of; the raw 1 kHz peaks of the short
//! arm-acceleration phase are about twice those for the moments and 1.6 times for the
//! IR velocity, so the raw values get only a hard bound, at about that factor over the
//! low-passed one, and no notice. The external rotation is an angle, barely changed by
//! the filter, and is checked as fused.
//!
//! Joint angles ([`check_joint_angles`]) are checked against [`JOINT_RANGES`]: outside a
//! range for at least [`MIN_EXCURSION_S`] (50 ms) continuously is a notice, outside it by
//! more than [`ANGLE_MARGIN_DEG`] (30°) for as long means the inputs are wrong. Briefer
//! excursions (a filter transient, a gimbal-lock sample) raise nothing.

use inkine_calib::quality::not_finite;
pub use inkine_calib::quality::{Flag, Severity, inputs_wrong};

use super::{ER_DEFINED_ABDUCTION_RAD, PitchMetrics};
use crate::angles::JointAngles;

/// Max external rotation above this is a notice, °.
///
/// Published maxima of the clinical external rotation (humerus in thorax, scapular
/// motion included) in pitchers are about 165–185° with SDs near 10° across youth to
/// professional levels (Fleisig et al. 1999, J Biomech 32; Fleisig et al. 2006); 200° is
/// two SDs beyond the largest means.
pub const MAX_ER_NOTICE_DEG: f64 = 200.0;

/// Max external rotation below this is a notice, °: a pitch thrown with less layback
/// than any published group (means minus several SDs), a soft toss or a node off its
/// segment.
pub const MAX_ER_LOW_NOTICE_DEG: f64 = 120.0;

/// Max external rotation above this means the inputs are wrong, °.
///
/// The maximum is glenohumeral external rotation (about 130–150° in pitchers' throwing
/// shoulders) plus scapular tilt and rotation (20–30°); 230° is 30° beyond the most lax
/// reported, and values like the 630° of a wrong calibration are whole turns off.
pub const MAX_ER_LIMIT_DEG: f64 = 230.0;

/// Peak internal-rotation velocity (20 Hz) above this is a notice, °/s.
///
/// Published peaks are about 6 000–9 000 °/s (Dillman et al. 1993; Fleisig et al. 1999
/// report about 7 000–7 600 °/s at high-school to professional level), the fastest
/// rotation of any human joint; 10 000 °/s is beyond the published envelope.
pub const IR_VELOCITY_NOTICE_DEG_S: f64 = 10_000.0;

/// Peak internal-rotation velocity (20 Hz) above this means the inputs are wrong, °/s:
/// no human shoulder has been measured near it.
pub const IR_VELOCITY_LIMIT_DEG_S: f64 = 12_000.0;

/// Peak internal-rotation velocity at 1 kHz above this means the inputs are wrong, °/s:
/// [`IR_VELOCITY_LIMIT_DEG_S`] times the 1.6 by which the raw peak exceeds the
/// low-passed one, rounded up.
pub const IR_VELOCITY_RAW_LIMIT_DEG_S: f64 = 20_000.0;

/// Peak elbow varus moment (20 Hz) above this is a notice, N·m.
///
/// Published peaks are about 60–120 N·m (Fleisig et al. 1995, Am J Sports Med 23: 64 N·m
/// in adult pitchers; later studies of professionals near 100 N·m; the 111 ± 20 N·m
/// [`super::LAB_LOW_PASS_HZ`] cites); 150 N·m is beyond the envelope.
pub const ELBOW_VARUS_NOTICE_N_M: f64 = 150.0;

/// Peak elbow varus moment (20 Hz) above this means the inputs are wrong, N·m: more than
/// twice the published peaks, beyond what the forearm's mass and the ball can demand at
/// a human arm's speeds.
pub const ELBOW_VARUS_LIMIT_N_M: f64 = 250.0;

/// Peak shoulder internal-rotation moment (20 Hz) above this is a notice, N·m.
///
/// Near maximum external rotation the shoulder's IR moment and the elbow's varus moment
/// both resist the forearm's lag and are of the same size: published peaks 40–110 N·m
/// (Fleisig et al. 1995: 67 N·m).
pub const SHOULDER_IR_NOTICE_N_M: f64 = 150.0;

/// Peak shoulder internal-rotation moment (20 Hz) above this means the inputs are wrong,
/// N·m, for the reason of [`ELBOW_VARUS_LIMIT_N_M`].
pub const SHOULDER_IR_LIMIT_N_M: f64 = 250.0;

/// Peak elbow varus or shoulder IR moment at 1 kHz above this means the inputs are
/// wrong, N·m: twice the low-passed limit, the factor by which raw moment peaks exceed
/// the low-passed ones (a simulated pitch: 228 N·m raw, 107 N·m at 20 Hz).
pub const RAW_MOMENT_LIMIT_N_M: f64 = 500.0;

/// Peak shoulder distraction force (20 Hz) above this is a notice, N.
///
/// Published peaks are about 700–1 300 N, 80–120 % of body weight (Fleisig et al. 1995:
/// about 1 090 N); 1 800 N is 150 % of the body weight of a 120 kg pitcher.
pub const DISTRACTION_NOTICE_N: f64 = 1_800.0;

/// Peak shoulder distraction force (20 Hz) above this means the inputs are wrong, N:
/// about three times the body weight of a heavy pitcher, well beyond what the shoulder's
/// capsule and cuff can hold.
pub const DISTRACTION_LIMIT_N: f64 = 3_000.0;

/// Peak shoulder distraction force at 1 kHz above this means the inputs are wrong, N:
/// twice the low-passed limit, the ratio assumed for the moments.
pub const DISTRACTION_RAW_LIMIT_N: f64 = 6_000.0;

/// A joint angle must stay out of its range at least this long to be flagged, s.
///
/// 50 ms is a sixth of a pitch's arm-cocking phase: longer than any filter transient or
/// a few samples near gimbal lock, shorter than a real held posture.
pub const MIN_EXCURSION_S: f64 = 0.050;

/// Beyond a [`JOINT_RANGES`] range by more than this (for [`MIN_EXCURSION_S`]) means the
/// inputs are wrong, °: the ranges are the outer ends of normal motion, and 30° past
/// them is more than a lax joint or a tissue artefact gives.
pub const ANGLE_MARGIN_DEG: f64 = 30.0;

/// The anatomical range of one angle of [`JointAngles`], in its convention (right arm;
/// a left arm is mirrored by [`crate::angles`]).
#[derive(Debug, Clone, Copy)]
pub struct JointRange {
    /// What the angle is, for people.
    pub name: &'static str,
    /// Lowest normal value, °.
    pub min_deg: f64,
    /// Highest normal value, °.
    pub max_deg: f64,
    /// The flag code outside the range ([`Severity::Notice`]).
    pub unusual_code: &'static str,
    /// The flag code beyond the margin ([`Severity::InputsWrong`]).
    pub implausible_code: &'static str,
    angle_rad: fn(&JointAngles) -> f64,
    /// Whether the angle is defined only with the arm abducted 30–150° (the rotation
    /// about the humerus and the horizontal angle are not near the gimbal poles).
    needs_abducted_arm: bool,
}

/// The anatomical ranges, from normal range-of-motion tables (AAOS; Norkin & White)
/// widened where pitching goes beyond them, and the ragdoll's ranges
/// ([`crate::skeleton::JointLimits::defaults`]) where those are in the same
/// convention. The simulator's pitch, swing and arm roll stay inside every one.
///
/// - trunk (chest in waist, Z–X′–Y″): flexion (negative is forward here) 80° forward
///   plus pitching's lean, 30° back; lateral bend 35°, +5°; axial rotation 45° plus the
///   hip-to-shoulder separation of pitching (up to 60°);
/// - shoulder external rotation (clinical, arm abducted): 90° of internal rotation to
///   the 200° of [`MAX_ER_NOTICE_DEG`]; horizontal abduction (clinical, + backward) 45°
///   back plus scapular retraction (60°), 135° across the body;
/// - elbow flexion 0–150° with 10° of hyperextension and 10° of soft-tissue
///   compression; carrying angle 5–15° of valgus, widened to −15–35°; pronation and
///   supination 80° each, the ragdoll's ±90°;
/// - wrist flexion 80° and extension 70°, the ragdoll's ±90°; radial 20° and ulnar 30°
///   deviation, ±35°; axial rotation of the hand on the forearm (carpal, a few degrees)
///   ±25°.
pub const JOINT_RANGES: [JointRange; 12] = [
    JointRange {
        name: "trunk flexion",
        min_deg: -90.0,
        max_deg: 40.0,
        unusual_code: "trunk_flexion_unusual",
        implausible_code: "trunk_flexion_implausible",
        angle_rad: |a| a.trunk_zxy_rad[0],
        needs_abducted_arm: false,
    },
    JointRange {
        name: "trunk lateral bend",
        min_deg: -40.0,
        max_deg: 40.0,
        unusual_code: "trunk_lateral_bend_unusual",
        implausible_code: "trunk_lateral_bend_implausible",
        angle_rad: |a| a.trunk_zxy_rad[1],
        needs_abducted_arm: false,
    },
    JointRange {
        name: "trunk axial rotation",
        min_deg: -60.0,
        max_deg: 60.0,
        unusual_code: "trunk_rotation_unusual",
        implausible_code: "trunk_rotation_implausible",
        angle_rad: |a| a.trunk_zxy_rad[2],
        needs_abducted_arm: false,
    },
    JointRange {
        name: "shoulder external rotation",
        min_deg: -90.0,
        max_deg: MAX_ER_NOTICE_DEG,
        unusual_code: "shoulder_external_rotation_unusual",
        implausible_code: "shoulder_external_rotation_implausible",
        angle_rad: |a| a.shoulder_external_rotation_rad,
        needs_abducted_arm: true,
    },
    JointRange {
        name: "shoulder horizontal abduction",
        min_deg: -135.0,
        max_deg: 60.0,
        unusual_code: "shoulder_horizontal_abduction_unusual",
        implausible_code: "shoulder_horizontal_abduction_implausible",
        angle_rad: |a| a.shoulder_horizontal_abduction_rad,
        needs_abducted_arm: true,
    },
    JointRange {
        name: "elbow flexion",
        min_deg: -10.0,
        max_deg: 160.0,
        unusual_code: "elbow_flexion_unusual",
        implausible_code: "elbow_flexion_implausible",
        angle_rad: |a| a.elbow_flexion_rad,
        needs_abducted_arm: false,
    },
    JointRange {
        name: "elbow carrying angle",
        min_deg: -15.0,
        max_deg: 35.0,
        unusual_code: "elbow_carrying_unusual",
        implausible_code: "elbow_carrying_implausible",
        angle_rad: |a| a.elbow_zxy_rad[1],
        needs_abducted_arm: false,
    },
    JointRange {
        name: "forearm pronation",
        min_deg: -90.0,
        max_deg: 90.0,
        unusual_code: "forearm_pronation_unusual",
        implausible_code: "forearm_pronation_implausible",
        angle_rad: |a| a.elbow_zxy_rad[2],
        needs_abducted_arm: false,
    },
    JointRange {
        name: "wrist flexion",
        min_deg: -90.0,
        max_deg: 90.0,
        unusual_code: "wrist_flexion_unusual",
        implausible_code: "wrist_flexion_implausible",
        angle_rad: |a| a.wrist_zxy_rad[0],
        needs_abducted_arm: false,
    },
    JointRange {
        name: "wrist deviation",
        min_deg: -35.0,
        max_deg: 35.0,
        unusual_code: "wrist_deviation_unusual",
        implausible_code: "wrist_deviation_implausible",
        angle_rad: |a| a.wrist_zxy_rad[1],
        needs_abducted_arm: false,
    },
    JointRange {
        name: "wrist axial rotation",
        min_deg: -25.0,
        max_deg: 25.0,
        unusual_code: "wrist_rotation_unusual",
        implausible_code: "wrist_rotation_implausible",
        angle_rad: |a| a.wrist_zxy_rad[2],
        needs_abducted_arm: false,
    },
    // Abduction is an angle between two axes, in [0°, 180°] by construction: only a
    // non-finite value can be wrong, and that is caught for every field.
    JointRange {
        name: "shoulder abduction",
        min_deg: 0.0,
        max_deg: 180.0,
        unusual_code: "shoulder_abduction_unusual",
        implausible_code: "shoulder_abduction_implausible",
        angle_rad: |a| a.shoulder_abduction_rad,
        needs_abducted_arm: false,
    },
];

/// One metric's bounds; `None` where the metric has no such bound.
struct MetricBounds {
    name: &'static str,
    unit: &'static str,
    /// From the metric's SI value to `unit`.
    to_unit: f64,
    notice_above: Option<f64>,
    limit: f64,
    raw_limit: Option<f64>,
    unusual_code: &'static str,
    implausible_code: &'static str,
    raw_implausible_code: &'static str,
    not_finite_code: &'static str,
    /// The metric's (peak, sample).
    peak: fn(&PitchMetrics) -> (f64, usize),
}

const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;

const PITCH_BOUNDS: [MetricBounds; 4] = [
    MetricBounds {
        name: "peak internal-rotation velocity",
        unit: "°/s",
        to_unit: DEG_PER_RAD,
        notice_above: Some(IR_VELOCITY_NOTICE_DEG_S),
        limit: IR_VELOCITY_LIMIT_DEG_S,
        raw_limit: Some(IR_VELOCITY_RAW_LIMIT_DEG_S),
        unusual_code: "ir_velocity_unusual",
        implausible_code: "ir_velocity_implausible",
        raw_implausible_code: "ir_velocity_raw_implausible",
        not_finite_code: "ir_velocity_not_finite",
        peak: |m| m.peak_internal_rotation_velocity_rad_s,
    },
    MetricBounds {
        name: "peak elbow varus moment",
        unit: "N·m",
        to_unit: 1.0,
        notice_above: Some(ELBOW_VARUS_NOTICE_N_M),
        limit: ELBOW_VARUS_LIMIT_N_M,
        raw_limit: Some(RAW_MOMENT_LIMIT_N_M),
        unusual_code: "elbow_varus_unusual",
        implausible_code: "elbow_varus_implausible",
        raw_implausible_code: "elbow_varus_raw_implausible",
        not_finite_code: "elbow_varus_not_finite",
        peak: |m| m.peak_elbow_varus_n_m,
    },
    MetricBounds {
        name: "peak shoulder internal-rotation moment",
        unit: "N·m",
        to_unit: 1.0,
        notice_above: Some(SHOULDER_IR_NOTICE_N_M),
        limit: SHOULDER_IR_LIMIT_N_M,
        raw_limit: Some(RAW_MOMENT_LIMIT_N_M),
        unusual_code: "shoulder_ir_moment_unusual",
        implausible_code: "shoulder_ir_moment_implausible",
        raw_implausible_code: "shoulder_ir_moment_raw_implausible",
        not_finite_code: "shoulder_ir_moment_not_finite",
        peak: |m| m.peak_shoulder_internal_rotation_n_m,
    },
    MetricBounds {
        name: "peak shoulder distraction force",
        unit: "N",
        to_unit: 1.0,
        notice_above: Some(DISTRACTION_NOTICE_N),
        limit: DISTRACTION_LIMIT_N,
        raw_limit: Some(DISTRACTION_RAW_LIMIT_N),
        unusual_code: "shoulder_distraction_unusual",
        implausible_code: "shoulder_distraction_implausible",
        raw_implausible_code: "shoulder_distraction_raw_implausible",
        not_finite_code: "shoulder_distraction_not_finite",
        peak: |m| m.peak_shoulder_distraction_n,
    },
];

#[allow(clippy::too_many_arguments)]
fn bound_flag(
    code: &'static str,
    severity: Severity,
    subject: String,
    value: f64,
    bound: f64,
    unit: &'static str,
    sample: usize,
    meaning: &str,
) -> Flag {
    Flag {
        code,
        severity,
        message: format!("{value:.1} {unit} is beyond {bound} {unit}: {meaning}"),
        subject,
        value,
        bound,
        unit,
        sample: Some(sample),
    }
}

const WRONG: &str = "no human joint does this, so the calibration, mounting or node placement \
                     must be wrong";
const UNUSUAL: &str = "outside the published envelope of pitchers; possible, worth a look";

/// The flags of one pitch: `raw` from [`super::pitch_metrics`], `low_passed` from
/// [`super::pitch_metrics_low_passed`] at [`super::LAB_LOW_PASS_HZ`] (the bounds on
/// the low-passed values assume that cut-off). See the module docs for the bounds. A
/// raw value beyond its hard bound is not flagged again when the low-passed one already
/// is. Flags carry the sample of the peak.
pub fn check_pitch_metrics(raw: &PitchMetrics, low_passed: &PitchMetrics) -> Vec<Flag> {
    let mut flags = Vec::new();
    let (er_rad, er_at) = raw.max_external_rotation_rad;
    let er_deg = er_rad * DEG_PER_RAD;
    let er_name = "max external rotation (1 kHz)".to_owned();
    if !er_deg.is_finite() {
        let mut f = not_finite("max_er_not_finite", &er_name, er_deg, "°");
        f.sample = Some(er_at);
        flags.push(f);
    } else if er_deg > MAX_ER_LIMIT_DEG {
        flags.push(bound_flag(
            "max_er_implausible",
            Severity::InputsWrong,
            er_name,
            er_deg,
            MAX_ER_LIMIT_DEG,
            "°",
            er_at,
            WRONG,
        ));
    } else if er_deg > MAX_ER_NOTICE_DEG {
        flags.push(bound_flag(
            "max_er_unusual",
            Severity::Notice,
            er_name,
            er_deg,
            MAX_ER_NOTICE_DEG,
            "°",
            er_at,
            UNUSUAL,
        ));
    } else if er_deg < MAX_ER_LOW_NOTICE_DEG {
        flags.push(Flag {
            code: "max_er_low",
            severity: Severity::Notice,
            message: format!(
                "{er_deg:.1} ° is below {MAX_ER_LOW_NOTICE_DEG} °: less layback than any \
                 published group of pitchers; a soft throw, or a node off its segment"
            ),
            subject: er_name,
            value: er_deg,
            bound: MAX_ER_LOW_NOTICE_DEG,
            unit: "°",
            sample: Some(er_at),
        });
    }
    for b in &PITCH_BOUNDS {
        let get = b.peak;
        let (lp, lp_at) = get(low_passed);
        let lp = lp * b.to_unit;
        let lp_subject = format!("{} (20 Hz)", b.name);
        let mut lp_wrong = false;
        if !lp.is_finite() {
            let mut f = not_finite(b.not_finite_code, &lp_subject, lp, b.unit);
            f.sample = Some(lp_at);
            flags.push(f);
            lp_wrong = true;
        } else if lp > b.limit {
            flags.push(bound_flag(
                b.implausible_code,
                Severity::InputsWrong,
                lp_subject,
                lp,
                b.limit,
                b.unit,
                lp_at,
                WRONG,
            ));
            lp_wrong = true;
        } else if let Some(notice) = b.notice_above.filter(|&n| lp > n) {
            flags.push(bound_flag(
                b.unusual_code,
                Severity::Notice,
                lp_subject,
                lp,
                notice,
                b.unit,
                lp_at,
                UNUSUAL,
            ));
        }
        let (r, r_at) = get(raw);
        let r = r * b.to_unit;
        let r_subject = format!("{} (1 kHz)", b.name);
        if !r.is_finite() {
            let mut f = not_finite(b.not_finite_code, &r_subject, r, b.unit);
            f.sample = Some(r_at);
            flags.push(f);
        } else if let Some(limit) = b.raw_limit.filter(|&l| r > l && !lp_wrong) {
            flags.push(bound_flag(
                b.raw_implausible_code,
                Severity::InputsWrong,
                r_subject,
                r,
                limit,
                b.unit,
                r_at,
                WRONG,
            ));
        }
    }
    flags
}

/// The longest run of consecutive samples for which `outside` holds: (start, length).
fn longest_run(n: usize, outside: impl Fn(usize) -> bool) -> Option<(usize, usize)> {
    let mut best: Option<(usize, usize)> = None;
    let mut start = None;
    for k in 0..=n {
        match (k < n && outside(k), start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                if best.is_none_or(|(_, len)| k - s > len) {
                    best = Some((s, k - s));
                }
                start = None;
            }
            _ => {}
        }
    }
    best
}

/// The flags of a gesture's joint angles (from [`crate::angles::angle_series`]) sampled
/// every `sample_period_s`: for each of [`JOINT_RANGES`], the longest run outside the
/// range plus [`ANGLE_MARGIN_DEG`] lasting [`MIN_EXCURSION_S`] or more is an
/// [`Severity::InputsWrong`] flag, failing that the longest run outside the range
/// itself lasting as long a [`Severity::Notice`]; at most one flag per angle, carrying
/// the run's first sample and its most extreme value. Non-finite angles (of those in
/// [`JOINT_RANGES`]) are one
/// [`Severity::InputsWrong`] flag (`joint_angles_not_finite`, counting the samples), and
/// are left out of the runs; so is a non-finite or non-positive sample period
/// (`sample_period_invalid`, and nothing else is checked).
pub fn check_joint_angles(angles: &[JointAngles], sample_period_s: f64) -> Vec<Flag> {
    let mut flags = Vec::new();
    if !(sample_period_s.is_finite() && sample_period_s > 0.0) {
        flags.push(Flag {
            code: "sample_period_invalid",
            severity: Severity::InputsWrong,
            subject: "joint angles".to_owned(),
            value: sample_period_s,
            bound: 0.0,
            unit: "s",
            sample: None,
            message: format!("the sample period {sample_period_s} s is not a positive number"),
        });
        return flags;
    }
    let non_finite = angles
        .iter()
        .filter(|a| !JOINT_RANGES.iter().all(|r| (r.angle_rad)(a).is_finite()))
        .count();
    if non_finite > 0 {
        let first = angles
            .iter()
            .position(|a| !JOINT_RANGES.iter().all(|r| (r.angle_rad)(a).is_finite()));
        flags.push(Flag {
            code: "joint_angles_not_finite",
            severity: Severity::InputsWrong,
            subject: "joint angles".to_owned(),
            value: non_finite as f64,
            bound: 0.0,
            unit: "samples",
            sample: first,
            message: format!(
                "{non_finite} of {} samples have an angle that is not a number: the fused \
                 orientations received impossible inputs",
                angles.len()
            ),
        });
    }
    let defined_abduction = ER_DEFINED_ABDUCTION_RAD.0..=ER_DEFINED_ABDUCTION_RAD.1;
    let n = angles.len();
    for range in &JOINT_RANGES {
        let value_deg = |k: usize| -> Option<f64> {
            let a = &angles[k];
            if range.needs_abducted_arm && !defined_abduction.contains(&a.shoulder_abduction_rad) {
                return None;
            }
            Some((range.angle_rad)(a) * DEG_PER_RAD).filter(|v| v.is_finite())
        };
        let beyond = |margin_deg: f64| {
            longest_run(n, |k| {
                value_deg(k).is_some_and(|v| {
                    v < range.min_deg - margin_deg || v > range.max_deg + margin_deg
                })
            })
            .filter(|&(_, len)| len as f64 * sample_period_s >= MIN_EXCURSION_S - 1e-12)
        };
        let (severity, margin_deg, code, run) = match beyond(ANGLE_MARGIN_DEG) {
            Some(run) => (
                Severity::InputsWrong,
                ANGLE_MARGIN_DEG,
                range.implausible_code,
                run,
            ),
            None => match beyond(0.0) {
                Some(run) => (Severity::Notice, 0.0, range.unusual_code, run),
                None => continue,
            },
        };
        let (start, len) = run;
        // The run's value farthest from the range's centre.
        let centre = 0.5 * (range.min_deg + range.max_deg);
        let worst = (start..start + len)
            .filter_map(value_deg)
            .fold(centre, |w, v| {
                if (v - centre).abs() > (w - centre).abs() {
                    v
                } else {
                    w
                }
            });
        let bound = if worst < centre {
            range.min_deg - margin_deg
        } else {
            range.max_deg + margin_deg
        };
        let duration_ms = len as f64 * sample_period_s * 1e3;
        let meaning = match severity {
            Severity::InputsWrong => WRONG,
            Severity::Notice => "outside the joint's normal range; possible, worth a look",
        };
        flags.push(Flag {
            code,
            severity,
            subject: range.name.to_owned(),
            value: worst,
            bound,
            unit: "°",
            sample: Some(start),
            message: format!(
                "{worst:.1}° for {duration_ms:.0} ms from sample {start}, beyond {bound}° \
                 (normal {} to {}°): {meaning}",
                range.min_deg, range.max_deg
            ),
        });
    }
    flags
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The demo's pitch: max ER 175°, IR velocity 11 000 °/s raw and 7 000 °/s at 20 Hz,
    /// varus 228 N·m raw and 107 N·m at 20 Hz.
    fn demo() -> (PitchMetrics, PitchMetrics) {
        let raw = PitchMetrics {
            max_external_rotation_rad: (175f64.to_radians(), 310),
            peak_internal_rotation_velocity_rad_s: (11_000f64.to_radians(), 330),
            peak_elbow_varus_n_m: (228.0, 305),
            peak_shoulder_internal_rotation_n_m: (210.0, 306),
            peak_shoulder_distraction_n: (2_100.0, 350),
            ball_release_index: 340,
        };
        let lab = PitchMetrics {
            max_external_rotation_rad: (174f64.to_radians(), 310),
            peak_internal_rotation_velocity_rad_s: (7_000f64.to_radians(), 331),
            peak_elbow_varus_n_m: (107.0, 306),
            peak_shoulder_internal_rotation_n_m: (98.0, 306),
            peak_shoulder_distraction_n: (1_050.0, 352),
            ..raw
        };
        (raw, lab)
    }

    fn codes(flags: &[Flag]) -> Vec<&'static str> {
        flags.iter().map(|f| f.code).collect()
    }

    #[test]
    fn a_normal_pitch_raises_nothing() {
        let (raw, lab) = demo();
        let f = check_pitch_metrics(&raw, &lab);
        assert!(f.is_empty(), "{f:?}");
        assert!(!inputs_wrong(&f));
    }

    #[test]
    fn the_wrong_calibration_session_is_refused() {
        // What the session fused with the wrong nodes' calibration printed.
        let (mut raw, mut lab) = demo();
        raw.max_external_rotation_rad.0 = 630f64.to_radians();
        raw.peak_internal_rotation_velocity_rad_s.0 = 31_699f64.to_radians();
        lab.peak_internal_rotation_velocity_rad_s.0 = 9_000f64.to_radians();
        let f = check_pitch_metrics(&raw, &lab);
        assert_eq!(
            codes(&f),
            ["max_er_implausible", "ir_velocity_raw_implausible"]
        );
        assert!(f.iter().all(|f| f.severity == Severity::InputsWrong));
        assert!((f[0].value - 630.0).abs() < 1e-9 && f[0].bound == MAX_ER_LIMIT_DEG);
        assert_eq!((f[0].unit, f[0].sample), ("°", Some(310)));
        assert!((f[1].value - 31_699.0).abs() < 1e-6 && f[1].unit == "°/s");
        assert!(inputs_wrong(&f));
    }

    #[test]
    fn every_metric_bound_triggers() {
        let (raw0, lab0) = demo();
        let case = |edit: &dyn Fn(&mut PitchMetrics, &mut PitchMetrics)| {
            let (mut raw, mut lab) = (raw0, lab0);
            edit(&mut raw, &mut lab);
            codes(&check_pitch_metrics(&raw, &lab))
        };
        assert_eq!(
            case(&|r, _| r.max_external_rotation_rad.0 = 210f64.to_radians()),
            ["max_er_unusual"]
        );
        assert_eq!(
            case(&|r, _| r.max_external_rotation_rad.0 = 100f64.to_radians()),
            ["max_er_low"]
        );
        assert_eq!(
            case(&|_, l| l.peak_internal_rotation_velocity_rad_s.0 = 11_000f64.to_radians()),
            ["ir_velocity_unusual"]
        );
        // beyond the low-passed limit: the raw one is not flagged again
        assert_eq!(
            case(&|r, l| {
                l.peak_internal_rotation_velocity_rad_s.0 = 13_000f64.to_radians();
                r.peak_internal_rotation_velocity_rad_s.0 = 21_000f64.to_radians();
            }),
            ["ir_velocity_implausible"]
        );
        assert_eq!(
            case(&|_, l| l.peak_elbow_varus_n_m.0 = 160.0),
            ["elbow_varus_unusual"]
        );
        assert_eq!(
            case(&|_, l| l.peak_elbow_varus_n_m.0 = 300.0),
            ["elbow_varus_implausible"]
        );
        assert_eq!(
            case(&|r, _| r.peak_elbow_varus_n_m.0 = 520.0),
            ["elbow_varus_raw_implausible"]
        );
        assert_eq!(
            case(&|_, l| l.peak_shoulder_internal_rotation_n_m.0 = 180.0),
            ["shoulder_ir_moment_unusual"]
        );
        assert_eq!(
            case(&|_, l| l.peak_shoulder_internal_rotation_n_m.0 = 260.0),
            ["shoulder_ir_moment_implausible"]
        );
        assert_eq!(
            case(&|r, _| r.peak_shoulder_internal_rotation_n_m.0 = 600.0),
            ["shoulder_ir_moment_raw_implausible"]
        );
        assert_eq!(
            case(&|_, l| l.peak_shoulder_distraction_n.0 = 2_000.0),
            ["shoulder_distraction_unusual"]
        );
        assert_eq!(
            case(&|_, l| l.peak_shoulder_distraction_n.0 = 3_500.0),
            ["shoulder_distraction_implausible"]
        );
        assert_eq!(
            case(&|r, _| r.peak_shoulder_distraction_n.0 = 7_000.0),
            ["shoulder_distraction_raw_implausible"]
        );
    }

    #[test]
    fn non_finite_metrics_are_inputs_wrong() {
        let (mut raw, mut lab) = demo();
        raw.max_external_rotation_rad.0 = f64::NAN;
        lab.peak_elbow_varus_n_m.0 = f64::INFINITY;
        raw.peak_shoulder_distraction_n.0 = f64::NEG_INFINITY;
        let f = check_pitch_metrics(&raw, &lab);
        assert_eq!(
            codes(&f),
            [
                "max_er_not_finite",
                "elbow_varus_not_finite",
                "shoulder_distraction_not_finite"
            ]
        );
        assert!(f.iter().all(|f| f.severity == Severity::InputsWrong));
        assert_eq!(f[1].subject, "peak elbow varus moment (20 Hz)");
    }

    /// `n` samples of a throwing arm (abducted 90°, ER 100°, elbow at 90°) in range.
    fn arm(n: usize) -> Vec<JointAngles> {
        let mut a = JointAngles {
            shoulder_abduction_rad: 90f64.to_radians(),
            shoulder_external_rotation_rad: 100f64.to_radians(),
            elbow_flexion_rad: 90f64.to_radians(),
            ..JointAngles::default()
        };
        a.elbow_zxy_rad = [a.elbow_flexion_rad, 10f64.to_radians(), 40f64.to_radians()];
        vec![a; n]
    }

    #[test]
    fn a_normal_arm_raises_nothing() {
        assert!(check_joint_angles(&arm(500), 1e-3).is_empty());
        assert!(check_joint_angles(&[], 1e-3).is_empty());
    }

    #[test]
    fn brief_excursions_are_not_flagged_long_ones_are() {
        let mut a = arm(500);
        // 30 ms of hyperextension far beyond the margin: a transient
        for x in &mut a[100..130] {
            x.elbow_flexion_rad = -70f64.to_radians();
        }
        assert!(check_joint_angles(&a, 1e-3).is_empty());
        // 60 ms of 20° hyperextension: outside the range, inside the margin
        for x in &mut a[200..260] {
            x.elbow_flexion_rad = -20f64.to_radians();
        }
        let f = check_joint_angles(&a, 1e-3);
        assert_eq!(codes(&f), ["elbow_flexion_unusual"]);
        assert_eq!((f[0].severity, f[0].sample), (Severity::Notice, Some(200)));
        assert!((f[0].value + 20.0).abs() < 1e-9 && f[0].bound == -10.0);
        // 80 ms of 70° hyperextension, the most extreme at 75°
        for x in &mut a[300..380] {
            x.elbow_flexion_rad = -70f64.to_radians();
        }
        a[350].elbow_flexion_rad = -75f64.to_radians();
        let f = check_joint_angles(&a, 1e-3);
        assert_eq!(codes(&f), ["elbow_flexion_implausible"]);
        assert_eq!(f[0].sample, Some(300));
        assert!((f[0].value + 75.0).abs() < 1e-9 && f[0].bound == -40.0);
        assert!(f[0].message.contains("80 ms"), "{}", f[0].message);
        assert!(inputs_wrong(&f));
        // the same run is brief at a coarser rate only if it has fewer than 50 ms
        assert!(check_joint_angles(&a[300..310], 1e-3).is_empty());
        assert_eq!(check_joint_angles(&a[300..310], 5e-3).len(), 1);
    }

    #[test]
    fn external_rotation_counts_only_with_the_arm_abducted() {
        let mut a = arm(200);
        for x in &mut a {
            x.shoulder_external_rotation_rad = 630f64.to_radians();
        }
        let f = check_joint_angles(&a, 1e-3);
        assert_eq!(codes(&f), ["shoulder_external_rotation_implausible"]);
        // the hanging arm's rotation about the humerus is not defined: no flag
        for x in &mut a {
            x.shoulder_abduction_rad = 10f64.to_radians();
        }
        assert!(check_joint_angles(&a, 1e-3).is_empty());
    }

    #[test]
    fn every_angle_range_triggers() {
        for (i, range) in JOINT_RANGES.iter().enumerate() {
            if range.max_deg >= 180.0 {
                continue; // abduction: cannot leave [0, 180°]
            }
            let mut a = arm(100);
            for x in &mut a {
                let v = (range.max_deg + ANGLE_MARGIN_DEG + 5.0).to_radians();
                match i {
                    0..=2 => x.trunk_zxy_rad[i] = v,
                    3 => x.shoulder_external_rotation_rad = v,
                    4 => x.shoulder_horizontal_abduction_rad = v,
                    5 => x.elbow_flexion_rad = v,
                    6 | 7 => x.elbow_zxy_rad[i - 5] = v,
                    8..=10 => x.wrist_zxy_rad[i - 8] = v,
                    _ => unreachable!(),
                }
            }
            let f = check_joint_angles(&a, 1e-3);
            assert_eq!(codes(&f), [range.implausible_code], "{}", range.name);
        }
    }

    #[test]
    fn non_finite_angles_and_periods_are_inputs_wrong() {
        let mut a = arm(100);
        a[40].wrist_zxy_rad[1] = f64::NAN;
        a[41].trunk_zxy_rad[0] = f64::INFINITY;
        let f = check_joint_angles(&a, 1e-3);
        assert_eq!(codes(&f), ["joint_angles_not_finite"]);
        assert_eq!((f[0].value, f[0].sample), (2.0, Some(40)));
        for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            let f = check_joint_angles(&a, dt);
            assert_eq!(codes(&f), ["sample_period_invalid"]);
            assert!(inputs_wrong(&f));
        }
    }

    #[test]
    fn simulated_gestures_stay_inside_every_range() {
        use inkine_sim::gesture::GestureKind;
        use inkine_sim::scenario::Scenario;
        for kind in [GestureKind::Pitch, GestureKind::Swing, GestureKind::ArmRoll] {
            let session = Scenario {
                gestures: vec![kind; 2],
                ..Default::default()
            }
            .build();
            for g in &session.truth {
                let angles: Vec<JointAngles> = g
                    .table(1000.0)
                    .samples
                    .iter()
                    .map(|s| {
                        let t = s.angles;
                        JointAngles {
                            trunk_zxy_rad: t.trunk_zxy_rad,
                            shoulder_yxy_rad: t.shoulder_yxy_rad,
                            elbow_zxy_rad: t.elbow_zxy_rad,
                            wrist_zxy_rad: t.wrist_zxy_rad,
                            shoulder_external_rotation_rad: t.shoulder_external_rotation_rad,
                            shoulder_abduction_rad: t.shoulder_abduction_rad,
                            shoulder_horizontal_abduction_rad: t.shoulder_horizontal_abduction_rad,
                            elbow_flexion_rad: t.elbow_flexion_rad,
                        }
                    })
                    .collect();
                let f = check_joint_angles(&angles, 1e-3);
                assert!(f.is_empty(), "{kind:?}: {f:?}");
            }
        }
    }

    fn any_metrics() -> impl Strategy<Value = PitchMetrics> {
        let v = || (prop::num::f64::ANY, 0usize..2000);
        (v(), v(), v(), v(), v(), 0usize..2000).prop_map(|(a, b, c, d, e, r)| PitchMetrics {
            max_external_rotation_rad: a,
            peak_internal_rotation_velocity_rad_s: b,
            peak_elbow_varus_n_m: c,
            peak_shoulder_internal_rotation_n_m: d,
            peak_shoulder_distraction_n: e,
            ball_release_index: r,
        })
    }

    proptest! {
        #[test]
        fn metric_checks_never_panic(raw in any_metrics(), lab in any_metrics()) {
            let f = check_pitch_metrics(&raw, &lab);
            for x in &f {
                prop_assert!(!x.code.is_empty() && !x.message.is_empty());
            }
        }

        #[test]
        fn angle_checks_never_panic(
            values in prop::collection::vec(prop::num::f64::ANY, 0..200),
            dt in prop::num::f64::ANY,
        ) {
            let angles: Vec<JointAngles> = values
                .chunks(4)
                .map(|c| {
                    let g = |i: usize| c.get(i).copied().unwrap_or(0.0);
                    JointAngles {
                        trunk_zxy_rad: [g(0), g(1), g(2)],
                        elbow_zxy_rad: [g(3), g(0), g(1)],
                        wrist_zxy_rad: [g(2), g(3), g(0)],
                        shoulder_external_rotation_rad: g(1),
                        shoulder_abduction_rad: g(2),
                        shoulder_horizontal_abduction_rad: g(3),
                        elbow_flexion_rad: g(0),
                        ..JointAngles::default()
                    }
                })
                .collect();
            let _ = check_joint_angles(&angles, dt);
            let _ = check_joint_angles(&angles, 1e-3);
        }
    }
}
