//! Whether a node's calibration and mounting can be trusted: the checks behind the
//! quality flags of issue #16, and the one [`Flag`] / [`Severity`] type that these and
//! fusion's plausibility checks (`inkine_fusion::stats::plausibility`) report in.
//!
//! A flag is either a [`Severity::Notice`] (unusual, worth a look, possible) or
//! [`Severity::InputsWrong`] (the value cannot come from a correctly calibrated,
//! correctly mounted node: the session's statistics are refused unless the user
//! insists; [`inputs_wrong`] says whether a set of flags means that).
//!
//! What is checked, against the bounds below:
//! - [`check_mounting`] / [`check_alignment`]: how far the measured mounting is from the
//!   nominal site, and (at alignment time) how still the compass was and how well its
//!   tilt agreed with the accelerometer's;
//! - [`check_calibration`]: every channel's slope against the datasheet, its offset
//!   against mid-scale, its at-rest sigma, and the stored mounting;
//! - [`check_channel_fit`]: a rig fit's precision (worst residual over the largest
//!   reference);
//! - [`check_calibration_age`]: days between the calibration and the session.
//!
//! No check panics on its input: a non-finite value is itself an
//! [`Severity::InputsWrong`] flag.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::model::{AXIS_NAMES, ChannelCal, NodeCalibration, Sensor};
use crate::mounting::{AxisMap, Mounting};
use crate::procedure::Alignment;
use crate::rig::ChannelFit;
use inkine_protocol::record::ADC_MAX;

/// How bad a flag is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    /// Outside the published envelope or the usual range, but possible: printed, and
    /// the statistics go on.
    Notice,
    /// A value no correctly calibrated, correctly mounted node on a human produces:
    /// the inputs (calibration, mounting, node placement) must be wrong.
    InputsWrong,
}

impl Severity {
    /// The stable text stored and printed: `notice` or `inputs_wrong`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Notice => "notice",
            Self::InputsWrong => "inputs_wrong",
        }
    }
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A text that is not a [`Severity`]'s [`Severity::as_str`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0:?} is not a severity (notice or inputs_wrong)")]
pub struct UnknownSeverity(pub String);

impl FromStr for Severity {
    type Err = UnknownSeverity;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "notice" => Ok(Self::Notice),
            "inputs_wrong" => Ok(Self::InputsWrong),
            _ => Err(UnknownSeverity(s.to_owned())),
        }
    }
}

/// One quality or plausibility finding.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Flag {
    /// Stable machine code, snake case: `<what>_implausible` for
    /// [`Severity::InputsWrong`] bounds, `<what>_unusual` (or a more specific word)
    /// for notices, `<what>_not_finite` for NaN or infinity.
    pub code: &'static str,
    /// How bad it is.
    pub severity: Severity,
    /// What it is about, for people: "node 3 low gyro y", "elbow varus (20 Hz)".
    pub subject: String,
    /// The measured value, in `unit` (NaN or ±∞ for a `_not_finite` flag; NaN where
    /// there is none, as for a missing calibration).
    pub value: f64,
    /// The bound it crossed, in `unit`.
    pub bound: f64,
    /// The unit of `value` and `bound`: the one the bound is documented in ("°",
    /// "°/s", "N·m", "N", "days", "counts", "%", "samples").
    pub unit: &'static str,
    /// The sample of a series it refers to (a peak, the start of a run), if any.
    pub sample: Option<usize>,
    /// A sentence saying what was found and what it means.
    pub message: String,
}

impl fmt::Display for Flag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({}): {}", self.subject, self.severity, self.message)
    }
}

/// Whether any flag says the inputs are wrong: the session is refused for statistics
/// unless the user insists.
pub fn inputs_wrong<'a>(flags: impl IntoIterator<Item = &'a Flag>) -> bool {
    flags
        .into_iter()
        .any(|f| f.severity == Severity::InputsWrong)
}

/// A flag for a non-finite value (always [`Severity::InputsWrong`]).
pub fn not_finite(code: &'static str, subject: &str, value: f64, unit: &'static str) -> Flag {
    Flag {
        code,
        severity: Severity::InputsWrong,
        subject: subject.to_owned(),
        value,
        bound: f64::NAN,
        unit,
        sample: None,
        message: format!(
            "{value} is not a number: a calculation upstream received impossible inputs"
        ),
    }
}

