//! From the database to a [`Figure`]: a gesture's raw or calibrated node
//! samples per node and axis, or its fused joint angles, forces and torques
//! per joint and axis, with the thesis' titles and the project's units.
//!
//! Time on every figure is base-station time from the gesture window's
//! start (`PLAYER_GESTURES.START_BASE_S`), so figures of one gesture share
//! their zero whatever they show.

use super::figure::{Figure, Panel, Series};
use crate::args::PlotWhat;
use anyhow::{Context, anyhow};
use inkine_store::{CalibTable, Gesture, ImuRange, JointSeries, Store};

/// What to draw and of which parts.
#[derive(Debug, Clone)]
pub struct Selection {
    /// The kind of figure.
    pub what: PlotWhat,
    /// Only these nodes (raw, calib); empty: every node of the gesture.
    pub nodes: Vec<u8>,
    /// Only these joints (angles, forces, torques); empty: every joint.
    pub joints: Vec<String>,
}

const X_LABEL: &str = "time from the gesture window's start, s";

/// The fused joints in chain order, distal to proximal as the thesis plots.
const JOINT_ORDER: [&str; 5] = ["wrist", "elbow", "shoulder", "trunk", "waist_ground"];

/// The three angles of each joint's ISB sequence, in order.
fn angle_names(joint: &str) -> Option<(&'static str, [&'static str; 3])> {
    Some(match joint {
        "trunk" => ("Z-X-Y", ["flexion", "lateral bend", "axial rotation"]),
        "shoulder" => (
            "Y-X-Y",
            ["plane of elevation", "elevation", "axial rotation"],
        ),
        "elbow" => ("Z-X-Y", ["flexion", "carrying angle", "pronation"]),
        "wrist" => ("Z-X-Y", ["flexion", "deviation", "axial rotation"]),
        _ => return None,
    })
}

/// The axis names of the world frame, with their directions.
const WORLD_AXES: [&str; 3] = ["x (to the athlete's left)", "y (up)", "z (forward)"];

/// Builds the figure of `gesture`.
pub fn figure(store: &Store, gesture: &Gesture, sel: &Selection) -> anyhow::Result<Figure> {
    match sel.what {
        PlotWhat::Raw | PlotWhat::Calib => nodes_figure(store, gesture, sel),
        PlotWhat::Angles | PlotWhat::Forces | PlotWhat::Torques => {
            joints_figure(store, gesture, sel)
        }
    }
}

/// The nodes to draw: those asked for (each must have samples), else all.
fn nodes_of(gesture: &Gesture, sel: &Selection) -> anyhow::Result<Vec<u8>> {
    if sel.nodes.is_empty() {
        if gesture.nodes.is_empty() {
            anyhow::bail!("gesture {} has no node samples", gesture.id);
        }
        return Ok(gesture.nodes.clone());
    }
    for n in &sel.nodes {
        if !gesture.nodes.contains(n) {
            anyhow::bail!(
                "gesture {} has no samples of node {n} (its nodes: {:?})",
                gesture.id,
                gesture.nodes
            );
        }
    }
    Ok(sel.nodes.clone())
}

fn xyz_series(names: [&str; 3], t_s: &[f64], values: &[[f64; 3]]) -> Vec<Series> {
    (0..3)
        .map(|axis| Series {
            name: names[axis].to_string(),
            t_s: t_s.to_vec(),
            y: values.iter().map(|v| v[axis]).collect(),
            colour: axis,
            overlay: false,
        })
        .collect()
}

/// Raw counts or calibrated SI of each node: gyroscope and accelerometer
/// side by side, one row per node.
fn nodes_figure(store: &Store, gesture: &Gesture, sel: &Selection) -> anyhow::Result<Figure> {
    let nodes = nodes_of(gesture, sel)?;
    let session = store.session(gesture.session)?;
    let placed = session.info.placement.nodes();
    let segment_of = |n: u8| {
        placed
            .iter()
            .find(|(_, id)| *id == n)
            .map_or_else(|| "unplaced".to_string(), |(s, _)| s.to_string())
    };
    let t0 = gesture.start_base_s;
    let mut panels = Vec::new();
    for node in nodes {
        let where_ = format!("node {node} ({})", segment_of(node));
        let (t_s, gyro, acc, gyro_label, acc_label, gyro_names) = match sel.what {
            PlotWhat::Raw => {
                let rows = store.raw_imu(gesture.id, node, ImuRange::High)?;
                if rows.is_empty() {
                    anyhow::bail!("gesture {}: no raw samples of node {node}", gesture.id);
                }
                let t: Vec<f64> = rows.iter().map(|r| r.base_time_s - t0).collect();
                let g = rows
                    .iter()
                    .map(|r| r.sample.gyro_counts.map(f64::from))
                    .collect::<Vec<_>>();
                let a = rows
                    .iter()
                    .map(|r| r.sample.acc_counts.map(f64::from))
                    .collect::<Vec<_>>();
                (
                    t,
                    g,
                    a,
                    "angular rate, ADC counts",
                    "specific force, ADC counts",
                    ["pitch (x)", "roll (y)", "yaw (z)"],
                )
            }
            _ => {
                let rows = store.calibrated(gesture.id, node, CalibTable::Stream)?;
                if rows.is_empty() {
                    anyhow::bail!(
                        "gesture {}: no calibrated samples of node {node}; run `inkine calibrate`",
                        gesture.id
                    );
                }
                let t: Vec<f64> = rows.iter().map(|r| r.base_time_s - t0).collect();
                let g = rows.iter().map(|r| r.sample.gyro_rad_s).collect::<Vec<_>>();
                let a = rows.iter().map(|r| r.sample.acc_m_s2).collect::<Vec<_>>();
                (
                    t,
                    g,
                    a,
                    "angular rate (node frame), rad/s",
                    "specific force (node frame), m/s²",
                    ["x", "y", "z"],
                )
            }
        };
        let kind = if sel.what == PlotWhat::Raw {
            "high range, raw"
        } else {
            "calibrated"
        };
        panels.push(Panel {
            title: format!("{where_}: gyroscope, {kind}"),
            y_label: gyro_label.to_string(),
            series: xyz_series(gyro_names, &t_s, &gyro),
        });
        panels.push(Panel {
            title: format!("{where_}: accelerometer, {kind}"),
            y_label: acc_label.to_string(),
            series: xyz_series(["x", "y", "z"], &t_s, &acc),
        });
    }
    let title = match sel.what {
        PlotWhat::Raw => format!(
            "Gesture {} (pitch {}): raw node data",
            gesture.id, gesture.number
        ),
        _ => format!(
            "Gesture {} (pitch {}): calibrated node data",
            gesture.id, gesture.number
        ),
    };
    Ok(Figure {
        title,
        x_label: X_LABEL.to_string(),
        panels,
        columns: 2,
    })
}

