//! Rig calibration sessions: what an operator brings back from the bench
//! (the node's SD image of the session and a step sheet saying what the rig
//! did when) turned into a complete [`NodeCalibration`] with the fits of
//! [`crate::procedure`].
//!
//! # The step sheet (JSON)
//!
//! One sheet per SD image; a node's calibration may take several (static
//! poses on one card, turntable and drill on others). Windows are node
//! time in milliseconds, half-open `[start, end)`, as the decoder unwraps
//! it (`inkine log inspect` shows a card's span); they should leave out the
//! moments the rig is being moved, the fits refuse a step that is not
//! steady.
//!
//! ```json
//! {
//!   "node": 3,
//!   "hardware_revision": 1,
//!   "image": "node3-rig-static.img",
//!   "steps": [
//!     { "window_ms": [50, 2995], "procedure": "static", "axis": "x", "g": 1.0 },
//!     { "window_ms": [3050, 5995], "procedure": "static", "axis": "x", "g": 0.0 },
//!     { "window_ms": [6050, 8995], "procedure": "turntable", "axis": "z",
//!       "tachometer_rpm": 133.7, "stripes": 4 },
//!     { "window_ms": [9050, 11995], "procedure": "drill", "axis": "-y",
//!       "radial_axis": "z", "tachometer_rpm": 1666.7, "radius_m": 0.032 }
//!   ]
//! }
//! ```
//!
//! - `node`: the node id in the image's block headers. `hardware_revision`
//!   (optional): checked against the revision the node logged, used when it
//!   logged none (default 1). `image`: the SD image, relative to the sheet
//!   (the command line opens it; this module takes decoded records).
//! - Axes are node axes `x`, `y`, `z`, optionally signed (`+x`, `-z`).
//! - `static`: the node at rest with `axis` pointing up (`g` = +1: the
//!   specific force along it is +1 g), horizontal (0) or down (−1), or
//!   ±0.707 on a 45° fixture. Fits the low-range accelerometer's axis.
//! - `turntable`: spinning about `axis` (right-hand sense; a negative
//!   `tachometer_rpm` or a negated axis for the other way); the tachometer
//!   reads `stripes` × platter rpm. Fits the low-range gyroscope's axis.
//! - `drill`: spinning about `axis` as for the turntable (`stripes`
//!   defaults to 1), with node axis `radial_axis` pointing away from the
//!   spin axis and the node's centre `radius_m` from it. Fits the
//!   high-range gyroscope's `axis` and the high-range accelerometer's
//!   `radial_axis` (centripetal −ω²r along it).
//!
//! Every one of the twelve channels needs steps: three static poses per
//! axis, three turntable runs per axis, four drill runs per axis and per
//! radial axis. Steps with zero reference (0 g, 0 rpm) also give the
//! offset's at-rest sigma (NODE_OFFSET_DATA). The magnetometer keeps its
//! datasheet scale and the mounting its nominal map: the alignment pose
//! ([`crate::procedure::align_node`]) measures that separately.

use crate::assemble::logged_hardware_revision;
use crate::error::{FitError, ModelError, Sign};
use crate::model::{AXIS_NAMES, ChannelCal, NodeCalibration, Sensor, at_adc_limit};
use crate::procedure::{
    OffsetSettings, RateFitSettings, RateRun, SpinFitSettings, SpinRun, StaticFitSettings,
    StaticPose, fit_acc_centripetal, fit_acc_static, fit_gyro_rate, recalibrate_offset,
};
use crate::recording::channel_counts;
use inkine_protocol::{Record, TimedRecord};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::PathBuf;

/// A node axis with a sign, written `x`, `+y` or `-z` in a sheet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct RigAxis {
    /// Node axis: 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Whether the sheet means the axis' negative side.
    pub negated: bool,
}

impl RigAxis {
    /// +1.0, or −1.0 for a negated axis.
    pub fn sign(self) -> f64 {
        if self.negated { -1.0 } else { 1.0 }
    }
}

impl TryFrom<String> for RigAxis {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl std::str::FromStr for RigAxis {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let t = s.trim();
        let (negated, name) = match t.as_bytes().first() {
            Some(b'-') => (true, &t[1..]),
            Some(b'+') => (false, &t[1..]),
            _ => (false, t),
        };
        let axis = AXIS_NAMES
            .iter()
            .position(|a| a.eq_ignore_ascii_case(name))
            .ok_or_else(|| format!("axis {s:?}: one of x, y, z, optionally signed (-x, +y)"))?;
        Ok(Self { axis, negated })
    }
}

impl From<RigAxis> for String {
    fn from(a: RigAxis) -> Self {
        a.to_string()
    }
}