// ---------------------------------------------------------------------------------
// Bounds.

/// A mounting whose node axis nominally along the bone is tilted farther than this
/// from the segment's long axis is a notice, °.
///
/// The deviation from the nominal site is split into a *tilt* of the node's long axis
/// away from the segment's (ISB Y, proximal) and a *twist* about the segment's long
/// axis. A node strapped or taped along a limb or the trunk keeps its long axis within
/// a few degrees of the bone's (the straps and the skin tilt it by 5–15° at most); 20°
/// is beyond any careful placement and worth checking. The twist is another matter:
/// where round the limb the node sits is free (the thesis measured offsets up to 60°
/// about the upper arm's axis), and the alignment measures it, so it is bounded by
/// [`MOUNTING_TWIST_NOTICE_DEG`] only.
pub const MOUNTING_NOTICE_DEG: f64 = 20.0;

/// A tilt of the node's long axis from the segment's beyond this means the inputs are
/// wrong, °.
///
/// A node on a segment cannot lie 35° across it: the node is on another segment than
/// the session says, the nominal axis map is the wrong one, or the athlete was not in
/// the alignment pose.
pub const MOUNTING_LIMIT_DEG: f64 = 35.0;

/// A twist about the segment's long axis beyond this is a notice, °: more than the
/// 60° the thesis saw on the upper arm, so the node may be on another face than the
/// session's placement says (which moves its lever arm, not its measured orientation).
pub const MOUNTING_TWIST_NOTICE_DEG: f64 = 75.0;

/// Compass readings spread farther than this from their mean during the alignment pose
/// is a notice, °.
///
/// The HMC6343 repeats a still heading to 0.1° (datasheet) and the project's simulator
/// gives it 0.5° of heading noise; a 2° spread is four times that: the node moved a
/// little, or a magnetic disturbance passed.
pub const COMPASS_SPREAD_NOTICE_DEG: f64 = 2.0;

/// Compass spread beyond this during the alignment pose means the heading of the
/// measured mounting is wrong by about as much, °: the node was not still. It is
/// [`crate::procedure::AlignmentSettings`]'s default refusal; a looser setting lets such
/// a pose through, and this flags it.
pub const COMPASS_SPREAD_LIMIT_DEG: f64 = 3.0;

/// The compass's own tilt farther than this from the accelerometer's is a notice, °.
///
/// The HMC6343 gives its tilt to ±1° to ±2° (datasheet, up to 60° of tilt); 5° of
/// disagreement means an accelerometer calibration or a compass that is off.
pub const TILT_DISAGREEMENT_NOTICE_DEG: f64 = 5.0;

/// A calibration older (or younger) than this at the session is a notice, days.
///
/// Offsets drift with temperature and age (thesis 2.3.4 recalibrates them for this
/// reason); a quarter of a year between the bench and the session is long enough that
/// the node should be recalibrated.
pub const CALIBRATION_AGE_NOTICE_DAYS: f64 = 90.0;

/// A slope more than this factor from the datasheet's is a notice (either way).
///
/// The datasheet slope here is full scale over half the ADC span; real boards differ
/// from it by their amplifier and reference (the thesis' low-range accelerometer reads
/// 64 counts/g against 85 nominal, a factor 0.75). 1.5 is beyond any of those.
pub const SLOPE_RATIO_NOTICE: f64 = 1.5;

/// A slope more than this factor from the datasheet's means the fit is wrong.
///
/// A factor of two is a reference in the wrong unit (rpm for rad/s, g for m/s²), a
/// wrong stripe count on the turntable, or another sensor's recording.
pub const SLOPE_RATIO_LIMIT: f64 = 2.0;

/// An offset farther than this from mid-scale is a notice, counts.
///
/// Offsets sit within a few to 15 counts of mid-scale (thesis Table 2.2: 508–512 with
/// ±4; the externally biased high-range gyros more); 128 counts is a quarter of one
/// side's range lost before the sensor rails.
pub const OFFSET_FROM_MID_NOTICE_COUNTS: f64 = 128.0;

/// An at-rest sigma above this is a notice, counts.
///
/// The sensors' white noise is 0.4–0.7 counts; 3 counts at rest means the node moved
/// during the zero-reference steps or the channel is noisy.
pub const OFFSET_SIGMA_NOTICE_COUNTS: f64 = 3.0;

