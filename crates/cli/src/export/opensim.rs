//! `inkine export --format sto|mot`: a fused gesture for OpenSim.
//!
//! - `.sto`: the segment orientations as OpenSense reads IMU orientations
//!   (header `DataRate`, `DataType=Quaternion`, `version=3`,
//!   `OpenSimVersion`, `endheader`; tab-separated; a time column, then one
//!   column per IMU named like `pelvis_imu`, each cell `w,x,y,z`). Each
//!   column is a virtual IMU aligned with its segment's axes.
//! - `.mot`: the joint angles in degrees (header name, `version=1`, `nRows`,
//!   `nColumns`, `inDegrees=yes`, `endheader`), under OpenSim's coordinate
//!   names where one means the same rotation.
//!
//! Frames. OpenSim's ground is x forward, y up, z right; ours is x left,
//! y up, z forward. The rotation `R` taking our axes to OpenSim's is +90°
//! about y (x → −z, z → x; quaternion w = x … = (cos 45°, 0, sin 45°, 0)).
//! A segment's own axes are ours too (x left, y proximal, z anterior in the
//! neutral pose), so both sides turn: `q_opensim = R ⊗ q ⊗ R⁻¹`. Then the
//! neutral pose reads as the identity, as OpenSim bodies do (x anterior,
//! y up, z right, the ISB axes).
//!
//! Angles. The stored angles are ISB (Wu et al. 2005) in right-arm terms:
//! trunk, elbow and wrist Z–X′–Y″, shoulder Y–X′–Y″. OpenSim's models
//! (Rajagopal 2015, arm26) turn the same bodies in the same axes as Z–X–Y,
//! so: trunk → `lumbar_extension`, `lumbar_bending`, `lumbar_rotation`;
//! shoulder, re-sequenced to Z–X′–Y″ → `arm_flex_r`, `arm_add_r`,
//! `arm_rot_r` (wrapped to (−180°, 180°]: with the arm abducted near 90°,
//! as in a pitch, this sequence is near its gimbal lock and flexion and
//! rotation swing together), and as stored, Y–X′–Y″ → `elv_angle`,
//! `shoulder_elv`, `shoulder_rot` (the names of OpenSim's upper-extremity
//! model, which uses the ISB sequence; free of that lock); elbow → `elbow_flex_r`, `elbow_carrying_r` (no OpenSim
//! coordinate), `pro_sup_r`; wrist → `wrist_flex_r`, `wrist_dev_r`,
//! `wrist_rot_r` (no OpenSim coordinate). A left-handed thrower's columns
//! end in `_l`.

use anyhow::{Context, bail};
use inkine_fusion::angles::{from_yxy, wrap_pi, zxy};
use inkine_store::{JointSeries, SegmentPoseSeries};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use std::io::Write;

/// The OpenSim version the headers name.
pub const OPENSIM_VERSION: &str = "4.5";

/// Our world and segment axes to OpenSim's: +90° about y.
pub fn to_opensim() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2)
}

/// A segment-to-world orientation of ours as OpenSim's body-to-ground.
pub fn orientation_in_opensim(wxyz: [f64; 4]) -> UnitQuaternion<f64> {
    let q = UnitQuaternion::from_quaternion(Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]));
    let r = to_opensim();
    r * q * r.inverse()
}

/// The OpenSense IMU column of a segment; `side` is `r` or `l`.
fn imu_column(segment: &str, side: char) -> String {
    match segment {
        "waist" => "pelvis_imu".to_string(),
        "chest" => "torso_imu".to_string(),
        "upper_arm" => format!("humerus_{side}_imu"),
        "forearm" => format!("radius_{side}_imu"),
        "hand" => format!("hand_{side}_imu"),
        other => format!("{other}_imu"),
    }
}

/// The sample rate of a time column, Hz.
fn rate_hz(times_s: &[f64]) -> anyhow::Result<f64> {
    let (Some(first), Some(last)) = (times_s.first(), times_s.last()) else {
        bail!("no samples");
    };
    let span = last - first;
    if times_s.len() < 2 || span.is_nan() || span <= 0.0 {
        bail!("fewer than two distinct sample times");
    }
    Ok((times_s.len() - 1) as f64 / span)
}

/// Writes the `.sto` of `poses`; returns the rows written.
pub fn write_sto(
    poses: &[SegmentPoseSeries],
    side: char,
    out: &mut dyn Write,
) -> anyhow::Result<usize> {
    let n = poses.iter().map(|s| s.samples.len()).min().unwrap_or(0);
    if poses.is_empty() || n == 0 {
        bail!("no segment poses (fuse the gesture first)");
    }
    let times: Vec<f64> = poses[0].samples[..n]
        .iter()
        .map(|p| p.base_time_s)
        .collect();
    let rate = rate_hz(&times)?;
    writeln!(out, "DataRate={rate:.6}")?;
    writeln!(out, "DataType=Quaternion")?;
    writeln!(out, "version=3")?;
    writeln!(out, "OpenSimVersion={OPENSIM_VERSION}")?;
    writeln!(out, "endheader")?;
    let mut header = String::from("time");
    for s in poses {
        header.push('\t');
        header.push_str(&imu_column(&s.segment, side));
    }
    writeln!(out, "{header}")?;
    for (k, t) in times.iter().enumerate() {
        let mut line = format!("{t:.6}");
        for s in poses {
            let q = orientation_in_opensim(s.samples[k].orientation_wxyz);
            line.push_str(&format!("\t{:.8},{:.8},{:.8},{:.8}", q.w, q.i, q.j, q.k));
        }
        writeln!(out, "{line}")?;
    }
    Ok(n)
}