impl fmt::Display for RigAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.negated {
            f.write_str("-")?;
        }
        f.write_str(AXIS_NAMES[self.axis.min(2)])
    }
}

fn one() -> u32 {
    1
}

/// What the operator knows about one step: the procedure and its reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "procedure", rename_all = "snake_case")]
pub enum RigReference {
    /// At rest with `axis` up (+1 g), horizontal (0) or down (−1).
    Static {
        /// The axis under test.
        axis: RigAxis,
        /// Specific force along `axis`, g.
        g: f64,
    },
    /// A turntable run about `axis`.
    Turntable {
        /// The spin axis (right-hand sense).
        axis: RigAxis,
        /// Tachometer reading, rpm (stripes × platter rpm; negative for the
        /// other sense).
        tachometer_rpm: f64,
        /// Reflective stripes on the platter.
        stripes: u32,
    },
    /// A drill run about `axis` with `radial_axis` pointing outward.
    Drill {
        /// The spin axis (right-hand sense).
        axis: RigAxis,
        /// The node axis pointing away from the spin axis.
        radial_axis: RigAxis,
        /// Tachometer reading, rpm (negative for the other sense).
        tachometer_rpm: f64,
        /// Spin axis to node centre, m.
        radius_m: f64,
        /// Stripes the tachometer reads (1 unless given).
        #[serde(default = "one")]
        stripes: u32,
    },
}

impl RigReference {
    /// The procedure's name as in the sheet.
    pub fn procedure(&self) -> &'static str {
        match self {
            Self::Static { .. } => "static",
            Self::Turntable { .. } => "turntable",
            Self::Drill { .. } => "drill",
        }
    }
}

/// One step of a sheet.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RigSheetStep {
    /// Node-time window, ms, `[start, end)`.
    pub window_ms: [u64; 2],
    /// What the rig did.
    #[serde(flatten)]
    pub reference: RigReference,
}

/// The operator's sheet for one SD image of a calibration session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RigSheet {
    /// The node (block header id).
    pub node: u8,
    /// The node's hardware revision, if the operator knows it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hardware_revision: Option<u32>,
    /// The SD image, relative to the sheet's folder.
    pub image: PathBuf,
    /// The steps, in any order.
    pub steps: Vec<RigSheetStep>,
}

impl RigSheet {
    /// Checks what can be checked without the image: windows, references.
    /// `name` names the sheet in errors.
    pub fn validate(&self, name: &str) -> Result<(), RigError> {
        if self.steps.is_empty() {
            return Err(RigError::BadStep {
                sheet: name.to_owned(),
                step: 0,
                why: "the sheet has no steps".into(),
            });
        }
        for (i, s) in self.steps.iter().enumerate() {
            let bad = |why: String| RigError::BadStep {
                sheet: name.to_owned(),
                step: i + 1,
                why,
            };
            let [a, b] = s.window_ms;
            if a >= b {
                return Err(bad(format!("window [{a}, {b}) ms is empty")));
            }
            match s.reference {
                RigReference::Static { g, .. } => {
                    if !g.is_finite() || g.abs() > 1.0 + 1e-9 {
                        return Err(bad(format!("g = {g}: a static pose is within ±1 g")));
                    }
                }
                RigReference::Turntable {
                    tachometer_rpm,
                    stripes,
                    ..
                } => {
                    if !tachometer_rpm.is_finite() || stripes == 0 {
                        return Err(bad(format!(
                            "tachometer {tachometer_rpm} rpm over {stripes} stripes"
                        )));
                    }
                }
                RigReference::Drill {
                    axis,
                    radial_axis,
                    tachometer_rpm,
                    radius_m,
                    stripes,
                } => {
                    if axis.axis == radial_axis.axis {
                        return Err(bad(format!(
                            "radial axis {radial_axis} is the spin axis {axis}"
                        )));
                    }
                    if !tachometer_rpm.is_finite() || stripes == 0 {
                        return Err(bad(format!(
                            "tachometer {tachometer_rpm} rpm over {stripes} stripes"
                        )));
                    }
                    if !(radius_m.is_finite() && radius_m > 0.0) {
                        return Err(bad(format!("radius {radius_m} m")));
                    }
                }
            }
        }
        Ok(())
    }
}

/// One decoded SD image with its sheet.
#[derive(Debug, Clone, Copy)]
pub struct RigRecording<'a> {
    /// How errors name the sheet (its file name).
    pub name: &'a str,
    /// The sheet.
    pub sheet: &'a RigSheet,
    /// The image's decoded records.
    pub records: &'a [TimedRecord],
}