/// A rig fit's precision (worst residual over the largest reference) above this is a
/// notice, %.
///
/// The thesis claims 0.2 % (2.3.6); the procedures refuse worst residuals beyond 0.2 %
/// (low range) to 1 % (high range) of full scale. 1 % of the largest reference is five
/// times the thesis' figure: a fit that passed, but only just.
pub const FIT_PRECISION_NOTICE_PCT: f64 = 1.0;

// ---------------------------------------------------------------------------------
// Checks.

fn flag(
    code: &'static str,
    severity: Severity,
    subject: &str,
    value: f64,
    bound: f64,
    unit: &'static str,
    message: String,
) -> Flag {
    Flag {
        code,
        severity,
        subject: subject.to_owned(),
        value,
        bound,
        unit,
        sample: None,
        message,
    }
}

/// A measured mounting against the nominal one, both node-to-segment: the tilt of the
/// node's nominally proximal axis away from the segment's long axis (ISB Y), and the
/// twist about that axis, both in degrees.
pub fn tilt_and_twist_deg(
    measured_segment_from_node: &inkine_frames::Orientation,
    nominal_segment_from_node: &inkine_frames::Orientation,
) -> (f64, f64) {
    let d = measured_segment_from_node * nominal_segment_from_node.inverse();
    let y = nalgebra::Vector3::y();
    let tilt = (d * y).angle(&y);
    // the twist: d with its swing of the long axis taken out
    let swing = nalgebra::UnitQuaternion::rotation_between(&y, &(d * y))
        .unwrap_or_else(nalgebra::UnitQuaternion::identity);
    let twist = (swing.inverse() * d).angle();
    (tilt.to_degrees(), twist.to_degrees())
}

/// The flags of a mounting `tilt_deg` and `twist_deg` from the nominal site
/// ([`tilt_and_twist_deg`]).
fn deviation_flags(what: &str, tilt_deg: f64, twist_deg: f64) -> Vec<Flag> {
    if !tilt_deg.is_finite() || !twist_deg.is_finite() {
        return vec![not_finite(
            "mounting_not_finite",
            what,
            tilt_deg + twist_deg,
            "°",
        )];
    }
    let mut flags = Vec::new();
    if twist_deg > MOUNTING_TWIST_NOTICE_DEG {
        flags.push(flag(
            "mounting_twist_unusual",
            Severity::Notice,
            what,
            twist_deg,
            MOUNTING_TWIST_NOTICE_DEG,
            "°",
            format!(
                "the node is turned {twist_deg:.1}° about the segment's long axis from its \
                 nominal site (more than {MOUNTING_TWIST_NOTICE_DEG}°): check that it is on \
                 the face the session's placement says"
            ),
        ));
    }
    let deviation_deg = tilt_deg;
    flags.extend(if deviation_deg > MOUNTING_LIMIT_DEG {
        vec![flag(
            "mounting_implausible",
            Severity::InputsWrong,
            what,
            deviation_deg,
            MOUNTING_LIMIT_DEG,
            "°",
            format!(
                "the node's long axis lies {deviation_deg:.1}° across the segment's (more than \
                 {MOUNTING_LIMIT_DEG}°): the node is on another segment than the session says, \
                 or the athlete was not in the alignment pose"
            ),
        )]
    } else if deviation_deg > MOUNTING_NOTICE_DEG {
        vec![flag(
            "mounting_unusual",
            Severity::Notice,
            what,
            deviation_deg,
            MOUNTING_NOTICE_DEG,
            "°",
            format!(
                "the node's long axis lies {deviation_deg:.1}° across the segment's (more than \
                 {MOUNTING_NOTICE_DEG}°): check how the node sits"
            ),
        )]
    } else {
        Vec::new()
    });
    flags
}

/// The measured mounting against the nominal site: nothing before alignment.
pub fn check_mounting(what: &str, mounting: &Mounting) -> Vec<Flag> {
    match mounting.measured_segment_from_node {
        Some(m) => {
            let (tilt, twist) = tilt_and_twist_deg(&m, &mounting.axis_map.segment_from_node());
            deviation_flags(what, tilt, twist)
        }
        None => Vec::new(),
    }
}