/// The fused joints to draw, in chain order.
fn joints_of(
    store: &Store,
    gesture: &Gesture,
    sel: &Selection,
) -> anyhow::Result<Vec<JointSeries>> {
    let mut all = store.physics(gesture.id)?;
    if all.is_empty() {
        anyhow::bail!(
            "gesture {} has no fused joint loads; run `inkine fuse`",
            gesture.id
        );
    }
    all.sort_by_key(|j| {
        JOINT_ORDER
            .iter()
            .position(|n| *n == j.joint)
            .unwrap_or(JOINT_ORDER.len())
    });
    if sel.what == PlotWhat::Angles {
        all.retain(|j| angle_names(&j.joint).is_some());
    }
    if sel.joints.is_empty() {
        return Ok(all);
    }
    let names: Vec<String> = all.iter().map(|j| j.joint.clone()).collect();
    sel.joints
        .iter()
        .map(|want| {
            all.iter()
                .find(|j| &j.joint == want)
                .cloned()
                .ok_or_else(|| {
                    anyhow!(
                        "--joint {want}: gesture {} has {}",
                        gesture.id,
                        names.join(", ")
                    )
                })
        })
        .collect()
}

/// Joint angles (one panel per joint, its three ISB angles), or forces or
/// torques (one panel per world axis, a line per joint), as in the
/// thesis' figures 5.7, 5.9 and 5.11.
fn joints_figure(store: &Store, gesture: &Gesture, sel: &Selection) -> anyhow::Result<Figure> {
    let joints = joints_of(store, gesture, sel)?;
    let t0 = gesture.start_base_s;
    let times =
        |j: &JointSeries| -> Vec<f64> { j.samples.iter().map(|s| s.base_time_s - t0).collect() };
    let head = format!("Gesture {} (pitch {})", gesture.id, gesture.number);
    if sel.what == PlotWhat::Angles {
        let panels = joints
            .iter()
            .map(|j| {
                let (sequence, names) = angle_names(&j.joint).context("joint without angles")?;
                let deg: Vec<[f64; 3]> = j
                    .samples
                    .iter()
                    .map(|s| s.angle_rad.map(f64::to_degrees))
                    .collect();
                Ok(Panel {
                    title: format!("{}: ISB {sequence} angles", j.joint),
                    y_label: "angle, °".to_string(),
                    series: xyz_series(names, &times(j), &deg),
                })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        return Ok(Figure {
            title: format!("{head}: joint angles"),
            x_label: X_LABEL.to_string(),
            columns: if panels.len() > 1 { 2 } else { 1 },
            panels,
        });
    }
    let (what, unit) = if sel.what == PlotWhat::Forces {
        ("force", "N")
    } else {
        ("torque", "N·m")
    };
    let panels = (0..3)
        .map(|axis| Panel {
            title: format!(
                "joint {what} on the distal segment, world {}",
                WORLD_AXES[axis]
            ),
            y_label: format!("{what}, {unit}"),
            series: joints
                .iter()
                .enumerate()
                .map(|(k, j)| Series {
                    name: j.joint.clone(),
                    t_s: times(j),
                    y: j.samples
                        .iter()
                        .map(|s| {
                            if sel.what == PlotWhat::Forces {
                                s.force_n[axis]
                            } else {
                                s.torque_n_m[axis]
                            }
                        })
                        .collect(),
                    colour: k,
                    overlay: false,
                })
                .collect(),
        })
        .collect();
    Ok(Figure {
        title: format!("{head}: joint {what}s"),
        x_label: X_LABEL.to_string(),
        panels,
        columns: 1,
    })
}