/// The `.mot` columns of one stored joint (degrees, one `Vec` per column).
fn joint_columns(j: &JointSeries, side: char) -> Vec<(String, Vec<f64>)> {
    let column = |name: String, f: &dyn Fn([f64; 3]) -> f64| -> (String, Vec<f64>) {
        let c = j
            .samples
            .iter()
            .map(|s| f(s.angle_rad).to_degrees())
            .collect();
        (name, c)
    };
    let sided = |name: &str| format!("{name}_{side}");
    match j.joint.as_str() {
        "trunk" => vec![
            column("lumbar_extension".into(), &|a| a[0]),
            column("lumbar_bending".into(), &|a| a[1]),
            column("lumbar_rotation".into(), &|a| a[2]),
        ],
        "shoulder" => {
            let zxy_of = |a: [f64; 3]| zxy(&from_yxy(a));
            vec![
                column(sided("arm_flex"), &|a| wrap_pi(zxy_of(a)[0])),
                column(sided("arm_add"), &|a| wrap_pi(zxy_of(a)[1])),
                column(sided("arm_rot"), &|a| wrap_pi(zxy_of(a)[2])),
                column("elv_angle".into(), &|a| a[0]),
                column("shoulder_elv".into(), &|a| a[1]),
                column("shoulder_rot".into(), &|a| a[2]),
            ]
        }
        "elbow" => vec![
            column(sided("elbow_flex"), &|a| a[0]),
            column(sided("elbow_carrying"), &|a| a[1]),
            column(sided("pro_sup"), &|a| a[2]),
        ],
        "wrist" => vec![
            column(sided("wrist_flex"), &|a| a[0]),
            column(sided("wrist_dev"), &|a| a[1]),
            column(sided("wrist_rot"), &|a| a[2]),
        ],
        _ => Vec::new(),
    }
}

/// Writes the `.mot` of `joints` under the name `name`; returns the rows.
pub fn write_mot(
    joints: &[JointSeries],
    side: char,
    name: &str,
    out: &mut dyn Write,
) -> anyhow::Result<usize> {
    let times: Vec<f64> = joints
        .iter()
        .find(|j| j.joint == "shoulder")
        .or_else(|| joints.first())
        .map(|j| j.samples.iter().map(|s| s.base_time_s).collect())
        .unwrap_or_default();
    let columns: Vec<(String, Vec<f64>)> =
        joints.iter().flat_map(|j| joint_columns(j, side)).collect();
    if times.is_empty() || columns.is_empty() {
        bail!("no joint angles (fuse the gesture first)");
    }
    let n = columns
        .iter()
        .map(|(_, c)| c.len())
        .min()
        .unwrap_or(0)
        .min(times.len());
    writeln!(out, "{name}")?;
    writeln!(out, "version=1")?;
    writeln!(out, "nRows={n}")?;
    writeln!(out, "nColumns={}", columns.len() + 1)?;
    writeln!(out, "inDegrees=yes")?;
    writeln!(out, "endheader")?;
    let mut header = String::from("time");
    for (c, _) in &columns {
        header.push('\t');
        header.push_str(c);
    }
    writeln!(out, "{header}")?;
    for (k, t) in times.iter().take(n).enumerate() {
        let mut line = format!("{t:.6}");
        for (_, c) in &columns {
            line.push_str(&format!("\t{:.6}", c[k]));
        }
        writeln!(out, "{line}").context("writing the .mot")?;
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn our_axes_land_on_opensims() {
        let r = to_opensim();
        // x left → −z (OpenSim z is right), y up → y, z forward → x
        assert!((r * Vector3::x() + Vector3::z()).norm() < 1e-12);
        assert!((r * Vector3::y() - Vector3::y()).norm() < 1e-12);
        assert!((r * Vector3::z() - Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn a_turn_about_our_vertical_stays_a_turn_about_opensims() {
        // the athlete turning to face their left: 90° about +y in both frames
        let turn = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.5);
        let q = orientation_in_opensim([turn.w, turn.i, turn.j, turn.k]);
        assert!(q.angle_to(&turn) < 1e-12);
        // a forward lean (about our x, the athlete's left) is about OpenSim's −z
        let lean = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3);
        let q = orientation_in_opensim([lean.w, lean.i, lean.j, lean.k]);
        let expect = UnitQuaternion::from_axis_angle(&-Vector3::z_axis(), 0.3);
        assert!(q.angle_to(&expect) < 1e-12);
    }

    #[test]
    fn the_shoulder_resequences_to_the_same_rotation() {
        let yxy = [0.4, 1.2, -0.7];
        let z = zxy(&from_yxy(yxy));
        let back = inkine_fusion::angles::from_zxy(z);
        assert!((back - from_yxy(yxy)).norm() < 1e-12);
    }
}