/// An alignment result (from [`crate::procedure::align_node`]) against the node's
/// nominal axis map: its mounting deviation, compass spread and tilt disagreement.
pub fn check_alignment(what: &str, alignment: &Alignment, nominal: &AxisMap) -> Vec<Flag> {
    let (tilt, twist) =
        tilt_and_twist_deg(&alignment.segment_from_node, &nominal.segment_from_node());
    let mut flags = deviation_flags(what, tilt, twist);
    let spread_deg = alignment.compass_spread_rad.to_degrees();
    if !spread_deg.is_finite() {
        flags.push(not_finite(
            "compass_spread_not_finite",
            what,
            spread_deg,
            "°",
        ));
    } else if spread_deg > COMPASS_SPREAD_LIMIT_DEG {
        flags.push(flag(
            "compass_spread_implausible",
            Severity::InputsWrong,
            what,
            spread_deg,
            COMPASS_SPREAD_LIMIT_DEG,
            "°",
            format!(
                "the compass readings spread {spread_deg:.2}° during the alignment pose (more \
                 than {COMPASS_SPREAD_LIMIT_DEG}°): the node was not still, and the mounting's \
                 heading is off by about as much"
            ),
        ));
    } else if spread_deg > COMPASS_SPREAD_NOTICE_DEG {
        flags.push(flag(
            "compass_spread_unusual",
            Severity::Notice,
            what,
            spread_deg,
            COMPASS_SPREAD_NOTICE_DEG,
            "°",
            format!(
                "the compass readings spread {spread_deg:.2}° during the alignment pose (more \
                 than {COMPASS_SPREAD_NOTICE_DEG}°): the node moved a little or the field was \
                 disturbed"
            ),
        ));
    }
    let tilt_deg = alignment.tilt_disagreement_rad.to_degrees();
    if !tilt_deg.is_finite() {
        flags.push(not_finite(
            "tilt_disagreement_not_finite",
            what,
            tilt_deg,
            "°",
        ));
    } else if tilt_deg > TILT_DISAGREEMENT_NOTICE_DEG {
        flags.push(flag(
            "tilt_disagreement_unusual",
            Severity::Notice,
            what,
            tilt_deg,
            TILT_DISAGREEMENT_NOTICE_DEG,
            "°",
            format!(
                "the compass's tilt is {tilt_deg:.1}° from the accelerometer's (more than \
                 {TILT_DISAGREEMENT_NOTICE_DEG}°): the accelerometer calibration or the compass \
                 is off"
            ),
        ));
    }
    flags
}

