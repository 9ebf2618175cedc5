//! `inkine export --format mcap`: one gesture as an MCAP file for Foxglove.
//!
//! Every message is JSON (`json` message encoding) with a JSON schema
//! (`jsonschema` schema encoding); log and publish times are base-station
//! time in ns. Topics:
//! - `/imu/<segment>/raw`, `/imu/<segment>/raw_low` (`inkine.RawImu`): each
//!   node's high- and low-range samples in ADC counts;
//! - `/imu/<segment>/calibrated` (`inkine.CalibratedImu`): the node's
//!   calibrated 1 kHz stream, node frame, SI;
//! - `/segments/<segment>/orientation` (`inkine.SegmentOrientation`): the
//!   fused segment orientations;
//! - `/joints/<joint>/angles` (`inkine.JointAngles`, degrees) and
//!   `/joints/<joint>/loads` (`inkine.JointLoads`, world N and N·m);
//! - `/tf` (`foxglove.FrameTransforms`): at every fused sample, `world` in
//!   `ground` and every segment's frame in `world`;
//! - `/skeleton` (`foxglove.SceneUpdate`): one entity per segment, drawn in
//!   its own frame (a cylinder from its proximal to its distal joint centre
//!   and a sphere at the proximal joint), frame-locked so that the `/tf`
//!   transforms move it; repeated every 100 ms so a seek finds it.
//!
//! Foxglove's 3D panel looks down a z-up world; ours is y up (x to the
//! athlete's left, z forward), so `/tf` hangs `world` under a z-up `ground`
//! frame (ground x forward, y left, z up: the rotation of 120° about
//! (1, 1, 1)/√3, which takes our x, y, z to ground y, z, x).

use super::schemas;
use anyhow::{Context, bail};
use inkine_store::{CalibTable, Gesture, ImuRange, JointSeries, SegmentPoseSeries, Session, Store};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::Path;

/// The z-up frame Foxglove displays by default.
pub const GROUND_FRAME: &str = "ground";
/// The project's world frame (y up), child of [`GROUND_FRAME`].
pub const WORLD_FRAME: &str = "world";
/// Samples between repeats of the scene (100 ms at 1 kHz).
const SCENE_EVERY: usize = 100;

/// What was written.
#[derive(Debug)]
pub struct McapSummary {
    /// Messages written.
    pub messages: u64,
    /// Channels (topics).
    pub channels: usize,
    /// First and last log time, ns.
    pub span_ns: (u64, u64),
    /// Whether the gesture was fused (so the scene and the joints are there).
    pub fused: bool,
}

/// A base-station time as an MCAP log time.
fn log_time_ns(t_s: f64) -> anyhow::Result<u64> {
    if !t_s.is_finite() || !(0.0..=1.8e10).contains(&t_s) {
        bail!("base-station time {t_s} s cannot be an MCAP log time");
    }
    Ok((t_s * 1e9).round() as u64)
}

/// A Foxglove `time` from ns.
fn stamp(ns: u64) -> Value {
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

fn xyz(v: [f64; 3]) -> Value {
    json!({ "x": v[0], "y": v[1], "z": v[2] })
}

fn quat_xyzw(q: &UnitQuaternion<f64>) -> Value {
    json!({ "x": q.i, "y": q.j, "z": q.k, "w": q.w })
}

fn unit(wxyz: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]))
}

/// `world` (y up) in `ground` (z up).
fn world_in_ground() -> UnitQuaternion<f64> {
    unit([0.5, 0.5, 0.5, 0.5])
}