/// The procedures' settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigSettings {
    /// Static poses (low-range accelerometer).
    pub static_poses: StaticFitSettings,
    /// Turntable runs (low-range gyroscope).
    pub turntable: RateFitSettings,
    /// Drill runs, rate (high-range gyroscope).
    pub drill_rate: RateFitSettings,
    /// Drill runs, centripetal (high-range accelerometer).
    pub drill_acc: SpinFitSettings,
    /// The at-rest sigma of zero-reference steps.
    pub offset: OffsetSettings,
    /// Largest fraction of a static step's samples at the ADC limits.
    pub max_saturated_fraction: f64,
}

impl Default for RigSettings {
    fn default() -> Self {
        Self {
            static_poses: StaticFitSettings::default(),
            turntable: RateFitSettings::turntable(),
            drill_rate: RateFitSettings::drill(),
            drill_acc: SpinFitSettings::default(),
            offset: OffsetSettings::default(),
            max_saturated_fraction: 0.0,
        }
    }
}

/// What the procedure needs for a channel.
fn needs(sensor: Sensor) -> &'static str {
    match sensor {
        Sensor::LowAcc => "static poses of the axis (+1, 0, −1 g)",
        Sensor::LowGyro => "turntable runs about the axis",
        Sensor::HighGyro => "drill runs about the axis",
        Sensor::HighAcc => "drill runs with the axis radial",
    }
}

fn uncovered_text(missing: &[(Sensor, usize)]) -> String {
    missing
        .iter()
        .map(|&(s, a)| format!("{} {} (needs {})", s.name(), AXIS_NAMES[a.min(2)], needs(s)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why a rig session gave no calibration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    /// No sheets at all.
    #[error("no calibration recordings")]
    NoRecordings,
    /// The sheets are for different nodes.
    #[error("{sheet}: the sheet is for node {other}, the others for node {first}")]
    MixedNodes {
        /// The sheet that differs.
        sheet: String,
        /// The first sheet's node.
        first: u8,
        /// This sheet's node.
        other: u8,
    },
    /// A step the sheet itself gets wrong.
    #[error("{sheet}, step {step}: {why}")]
    BadStep {
        /// The sheet.
        sheet: String,
        /// Step number, from 1 (0: the sheet as a whole).
        step: usize,
        /// What is wrong.
        why: String,
    },
    /// The image holds nothing of the sheet's node.
    #[error("{sheet}: the image holds no IMU records of node {node} (nodes found: {found:?})")]
    NodeNotInLog {
        /// The sheet.
        sheet: String,
        /// The sheet's node.
        node: u8,
        /// Nodes the image does hold.
        found: Vec<u8>,
    },
    /// A step's window lies (partly) outside the node's records.
    #[error(
        "{sheet}, step {step}: window [{start_ms}, {end_ms}) ms is outside the log's node time [{log_start_ms}, {log_end_ms}) ms"
    )]
    WindowOutsideLog {
        /// The sheet.
        sheet: String,
        /// Step number, from 1.
        step: usize,
        /// Window start, node ms.
        start_ms: u64,
        /// Window end, node ms.
        end_ms: u64,
        /// First IMU record of the node, node ms.
        log_start_ms: u64,
        /// One past its last, node ms.
        log_end_ms: u64,
    },
    /// A static step with samples at the ADC limits: the reading is unknown.
    #[error(
        "{sheet}, step {step}: {} {} has {count} of {total} samples saturated",
        sensor.name(),
        AXIS_NAMES[*axis]
    )]
    SaturatedStep {
        /// The sheet.
        sheet: String,
        /// Step number, from 1.
        step: usize,
        /// The sensor.
        sensor: Sensor,
        /// Its axis.
        axis: usize,
        /// Saturated samples.
        count: usize,
        /// All samples.
        total: usize,
    },
    /// Channels no step exercises.
    #[error("cannot fit {}", uncovered_text(missing))]
    NotCovered {
        /// (sensor, axis) of each.
        missing: Vec<(Sensor, usize)>,
    },
    /// A channel's fit refused its steps.
    #[error("{} axis {axis}", sensor.name())]
    Fit {
        /// The sensor.
        sensor: Sensor,
        /// Its axis.
        axis: usize,
        /// Why.
        source: FitError,
    },
    /// The sheet and the log disagree on the hardware revision.
    #[error("{sheet}: the sheet says hardware revision {sheet_revision}, the node logged {logged}")]
    RevisionMismatch {
        /// The sheet.
        sheet: String,
        /// The sheet's revision.
        sheet_revision: u32,
        /// The logged one.
        logged: u32,
    },
    /// The fitted model is unusable.
    #[error("fitted model")]
    Model(#[from] ModelError),
}