/// One channel's slope, offset and at-rest sigma.
fn channel_flags(what: &str, sensor: Sensor, channel: &ChannelCal) -> Vec<Flag> {
    let mut flags = Vec::new();
    let nominal = sensor.nominal_slope_counts_per_si();
    let slope = channel.slope_counts_per_si.abs();
    if !slope.is_finite() {
        flags.push(not_finite("slope_not_finite", what, slope, "× datasheet"));
    } else {
        // Symmetric in the factor: 0.5 and 2 are equally far off.
        let ratio = slope / nominal;
        let factor = if ratio > 0.0 {
            ratio.max(1.0 / ratio)
        } else {
            f64::INFINITY
        };
        if factor > SLOPE_RATIO_LIMIT {
            flags.push(flag(
                "slope_implausible",
                Severity::InputsWrong,
                what,
                ratio,
                SLOPE_RATIO_LIMIT,
                "× datasheet",
                format!(
                    "the slope is {ratio:.2} times the datasheet's (more than a factor \
                     {SLOPE_RATIO_LIMIT} either way): the fit's reference was in the wrong unit \
                     or from another sensor"
                ),
            ));
        } else if factor > SLOPE_RATIO_NOTICE {
            flags.push(flag(
                "slope_unusual",
                Severity::Notice,
                what,
                ratio,
                SLOPE_RATIO_NOTICE,
                "× datasheet",
                format!(
                    "the slope is {ratio:.2} times the datasheet's (more than a factor \
                     {SLOPE_RATIO_NOTICE} either way)"
                ),
            ));
        }
    }
    let offset = channel.offset_counts;
    let mid = f64::from(ADC_MAX) / 2.0;
    if !offset.is_finite() {
        flags.push(not_finite("offset_not_finite", what, offset, "counts"));
    } else if !(0.0..=f64::from(ADC_MAX)).contains(&offset) {
        flags.push(flag(
            "offset_implausible",
            Severity::InputsWrong,
            what,
            offset,
            if offset < 0.0 {
                0.0
            } else {
                f64::from(ADC_MAX)
            },
            "counts",
            format!(
                "the offset is {offset:.1} counts, outside the ADC's 0..={ADC_MAX}: the sensor \
                 would read its zero at a rail"
            ),
        ));
    } else if (offset - mid).abs() > OFFSET_FROM_MID_NOTICE_COUNTS {
        flags.push(flag(
            "offset_unusual",
            Severity::Notice,
            what,
            offset,
            mid + OFFSET_FROM_MID_NOTICE_COUNTS.copysign(offset - mid),
            "counts",
            format!(
                "the offset is {offset:.1} counts, more than {OFFSET_FROM_MID_NOTICE_COUNTS} from \
                 mid-scale: a quarter of one side's range is lost"
            ),
        ));
    }
    if let Some(sigma) = channel.offset_sigma_counts {
        if !sigma.is_finite() {
            flags.push(not_finite("offset_sigma_not_finite", what, sigma, "counts"));
        } else if sigma > OFFSET_SIGMA_NOTICE_COUNTS {
            flags.push(flag(
                "offset_sigma_unusual",
                Severity::Notice,
                what,
                sigma,
                OFFSET_SIGMA_NOTICE_COUNTS,
                "counts",
                format!(
                    "the at-rest sigma is {sigma:.2} counts (more than \
                     {OFFSET_SIGMA_NOTICE_COUNTS}): the node moved during the zero-reference \
                     steps, or the channel is noisy"
                ),
            ));
        }
    }
    flags
}

/// A node's stored calibration: every per-axis channel of the four sensors (slope
/// against the datasheet, offset, at-rest sigma; a full 3×3 model, when present,
/// is not checked) and its mounting ([`check_mounting`]). Subjects read
/// `node N <sensor> <axis>`.
pub fn check_calibration(cal: &NodeCalibration) -> Vec<Flag> {
    let mut flags = Vec::new();
    for sensor in Sensor::ALL {
        for (axis, channel) in cal.sensor(sensor).axes.iter().enumerate() {
            let what = format!("node {} {} {}", cal.node, sensor.name(), AXIS_NAMES[axis]);
            flags.extend(channel_flags(&what, sensor, channel));
        }
    }
    flags.extend(check_mounting(
        &format!("node {} mounting", cal.node),
        &cal.mounting,
    ));
    flags
}

/// A rig fit of one channel (from [`crate::fit_rig`]): its precision, and its fitted
/// channel as [`check_calibration`] checks it.
pub fn check_channel_fit(what: &str, fit: &ChannelFit) -> Vec<Flag> {
    let axis = AXIS_NAMES.get(fit.axis).copied().unwrap_or("?");
    let subject = format!("{what} {} {axis}", fit.sensor.name());
    let mut flags = channel_flags(&subject, fit.sensor, &fit.channel);
    let p = fit.precision_pct;
    if !p.is_finite() {
        flags.push(not_finite("fit_precision_not_finite", &subject, p, "%"));
    } else if p > FIT_PRECISION_NOTICE_PCT {
        flags.push(flag(
            "fit_precision_unusual",
            Severity::Notice,
            &subject,
            p,
            FIT_PRECISION_NOTICE_PCT,
            "%",
            format!(
                "the {} fit's worst residual is {p:.2} % of its largest reference (more than \
                 {FIT_PRECISION_NOTICE_PCT} %, the thesis claims 0.2 %): redo the worst step",
                fit.procedure
            ),
        ));
    }
    flags
}

/// Why a date could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{text:?} is not an ISO date (YYYY-MM-DD, optionally followed by T and a time)")]
pub struct BadDate {
    /// The text.
    pub text: String,
}