/// Messages gathered before writing, so the file is in log-time order.
#[derive(Default)]
struct Collected {
    /// (schema name, topic) per channel, in first-use order.
    channels: Vec<(&'static str, String)>,
    by_topic: BTreeMap<String, usize>,
    /// (log time ns, channel index, JSON).
    messages: Vec<(u64, usize, Vec<u8>)>,
}

impl Collected {
    fn push(
        &mut self,
        schema: &'static str,
        topic: &str,
        ns: u64,
        msg: &Value,
    ) -> anyhow::Result<()> {
        let channel = match self.by_topic.get(topic) {
            Some(&i) => i,
            None => {
                self.channels.push((schema, topic.to_string()));
                self.by_topic
                    .insert(topic.to_string(), self.channels.len() - 1);
                self.channels.len() - 1
            }
        };
        self.messages.push((ns, channel, serde_json::to_vec(msg)?));
        Ok(())
    }
}

/// The topic name of a node: its segment as the session places it.
fn node_label(session: &Session, node: u8) -> String {
    session
        .info
        .placement
        .nodes()
        .into_iter()
        .find(|&(_, n)| n == node)
        .map_or_else(|| format!("node{node}"), |(s, _)| s.as_str().to_string())
}

fn imu_topics(
    store: &Store,
    gesture: &Gesture,
    session: &Session,
    c: &mut Collected,
) -> anyhow::Result<()> {
    for &node in &gesture.nodes {
        let label = node_label(session, node);
        for (range, name, suffix) in [
            (ImuRange::High, "high", "raw"),
            (ImuRange::Low, "low", "raw_low"),
        ] {
            let topic = format!("/imu/{label}/{suffix}");
            for s in store.raw_imu(gesture.id, node, range)? {
                let ns = log_time_ns(s.base_time_s)?;
                let (g, a) = (s.sample.gyro_counts, s.sample.acc_counts);
                c.push(
                    schemas::RAW_IMU.0,
                    &topic,
                    ns,
                    &json!({
                        "timestamp": stamp(ns),
                        "node": node,
                        "segment": label,
                        "range": name,
                        "sample_index": s.sample_index,
                        "node_time_ms": s.sample.node_time_ms,
                        "gyro_counts": { "pitch": g[0], "roll": g[1], "yaw": g[2] },
                        "acc_counts": { "x": a[0], "y": a[1], "z": a[2] },
                    }),
                )?;
            }
        }
        let topic = format!("/imu/{label}/calibrated");
        for s in store.calibrated(gesture.id, node, CalibTable::Stream)? {
            let ns = log_time_ns(s.base_time_s)?;
            c.push(
                schemas::CALIBRATED_IMU.0,
                &topic,
                ns,
                &json!({
                    "timestamp": stamp(ns),
                    "node": node,
                    "segment": label,
                    "sample_index": s.sample_index,
                    "acc_m_s2": xyz(s.sample.acc_m_s2),
                    "gyro_rad_s": xyz(s.sample.gyro_rad_s),
                    "flags": s.sample.flags,
                }),
            )?;
        }
    }
    Ok(())
}

/// The ISB sequence a stored joint's three angles follow.
pub fn angle_sequence(joint: &str) -> Option<&'static str> {
    match joint {
        "shoulder" => Some("Y-X'-Y''"),
        "trunk" | "elbow" | "wrist" => Some("Z-X'-Y''"),
        _ => None,
    }
}

fn joint_topics(joints: &[JointSeries], c: &mut Collected) -> anyhow::Result<()> {
    for j in joints {
        let loads = format!("/joints/{}/loads", j.joint);
        let angles = format!("/joints/{}/angles", j.joint);
        let sequence = angle_sequence(&j.joint);
        for s in &j.samples {
            let ns = log_time_ns(s.base_time_s)?;
            let norm = |v: [f64; 3]| Vector3::from(v).norm();
            c.push(
                schemas::JOINT_LOADS.0,
                &loads,
                ns,
                &json!({
                    "timestamp": stamp(ns),
                    "joint": j.joint,
                    "force_n": xyz(s.force_n),
                    "torque_n_m": xyz(s.torque_n_m),
                    "force_magnitude_n": norm(s.force_n),
                    "torque_magnitude_n_m": norm(s.torque_n_m),
                }),
            )?;
            if let Some(sequence) = sequence {
                let a = s.angle_rad.map(f64::to_degrees);
                c.push(
                    schemas::JOINT_ANGLES.0,
                    &angles,
                    ns,
                    &json!({
                        "timestamp": stamp(ns),
                        "joint": j.joint,
                        "sequence": sequence,
                        "first_deg": a[0],
                        "second_deg": a[1],
                        "third_deg": a[2],
                    }),
                )?;
            }
        }
    }
    Ok(())
}