/// One fitted channel, for the operator.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelFit {
    /// The sensor.
    pub sensor: Sensor,
    /// Node axis, 0 = x.
    pub axis: usize,
    /// The procedure that fitted it.
    pub procedure: &'static str,
    /// The fitted channel (offset sigma from its zero-reference steps).
    pub channel: ChannelCal,
    /// Steps in the fit.
    pub steps_used: usize,
    /// Steps left out (saturated turntable and drill runs).
    pub steps_excluded: usize,
    /// Standard error of the offset, counts.
    pub offset_std_error_counts: f64,
    /// Relative standard error of the slope, %.
    pub precision_pct: f64,
    /// Largest residual, SI.
    pub worst_residual_si: f64,
}

/// A rig session's result.
#[derive(Debug, Clone, PartialEq)]
pub struct RigFit {
    /// The node's calibration: all four sensors, every axis.
    pub calibration: NodeCalibration,
    /// Per channel, in [`Sensor::ALL`] then axis order.
    pub channels: Vec<ChannelFit>,
}

/// A step's counts on one channel and its reference, SI.
struct Point {
    reference: Ref,
    counts: Vec<u16>,
}

enum Ref {
    /// Specific force along the axis, g.
    Pose { g: f64 },
    /// Rate about the axis, rad/s, as tachometer over stripes.
    Rate { tach_per_min: f64, stripes: u32 },
    /// Centripetal run.
    Spin {
        rpm: f64,
        radius_m: f64,
        toward_centre: Sign,
    },
}

impl Ref {
    /// A turntable or drill run about `axis` (its sign applied to the tachometer).
    fn rate(axis: RigAxis, tachometer_rpm: f64, stripes: u32) -> Self {
        Ref::Rate {
            tach_per_min: axis.sign() * tachometer_rpm,
            stripes,
        }
    }

    fn is_zero(&self) -> bool {
        match *self {
            Ref::Pose { g } => g == 0.0,
            Ref::Rate { tach_per_min, .. } => tach_per_min == 0.0,
            Ref::Spin { rpm, .. } => rpm == 0.0,
        }
    }
}

/// The node's IMU span in a recording: `[first, last + 1)` node ms.
fn imu_span(records: &[TimedRecord], node: u8) -> Option<(u64, u64)> {
    let mut span: Option<(u64, u64)> = None;
    for r in records.iter().filter(|r| r.node == node) {
        if matches!(r.record, Record::High(_) | Record::Low(_)) {
            let (a, b) = span.unwrap_or((r.time_ms, r.time_ms));
            span = Some((a.min(r.time_ms), b.max(r.time_ms)));
        }
    }
    span.map(|(a, b)| (a, b + 1))
}

fn sensor_index(s: Sensor) -> usize {
    Sensor::ALL.iter().position(|&x| x == s).unwrap_or(0)
}