/// Days since 1970-01-01 of an ISO date `YYYY-MM-DD`, or of the date part of an ISO
/// time `YYYY-MM-DDTHH:MM:SSZ` (the store's `CALIBRATED_AT`).
pub fn days_from_iso_date(text: &str) -> Result<i64, BadDate> {
    let bad = || BadDate {
        text: text.to_owned(),
    };
    let date = text.split(['T', ' ']).next().unwrap_or(text);
    let mut parts = date.split('-');
    let mut field = |len: usize| -> Result<i64, BadDate> {
        let p = parts.next().ok_or_else(bad)?;
        if p.len() != len || !p.bytes().all(|b| b.is_ascii_digit()) {
            return Err(bad());
        }
        p.parse().map_err(|_| bad())
    };
    let (y, m, d) = (field(4)?, field(2)?, field(2)?);
    if parts.next().is_some() || !(1..=12).contains(&m) {
        return Err(bad());
    }
    let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    let month_days = [
        31,
        if leap { 29 } else { 28 },
        31,
        30,
        31,
        30,
        31,
        31,
        30,
        31,
        30,
        31,
    ];
    if d < 1 || d > month_days[(m - 1) as usize] {
        return Err(bad());
    }
    // Days from civil (H. Hinnant's algorithm): years start in March so that the leap
    // day is the last of the year.
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    Ok(era * 146_097 + doe - 719_468)
}