/// Drawing sizes: (diameter m, colour r g b).
fn look(segment: &str) -> (f64, [f64; 3]) {
    match segment {
        "waist" => (0.24, [0.35, 0.45, 0.75]),
        "chest" => (0.28, [0.30, 0.55, 0.85]),
        "upper_arm" => (0.09, [0.90, 0.55, 0.20]),
        "forearm" => (0.07, [0.95, 0.70, 0.25]),
        "hand" => (0.06, [0.85, 0.30, 0.30]),
        _ => (0.05, [0.6, 0.6, 0.6]),
    }
}

fn colour(rgb: [f64; 3], a: f64) -> Value {
    json!({ "r": rgb[0], "g": rgb[1], "b": rgb[2], "a": a })
}

/// One segment's entity, in its own frame: the segment vector is constant
/// there (a rigid segment), so the first sample gives it.
fn entity(s: &SegmentPoseSeries, ns: u64) -> Option<Value> {
    let p = s.samples.first()?;
    let q = unit(p.orientation_wxyz);
    let world = Vector3::from(p.distal_world_m) - Vector3::from(p.proximal_world_m);
    let d = q.inverse() * world;
    let len = d.norm();
    let axis = UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
        // d along −z (or zero): turn z around x
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    let (dia, rgb) = look(&s.segment);
    let identity = UnitQuaternion::identity();
    Some(json!({
        "timestamp": stamp(ns),
        "frame_id": s.segment,
        "id": s.segment,
        "lifetime": { "sec": 0, "nsec": 0 },
        "frame_locked": true,
        "metadata": [
            { "key": "segment", "value": s.segment },
            { "key": "length_m", "value": format!("{len:.4}") },
        ],
        "arrows": [],
        "cubes": [],
        "spheres": [{
            "pose": { "position": xyz([0.0; 3]), "orientation": quat_xyzw(&identity) },
            "size": xyz([dia * 1.1; 3]),
            "color": colour(rgb, 1.0),
        }],
        "cylinders": [{
            "pose": { "position": xyz((d / 2.0).into()), "orientation": quat_xyzw(&axis) },
            "size": xyz([dia, dia, len]),
            "bottom_scale": 1.0,
            "top_scale": 0.8,
            "color": colour(rgb, 0.85),
        }],
        "lines": [],
        "triangles": [],
        "texts": [],
        "models": [],
    }))
}

fn scene_topics(poses: &[SegmentPoseSeries], c: &mut Collected) -> anyhow::Result<()> {
    let n = poses.iter().map(|s| s.samples.len()).min().unwrap_or(0);
    let ground = world_in_ground();
    for k in 0..n {
        let ns = log_time_ns(poses[0].samples[k].base_time_s)?;
        let mut transforms = vec![json!({
            "timestamp": stamp(ns),
            "parent_frame_id": GROUND_FRAME,
            "child_frame_id": WORLD_FRAME,
            "translation": xyz([0.0; 3]),
            "rotation": quat_xyzw(&ground),
        })];
        for s in poses {
            let p = &s.samples[k];
            let q = unit(p.orientation_wxyz);
            transforms.push(json!({
                "timestamp": stamp(ns),
                "parent_frame_id": WORLD_FRAME,
                "child_frame_id": s.segment,
                "translation": xyz(p.proximal_world_m),
                "rotation": quat_xyzw(&q),
            }));
            let forward = q * Vector3::z();
            c.push(
                schemas::SEGMENT_ORIENTATION.0,
                &format!("/segments/{}/orientation", s.segment),
                ns,
                &json!({
                    "timestamp": stamp(ns),
                    "segment": s.segment,
                    "orientation": { "w": q.w, "x": q.i, "y": q.j, "z": q.k },
                    "heading_deg": (-forward.x).atan2(forward.z).to_degrees(),
                }),
            )?;
        }
        c.push(
            schemas::FRAME_TRANSFORMS.0,
            "/tf",
            ns,
            &json!({ "transforms": transforms }),
        )?;
        if k % SCENE_EVERY == 0 {
            let entities: Vec<Value> = poses.iter().filter_map(|s| entity(s, ns)).collect();
            c.push(
                schemas::SCENE_UPDATE.0,
                "/skeleton",
                ns,
                &json!({ "deletions": [], "entities": entities }),
            )?;
        }
    }
    Ok(())
}