/// Fits a node's calibration from its rig recordings.
pub fn fit_rig(
    recordings: &[RigRecording<'_>],
    settings: &RigSettings,
) -> Result<RigFit, RigError> {
    let first = recordings.first().ok_or(RigError::NoRecordings)?;
    let node = first.sheet.node;
    // points[sensor][axis]
    let mut points: [[Vec<Point>; 3]; 4] = Default::default();
    let mut revision: Option<u32> = None;
    for rec in recordings {
        let sheet = rec.sheet;
        if sheet.node != node {
            return Err(RigError::MixedNodes {
                sheet: rec.name.to_owned(),
                first: node,
                other: sheet.node,
            });
        }
        sheet.validate(rec.name)?;
        let (log_start_ms, log_end_ms) =
            imu_span(rec.records, node).ok_or_else(|| RigError::NodeNotInLog {
                sheet: rec.name.to_owned(),
                node,
                found: {
                    let mut ids: Vec<u8> = rec.records.iter().map(|r| r.node).collect();
                    ids.sort_unstable();
                    ids.dedup();
                    ids
                },
            })?;
        let logged = logged_hardware_revision(rec.records, node);
        match (sheet.hardware_revision, logged) {
            (Some(s), Some(l)) if s != l => {
                return Err(RigError::RevisionMismatch {
                    sheet: rec.name.to_owned(),
                    sheet_revision: s,
                    logged: l,
                });
            }
            (s, l) => revision = revision.or(l).or(s),
        }
        for (i, step) in sheet.steps.iter().enumerate() {
            let [start_ms, end_ms] = step.window_ms;
            if start_ms < log_start_ms || end_ms > log_end_ms {
                return Err(RigError::WindowOutsideLog {
                    sheet: rec.name.to_owned(),
                    step: i + 1,
                    start_ms,
                    end_ms,
                    log_start_ms,
                    log_end_ms,
                });
            }
            let counts = |sensor: Sensor, axis: usize| {
                channel_counts(rec.records, node, sensor, axis, start_ms..end_ms)
            };
            let mut add = |sensor: Sensor, axis: usize, reference: Ref| {
                points[sensor_index(sensor)][axis].push(Point {
                    reference,
                    counts: counts(sensor, axis),
                });
            };
            match step.reference {
                RigReference::Static { axis, g } => {
                    let c = counts(Sensor::LowAcc, axis.axis);
                    let saturated = c.iter().filter(|&&v| at_adc_limit(v)).count();
                    if saturated as f64 > settings.max_saturated_fraction * c.len() as f64 {
                        return Err(RigError::SaturatedStep {
                            sheet: rec.name.to_owned(),
                            step: i + 1,
                            sensor: Sensor::LowAcc,
                            axis: axis.axis,
                            count: saturated,
                            total: c.len(),
                        });
                    }
                    points[sensor_index(Sensor::LowAcc)][axis.axis].push(Point {
                        reference: Ref::Pose { g: axis.sign() * g },
                        counts: c,
                    });
                }
                RigReference::Turntable {
                    axis,
                    tachometer_rpm,
                    stripes,
                } => add(
                    Sensor::LowGyro,
                    axis.axis,
                    Ref::rate(axis, tachometer_rpm, stripes),
                ),
                RigReference::Drill {
                    axis,
                    radial_axis,
                    tachometer_rpm,
                    radius_m,
                    stripes,
                } => {
                    add(
                        Sensor::HighGyro,
                        axis.axis,
                        Ref::rate(axis, tachometer_rpm, stripes),
                    );
                    // an outward axis reads −ω²r: it points away from the centre
                    let toward_centre = if radial_axis.negated {
                        Sign::Positive
                    } else {
                        Sign::Negative
                    };
                    add(
                        Sensor::HighAcc,
                        radial_axis.axis,
                        Ref::Spin {
                            rpm: tachometer_rpm.abs() / f64::from(stripes),
                            radius_m,
                            toward_centre,
                        },
                    );
                }
            }
        }
    }
    let missing: Vec<(Sensor, usize)> = Sensor::ALL
        .iter()
        .flat_map(|&s| (0..3).map(move |a| (s, a)))
        .filter(|&(s, a)| points[sensor_index(s)][a].is_empty())
        .collect();
    if !missing.is_empty() {
        return Err(RigError::NotCovered { missing });
    }
    let mut cal = NodeCalibration::nominal(node, revision.unwrap_or(1));
    let mut channels = Vec::with_capacity(12);
    for sensor in Sensor::ALL {
        for (axis, pts) in points[sensor_index(sensor)].iter().enumerate() {
            let fit = fit_channel(node, sensor, axis, pts, settings)?;
            cal.sensor_mut(sensor).axes[axis] = fit.channel;
            channels.push(fit);
        }
    }
    cal.check()?;
    Ok(RigFit {
        calibration: cal,
        channels,
    })
}

fn fit_channel(
    node: u8,
    sensor: Sensor,
    axis: usize,
    pts: &[Point],
    settings: &RigSettings,
) -> Result<ChannelFit, RigError> {
    let what = format!("node {node} {} {}", sensor.name(), AXIS_NAMES[axis]);
    let err = |source| RigError::Fit {
        sensor,
        axis,
        source,
    };
    let (procedure, fit) = match sensor {
        Sensor::LowAcc => {
            let poses: Vec<StaticPose<'_>> = pts
                .iter()
                .filter_map(|p| match p.reference {
                    Ref::Pose { g } => Some(StaticPose {
                        reference_g: g,
                        counts: &p.counts,
                    }),
                    _ => None,
                })
                .collect();
            (
                "static",
                fit_acc_static(&what, &poses, &settings.static_poses),
            )
        }
        Sensor::LowGyro | Sensor::HighGyro => {
            let runs: Vec<RateRun<'_>> = pts
                .iter()
                .filter_map(|p| match p.reference {
                    Ref::Rate {
                        tach_per_min,
                        stripes,
                    } => Some(RateRun {
                        tach_per_min,
                        stripes,
                        counts: &p.counts,
                    }),
                    _ => None,
                })
                .collect();
            if sensor == Sensor::LowGyro {
                (
                    "turntable",
                    fit_gyro_rate(&what, &runs, &settings.turntable),
                )
            } else {
                ("drill", fit_gyro_rate(&what, &runs, &settings.drill_rate))
            }
        }
        Sensor::HighAcc => {
            let runs: Vec<SpinRun<'_>> = pts
                .iter()
                .filter_map(|p| match p.reference {
                    Ref::Spin {
                        rpm,
                        radius_m,
                        toward_centre,
                    } => Some(SpinRun {
                        rpm,
                        radius_m,
                        axis_toward_centre: toward_centre,
                        static_m_s2: 0.0,
                        counts: &p.counts,
                    }),
                    _ => None,
                })
                .collect();
            (
                "drill",
                fit_acc_centripetal(&what, &runs, &settings.drill_acc),
            )
        }
    };
    let fit = fit.map_err(err)?;
    // The at-rest sigma over the zero-reference steps (NODE_OFFSET_DATA);
    // the offset itself stays the line's intercept, which every step informs.
    let rest: Vec<u16> = pts
        .iter()
        .filter(|p| p.reference.is_zero())
        .flat_map(|p| p.counts.iter().copied())
        .collect();
    let mut channel = fit.channel;
    if !rest.is_empty() {
        let r = recalibrate_offset(
            &format!("{what} (at rest)"),
            &fit.channel,
            &rest,
            0.0,
            &settings.offset,
        )
        .map_err(err)?;
        channel.offset_sigma_counts = r.channel.offset_sigma_counts;
    }
    Ok(ChannelFit {
        sensor,
        axis,
        procedure,
        channel,
        steps_used: fit.points.len(),
        steps_excluded: fit.excluded.len(),
        offset_std_error_counts: fit.offset_std_error_counts,
        precision_pct: fit.quality.precision_pct,
        worst_residual_si: fit.quality.worst_residual_si,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use inkine_protocol::ImuRecord;

    const NODE: u8 = 7;
    const STEP_MS: u64 = 400;

    /// The truth: every channel a little off nominal, low acc y reversed.
    fn truth() -> NodeCalibration {
        let mut cal = NodeCalibration::nominal(NODE, 1);
        for (k, sensor) in Sensor::ALL.into_iter().enumerate() {
            for axis in 0..3 {
                let c = &mut cal.sensor_mut(sensor).axes[axis];
                let sign = if sensor == Sensor::LowAcc && axis == 1 {
                    -1.0
                } else {
                    1.0
                };
                c.slope_counts_per_si *=
                    sign * (1.0 + 0.01 * (k as f64 - 1.5) + 0.004 * axis as f64);
                c.offset_counts = 505.0 + 3.0 * k as f64 + axis as f64;
            }
        }
        cal
    }

    fn step(i: u64, reference: RigReference) -> RigSheetStep {
        RigSheetStep {
            window_ms: [i * STEP_MS + 20, (i + 1) * STEP_MS],
            reference,
        }
    }

    fn axis(s: &str) -> RigAxis {
        s.parse().unwrap()
    }

    /// Every channel covered; some axes given negated, as an operator may.
    fn full_sheet() -> RigSheet {
        let mut refs = Vec::new();
        for a in ["x", "-y", "z"] {
            for g in [1.0, 0.0, -1.0] {
                refs.push(RigReference::Static { axis: axis(a), g });
            }
        }
        for a in ["x", "y", "-z"] {
            for rpm in [0.0, 133.3, -133.3, 200.0] {
                refs.push(RigReference::Turntable {
                    axis: axis(a),
                    tachometer_rpm: rpm,
                    stripes: 4,
                });
            }
        }
        for (a, r) in [("x", "y"), ("-y", "-z"), ("z", "x")] {
            for rpm in [0.0, 500.0, -1000.0, 1500.0] {
                refs.push(RigReference::Drill {
                    axis: axis(a),
                    radial_axis: axis(r),
                    tachometer_rpm: rpm,
                    radius_m: 0.032,
                    stripes: 1,
                });
            }
        }
        RigSheet {
            node: NODE,
            hardware_revision: None,
            image: "rig.img".into(),
            steps: refs
                .into_iter()
                .enumerate()
                .map(|(i, r)| step(i as u64, r))
                .collect(),
        }
    }

    /// What the node logs during the sheet's steps under `cal`: one high
    /// and one low record per ms, the counts dithered uniformly over one
    /// LSB so that averages resolve below it.
    fn records(sheet: &RigSheet, cal: &NodeCalibration) -> Vec<TimedRecord> {
        let mut out = Vec::new();
        let end = sheet
            .steps
            .iter()
            .map(|s| s.window_ms[1])
            .max()
            .unwrap_or(0);
        for t in 0..end {
            // value_si[sensor][axis]
            let mut v = [[0.0f64; 3]; 4];
            if let Some(s) = sheet
                .steps
                .iter()
                .find(|s| (s.window_ms[0] - 20..s.window_ms[1]).contains(&t))
            {
                let g0 = crate::model::STANDARD_GRAVITY_M_S2;
                match s.reference {
                    RigReference::Static { axis, g } => v[1][axis.axis] = axis.sign() * g * g0,
                    RigReference::Turntable {
                        axis,
                        tachometer_rpm,
                        stripes,
                    } => {
                        v[3][axis.axis] = axis.sign() * tachometer_rpm / f64::from(stripes)
                            * std::f64::consts::TAU
                            / 60.0;
                    }
                    RigReference::Drill {
                        axis,
                        radial_axis,
                        tachometer_rpm,
                        radius_m,
                        stripes,
                    } => {
                        let w = axis.sign() * tachometer_rpm / f64::from(stripes)
                            * std::f64::consts::TAU
                            / 60.0;
                        v[2][axis.axis] = w;
                        v[0][radial_axis.axis] = -radial_axis.sign() * w * w * radius_m;
                    }
                }
            }
            let dither = ((t * 7919) % 100) as f64 / 100.0 - 0.495;
            let counts = |sensor: Sensor| -> [u16; 3] {
                let k = sensor_index(sensor);
                [0, 1, 2].map(|a| {
                    cal.sensor(sensor).axes[a]
                        .to_adc(v[k][a] + dither / cal.sensor(sensor).axes[a].slope_counts_per_si)
                })
            };
            let imu = |acc: Sensor, gyro: Sensor| ImuRecord {
                gyro: counts(gyro),
                acc: counts(acc),
                timestamp_ms: t as u16,
            };
            out.push(TimedRecord {
                node: NODE,
                time_ms: t,
                record: Record::High(imu(Sensor::HighAcc, Sensor::HighGyro)),
            });
            out.push(TimedRecord {
                node: NODE,
                time_ms: t,
                record: Record::Low(imu(Sensor::LowAcc, Sensor::LowGyro)),
            });
        }
        out
    }

    fn fit(sheet: &RigSheet, recs: &[TimedRecord]) -> Result<RigFit, RigError> {
        fit_rig(
            &[RigRecording {
                name: "rig.json",
                sheet,
                records: recs,
            }],
            &RigSettings::default(),
        )
    }

    #[test]
    fn axes_parse_with_signs() {
        assert_eq!(
            axis("x"),
            RigAxis {
                axis: 0,
                negated: false
            }
        );
        assert_eq!(
            axis("+Y"),
            RigAxis {
                axis: 1,
                negated: false
            }
        );
        assert_eq!(
            axis(" -z"),
            RigAxis {
                axis: 2,
                negated: true
            }
        );
        assert!("w".parse::<RigAxis>().is_err());
        assert!("--x".parse::<RigAxis>().is_err());
        assert_eq!(axis("-z").to_string(), "-z");
    }

    #[test]
    fn sheet_json_round_trips_and_reads_the_documented_form() {
        let sheet = full_sheet();
        let text = serde_json::to_string(&sheet).unwrap();
        let back: RigSheet = serde_json::from_str(&text).unwrap();
        assert_eq!(back, sheet);
        let doc = r#"{ "node": 3, "image": "a.img", "steps": [
            { "window_ms": [50, 2995], "procedure": "static", "axis": "x", "g": 1.0 },
            { "window_ms": [9050, 11995], "procedure": "drill", "axis": "-y",
              "radial_axis": "z", "tachometer_rpm": 1666.7, "radius_m": 0.032 } ] }"#;
        let s: RigSheet = serde_json::from_str(doc).unwrap();
        assert_eq!(s.hardware_revision, None);
        assert!(matches!(
            s.steps[1].reference,
            RigReference::Drill {
                stripes: 1,
                axis: RigAxis {
                    axis: 1,
                    negated: true
                },
                ..
            }
        ));
        assert!(s.validate("a.json").is_ok());
        let bad_axis = doc.replace("\"-y\"", "\"q\"");
        assert!(serde_json::from_str::<RigSheet>(&bad_axis).is_err());
        let bad_procedure = doc.replace("\"static\"", "\"wobble\"");
        assert!(serde_json::from_str::<RigSheet>(&bad_procedure).is_err());
    }

    #[test]
    fn validation_names_the_step() {
        let mut s = full_sheet();
        s.steps[4].window_ms = [900, 900];
        assert!(matches!(
            s.validate("x.json"),
            Err(RigError::BadStep { step: 5, .. })
        ));
        let mut s = full_sheet();
        let n = s.steps.len();
        if let RigReference::Drill { radial_axis, .. } = &mut s.steps[n - 1].reference {
            *radial_axis = axis("-z");
        }
        let e = s.validate("x.json").unwrap_err();
        assert!(e.to_string().contains(&format!("step {n}")), "{e}");
        let mut s = full_sheet();
        s.steps[0].reference = RigReference::Static {
            axis: axis("x"),
            g: 1.5,
        };
        assert!(s.validate("x.json").is_err());
    }

    #[test]
    fn recovers_every_channel_of_a_noise_free_node() {
        let sheet = full_sheet();
        let cal = truth();
        let recs = records(&sheet, &cal);
        let fit = fit(&sheet, &recs).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(fit.channels.len(), 12);
        for c in &fit.channels {
            let t = &cal.sensor(c.sensor).axes[c.axis];
            let rel = (c.channel.slope_counts_per_si / t.slope_counts_per_si - 1.0).abs();
            let off = (c.channel.offset_counts - t.offset_counts).abs();
            assert!(
                rel < 1e-3 && off < 0.2,
                "{:?} {}: slope {rel:e}, offset {off}",
                c.sensor,
                c.axis
            );
            assert!(
                c.channel.offset_sigma_counts.is_some_and(|s| s < 1.0),
                "{c:?}"
            );
            assert_eq!(fit.calibration.sensor(c.sensor).axes[c.axis], c.channel);
        }
        assert_eq!(fit.calibration.node, NODE);
    }

    #[test]
    fn missing_axes_are_named() {
        let mut sheet = full_sheet();
        sheet.steps.retain(|s| {
            !matches!(
                s.reference,
                RigReference::Turntable {
                    axis: RigAxis { axis: 1, .. },
                    ..
                }
            )
        });
        sheet
            .steps
            .retain(|s| !matches!(s.reference, RigReference::Drill { .. }));
        let recs = records(&sheet, &truth());
        let e = fit(&sheet, &recs).unwrap_err();
        let RigError::NotCovered { missing } = &e else {
            panic!("{e}")
        };
        assert_eq!(missing.len(), 7, "{e}");
        assert!(missing.contains(&(Sensor::LowGyro, 1)));
        assert!(
            e.to_string().contains("low gyro y (needs turntable runs"),
            "{e}"
        );
        assert!(
            e.to_string()
                .contains("high acc x (needs drill runs with the axis radial"),
            "{e}"
        );
    }

    #[test]
    fn windows_outside_the_log_and_other_nodes_are_refused() {
        let sheet = full_sheet();
        let recs = records(&sheet, &truth());
        let mut late = sheet.clone();
        let n = late.steps.len();
        late.steps[n - 1].window_ms[1] += 5000;
        let e = fit(&late, &recs).unwrap_err();
        assert!(
            matches!(e, RigError::WindowOutsideLog { step, .. } if step == n),
            "{e}"
        );
        let mut other = sheet.clone();
        other.node = 9;
        let e = fit(&other, &recs).unwrap_err();
        assert!(
            matches!(&e, RigError::NodeNotInLog { node: 9, found, .. } if found == &vec![NODE]),
            "{e}"
        );
        let e = fit_rig(
            &[
                RigRecording {
                    name: "a.json",
                    sheet: &sheet,
                    records: &recs,
                },
                RigRecording {
                    name: "b.json",
                    sheet: &other,
                    records: &recs,
                },
            ],
            &RigSettings::default(),
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                RigError::MixedNodes {
                    first: NODE,
                    other: 9,
                    ..
                }
            ),
            "{e}"
        );
        assert!(matches!(
            fit_rig(&[], &RigSettings::default()),
            Err(RigError::NoRecordings)
        ));
    }

    #[test]
    fn a_saturated_pose_is_refused() {
        let sheet = full_sheet();
        let mut cal = truth();
        // an offset near the rail: +1 g on z clips at 1023
        cal.low_acc.axes[2].offset_counts = 1000.0;
        let recs = records(&sheet, &cal);
        let e = fit(&sheet, &recs).unwrap_err();
        assert!(
            matches!(
                e,
                RigError::SaturatedStep {
                    sensor: Sensor::LowAcc,
                    axis: 2,
                    step: 7,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn a_wrong_reference_fails_the_fit_with_its_channel() {
        let mut sheet = full_sheet();
        // the operator wrote +1 g for the pose that was −1 g on x
        sheet.steps[2].reference = RigReference::Static {
            axis: axis("x"),
            g: 0.5,
        };
        let recs = records(&full_sheet(), &truth());
        let e = fit(&sheet, &recs).unwrap_err();
        assert!(
            matches!(
                e,
                RigError::Fit {
                    sensor: Sensor::LowAcc,
                    axis: 0,
                    ..
                }
            ),
            "{e}"
        );
    }
}