/// The calibration's age at the session: a notice beyond
/// [`CALIBRATION_AGE_NOTICE_DAYS`] either way (a calibration done long after the
/// session describes the node as it later was), or when the node was never calibrated
/// (`calibrated_at` is `None`: its datasheet model is off by up to a quarter). Dates are
/// ISO ([`days_from_iso_date`]); one that is not is an error.
pub fn check_calibration_age(
    what: &str,
    calibrated_at: Option<&str>,
    session_date: &str,
) -> Result<Vec<Flag>, BadDate> {
    let session = days_from_iso_date(session_date)?;
    let Some(calibrated_at) = calibrated_at else {
        return Ok(vec![flag(
            "calibration_missing",
            Severity::Notice,
            what,
            f64::NAN,
            CALIBRATION_AGE_NOTICE_DAYS,
            "days",
            "the node has no dated calibration: its datasheet model can be off by a quarter"
                .to_owned(),
        )]);
    };
    let age_days = (session - days_from_iso_date(calibrated_at)?) as f64;
    if age_days.abs() <= CALIBRATION_AGE_NOTICE_DAYS {
        return Ok(Vec::new());
    }
    let when = if age_days > 0.0 {
        format!("{age_days} days before the session")
    } else {
        format!("{} days after the session", -age_days)
    };
    Ok(vec![flag(
        "calibration_old",
        Severity::Notice,
        what,
        age_days,
        CALIBRATION_AGE_NOTICE_DAYS.copysign(age_days),
        "days",
        format!(
            "calibrated {when} (more than {CALIBRATION_AGE_NOTICE_DAYS}): offsets drift, \
             recalibrate the node"
        ),
    )])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SensorCal;
    use nalgebra::{UnitQuaternion, Vector3};
    use proptest::prelude::*;

    fn codes(flags: &[Flag]) -> Vec<&'static str> {
        flags.iter().map(|f| f.code).collect()
    }

    /// A mounting tilted `deg` across the segment's long axis.
    fn mounted_off_by(deg: f64) -> Mounting {
        Mounting {
            axis_map: AxisMap::IDENTITY,
            measured_segment_from_node: Some(UnitQuaternion::from_axis_angle(
                &Vector3::x_axis(),
                deg.to_radians(),
            )),
        }
    }

    #[test]
    fn a_twist_about_the_long_axis_is_free_up_to_its_notice() {
        let twisted = |deg: f64| Mounting {
            axis_map: AxisMap::IDENTITY,
            measured_segment_from_node: Some(
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), deg.to_radians())
                    * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 3f64.to_radians()),
            ),
        };
        // the thesis' upper arm: 58° round the arm, 3° of tilt
        assert!(check_mounting("ua", &twisted(58.0)).is_empty());
        let f = check_mounting("ua", &twisted(100.0));
        assert_eq!(codes(&f), ["mounting_twist_unusual"]);
        assert!(!inputs_wrong(&f));
        let m = twisted(58.0).measured_segment_from_node.unwrap();
        let (tilt, twist) = tilt_and_twist_deg(&m, &UnitQuaternion::identity());
        assert!(
            (tilt - 3.0).abs() < 0.1 && (twist - 58.0).abs() < 0.2,
            "{tilt} {twist}"
        );
    }

    fn alignment(off_deg: f64, spread_deg: f64, tilt_deg: f64) -> Alignment {
        Alignment {
            segment_from_node: UnitQuaternion::from_axis_angle(
                &Vector3::x_axis(),
                off_deg.to_radians(),
            ),
            world_from_node: UnitQuaternion::identity(),
            tilt_disagreement_rad: tilt_deg.to_radians(),
            compass_spread_rad: spread_deg.to_radians(),
            samples: 1000,
        }
    }

    #[test]
    fn severity_round_trips_through_its_text() {
        for s in [Severity::Notice, Severity::InputsWrong] {
            assert_eq!(s.as_str().parse::<Severity>(), Ok(s));
            assert_eq!(serde_json::to_string(&s).unwrap(), format!("\"{s}\""));
        }
        assert!("bad".parse::<Severity>().is_err());
        assert!(Severity::Notice < Severity::InputsWrong);
    }

    #[test]
    fn mounting_deviation_tiers() {
        assert!(check_mounting("ua", &Mounting::default()).is_empty());
        assert!(check_mounting("ua", &mounted_off_by(12.0)).is_empty());
        let f = check_mounting("ua", &mounted_off_by(25.0));
        assert_eq!(codes(&f), ["mounting_unusual"]);
        assert_eq!(f[0].severity, Severity::Notice);
        // The upper arm of the session that printed 38.5° without comment.
        let f = check_mounting("node 3 (upper arm)", &mounted_off_by(38.5));
        assert_eq!(codes(&f), ["mounting_implausible"]);
        assert!((f[0].value - 38.5).abs() < 1e-9 && f[0].bound == MOUNTING_LIMIT_DEG);
        assert_eq!(f[0].unit, "°");
        assert!(inputs_wrong(&f));
        assert!(
            f[0].to_string()
                .starts_with("node 3 (upper arm) (inputs_wrong): ")
        );
    }

    #[test]
    fn alignment_checks_deviation_compass_and_tilt() {
        let nominal = AxisMap::IDENTITY;
        assert!(check_alignment("n", &alignment(5.0, 0.4, 1.0), &nominal).is_empty());
        let f = check_alignment("n", &alignment(38.5, 2.5, 6.0), &nominal);
        assert_eq!(
            codes(&f),
            [
                "mounting_implausible",
                "compass_spread_unusual",
                "tilt_disagreement_unusual"
            ]
        );
        let f = check_alignment("n", &alignment(5.0, 4.0, 1.0), &nominal);
        assert_eq!(codes(&f), ["compass_spread_implausible"]);
        assert!(inputs_wrong(&f));
        let f = check_alignment("n", &alignment(5.0, f64::NAN, f64::INFINITY), &nominal);
        assert_eq!(
            codes(&f),
            ["compass_spread_not_finite", "tilt_disagreement_not_finite"]
        );
        assert!(inputs_wrong(&f));
    }

    #[test]
    fn nominal_and_simulated_calibrations_raise_nothing() {
        assert!(check_calibration(&NodeCalibration::nominal(3, 1)).is_empty());
        // The thesis' low-range accelerometer: 64 counts/g (0.75 of the datasheet), y
        // reversed, offsets a few counts off mid-scale, sub-count sigma.
        let mut cal = NodeCalibration::nominal(3, 1);
        for (i, a) in cal.low_acc.axes.iter_mut().enumerate() {
            let sign = if i == 1 { -1.0 } else { 1.0 };
            a.slope_counts_per_si = sign * 64.0 / crate::STANDARD_GRAVITY_M_S2;
            a.offset_counts = 508.0;
            a.offset_sigma_counts = Some(0.6);
        }
        cal.mounting = mounted_off_by(8.0);
        assert!(check_calibration(&cal).is_empty());
    }

    #[test]
    fn bad_channels_are_flagged() {
        let mut cal = NodeCalibration::nominal(3, 1);
        let nominal = Sensor::LowGyro.nominal_slope_counts_per_si();
        cal.low_gyro.axes[0].slope_counts_per_si = -1.7 * nominal;
        // rpm taken for rad/s: a slope 60/2π ≈ 9.5 times too small
        cal.low_gyro.axes[1].slope_counts_per_si = nominal * core::f64::consts::TAU / 60.0;
        cal.low_gyro.axes[2].slope_counts_per_si = f64::NAN;
        cal.high_gyro.axes[0].offset_counts = 700.0;
        cal.high_gyro.axes[1].offset_counts = -3.0;
        cal.high_gyro.axes[2].offset_sigma_counts = Some(4.5);
        cal.high_acc = SensorCal::nominal(Sensor::HighAcc);
        cal.mounting = mounted_off_by(38.5);
        let f = check_calibration(&cal);
        assert_eq!(
            codes(&f),
            [
                "offset_unusual",
                "offset_implausible",
                "offset_sigma_unusual",
                "slope_unusual",
                "slope_implausible",
                "slope_not_finite",
                "mounting_implausible",
            ]
        );
        assert_eq!(f[0].subject, "node 3 high gyro x");
        assert!((f[3].value - 1.7).abs() < 1e-9, "ratio {}", f[3].value);
        assert_eq!(f[6].subject, "node 3 mounting");
        assert!(inputs_wrong(&f));
        assert!(!inputs_wrong(
            f.iter().filter(|f| f.severity == Severity::Notice)
        ));
    }

    #[test]
    fn rig_fit_precision() {
        let fit = |precision_pct: f64| ChannelFit {
            sensor: Sensor::LowGyro,
            axis: 2,
            procedure: "turntable",
            channel: SensorCal::nominal(Sensor::LowGyro).axes[2],
            steps_used: 6,
            steps_excluded: 0,
            offset_std_error_counts: 0.1,
            precision_pct,
            worst_residual_si: 0.001,
        };
        assert!(check_channel_fit("node 7", &fit(0.15)).is_empty());
        let f = check_channel_fit("node 7", &fit(1.8));
        assert_eq!(codes(&f), ["fit_precision_unusual"]);
        assert_eq!(f[0].subject, "node 7 low gyro z");
        assert_eq!(
            codes(&check_channel_fit("node 7", &fit(f64::NAN))),
            ["fit_precision_not_finite"]
        );
    }

    #[test]
    fn dates_and_calibration_age() {
        assert_eq!(days_from_iso_date("1970-01-01"), Ok(0));
        assert_eq!(days_from_iso_date("2000-03-01"), Ok(11_017));
        assert_eq!(days_from_iso_date("2024-02-29T10:00:00Z"), Ok(19_782));
        for bad in [
            "2023-02-29",
            "2024-13-01",
            "24-01-01",
            "2024-01-01-01",
            "",
            "2024-1-01",
        ] {
            assert!(days_from_iso_date(bad).is_err(), "{bad}");
        }
        let age = |cal: Option<&str>| check_calibration_age("node 3", cal, "2025-06-30");
        assert!(age(Some("2025-04-01T09:00:00Z")).unwrap().is_empty());
        let f = age(Some("2025-01-15T09:00:00Z")).unwrap();
        assert_eq!(codes(&f), ["calibration_old"]);
        assert_eq!((f[0].value, f[0].severity), (166.0, Severity::Notice));
        let f = age(Some("2026-01-15T09:00:00Z")).unwrap();
        assert!(f[0].value < 0.0 && f[0].message.contains("after the session"));
        assert_eq!(codes(&age(None).unwrap()), ["calibration_missing"]);
        assert!(age(Some("yesterday")).is_err());
        assert!(check_calibration_age("n", None, "30/06/2025").is_err());
    }

    proptest! {
        #[test]
        fn checks_never_panic(
            x in prop::num::f64::ANY,
            y in prop::num::f64::ANY,
            z in prop::num::f64::ANY,
            text in ".{0,24}",
        ) {
            let mut cal = NodeCalibration::nominal(1, 1);
            cal.low_acc.axes[0] = ChannelCal {
                slope_counts_per_si: x,
                offset_counts: y,
                offset_sigma_counts: Some(z),
            };
            cal.mounting = mounted_off_by(x);
            let _ = check_calibration(&cal);
            let _ = check_alignment("n", &alignment(x, y, z), &AxisMap::IDENTITY);
            let _ = check_calibration_age("n", Some(&text), "2025-01-01");
            let _ = days_from_iso_date(&text);
        }
    }
}