/// Writes `gesture` (of `session`) to `path`.
pub fn write(
    store: &Store,
    gesture: &Gesture,
    session: &Session,
    path: &Path,
) -> anyhow::Result<McapSummary> {
    let mut c = Collected::default();
    imu_topics(store, gesture, session, &mut c)?;
    let joints = store.physics(gesture.id)?;
    let poses = store.poses(gesture.id)?;
    joint_topics(&joints, &mut c)?;
    scene_topics(&poses, &mut c)?;
    if c.messages.is_empty() {
        bail!("gesture {} has no samples to export", gesture.id);
    }
    // log-time order (stable: a channel's messages keep their order)
    c.messages.sort_by_key(|m| m.0);

    crate::output::write_atomically(path, |file| {
        let mut w = mcap::Writer::with_options(
            file,
            mcap::WriteOptions::new().library(concat!("inkine ", env!("CARGO_PKG_VERSION"))),
        )
        .with_context(|| path.display().to_string())?;
        let mut schema_ids = BTreeMap::new();
        let mut channel_ids = Vec::with_capacity(c.channels.len());
        let no_metadata = BTreeMap::new();
        for (schema, topic) in &c.channels {
            let id = match schema_ids.get(schema) {
                Some(&id) => id,
                None => {
                    let text = schemas::text(schema).with_context(|| format!("schema {schema}"))?;
                    let id = w.add_schema(schema, "jsonschema", text.as_bytes())?;
                    schema_ids.insert(*schema, id);
                    id
                }
            };
            channel_ids.push(w.add_channel(id, topic, "json", &no_metadata)?);
        }
        let mut sequence = vec![0u32; channel_ids.len()];
        for (ns, channel, data) in &c.messages {
            sequence[*channel] += 1;
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: channel_ids[*channel],
                    sequence: sequence[*channel],
                    log_time: *ns,
                    publish_time: *ns,
                },
                data,
            )?;
        }
        let metadata = BTreeMap::from([
            ("gesture_id".to_string(), gesture.id.to_string()),
            ("session_id".to_string(), gesture.session.to_string()),
            ("gesture_number".to_string(), gesture.number.to_string()),
            ("gesture_type".to_string(), gesture.gesture_type.to_string()),
            (
                "world_frame".to_string(),
                "y up, x athlete's left, z forward".to_string(),
            ),
        ]);
        w.write_metadata(&mcap::records::Metadata {
            name: "inkine".to_string(),
            metadata,
        })?;
        // the summary and footer; `write_atomically` flushes and syncs the file
        w.finish().with_context(|| path.display().to_string())?;
        Ok(())
    })?;
    Ok(McapSummary {
        messages: c.messages.len() as u64,
        channels: c.channels.len(),
        span_ns: (
            c.messages.first().map_or(0, |m| m.0),
            c.messages.last().map_or(0, |m| m.0),
        ),
        fused: !poses.is_empty(),
    })
}
