//! The exports through the real binary on the demo's simulated pitch: the
//! MCAP file reads back with the `mcap` crate, every message validates
//! against its channel's JSON schema (Foxglove's own for the 3D scene), the
//! scene and transforms cover every fused sample and join up into a chain;
//! the OpenSim `.sto` and `.mot` parse with consistent headers and agree
//! with the database; bad requests fail with one line and a non-zero exit.

mod common;

use common::*;
use inkine_store::{GestureId, SegmentPoseSeries, Store};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The demo, run once for every test here: (its folder, the first pitch).
struct Demo {
    _dir: tempfile::TempDir,
    out: PathBuf,
    gesture: GestureId,
    number: u32,
}

fn demo() -> &'static Demo {
    static DEMO: OnceLock<Demo> = OnceLock::new();
    DEMO.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let out = inkine()
            .current_dir(dir.path())
            .args(["demo", "--out", "demo", "--pitches", "1"])
            .output()
            .expect("runs");
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(
            out.status.success(),
            "demo failed: {}\n{stdout}",
            String::from_utf8_lossy(&out.stderr)
        );
        let folder = dir.path().join("demo");
        let store = Store::open(folder.join("inkine.db")).unwrap();
        let session = store.sessions(None).unwrap()[0].id;
        let g = store.gestures(session).unwrap()[0].clone();
        // demo names what it wrote
        for ext in ["mcap", "sto", "mot"] {
            let name = format!("pitch-{}.{ext}", g.number);
            assert!(
                stdout.contains(&name),
                "demo did not print {name}:\n{stdout}"
            );
        }
        Demo {
            _dir: dir,
            out: folder,
            gesture: g.id,
            number: g.number,
        }
    })
}

fn db(d: &Demo) -> PathBuf {
    d.out.join("inkine.db")
}

fn ns(t_s: f64) -> u64 {
    (t_s * 1e9).round() as u64
}

fn quat(v: &Value) -> UnitQuaternion<f64> {
    let f = |k: &str| v[k].as_f64().unwrap();
    let q = Quaternion::new(f("w"), f("x"), f("y"), f("z"));
    assert!((q.norm() - 1.0).abs() < 1e-9, "not unit: {v}");
    UnitQuaternion::from_quaternion(q)
}

fn vec3(v: &Value) -> Vector3<f64> {
    let f = |k: &str| v[k].as_f64().unwrap();
    Vector3::new(f("x"), f("y"), f("z"))
}

/// Every message of an MCAP file: (topic, schema name, log time, JSON),
/// each validated against its channel's schema.
fn read_validated(path: &Path) -> (mcap::Summary, Vec<(String, String, u64, Value)>) {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let mut validators: BTreeMap<String, jsonschema::Validator> = BTreeMap::new();
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let ch = &m.channel;
        assert_eq!(ch.message_encoding, "json", "{}", ch.topic);
        let schema = ch
            .schema
            .as_ref()
            .unwrap_or_else(|| panic!("{} has no schema", ch.topic));
        assert_eq!(schema.encoding, "jsonschema", "{}", ch.topic);
        let validator = validators.entry(schema.name.clone()).or_insert_with(|| {
            let s: Value = serde_json::from_slice(&schema.data).unwrap();
            jsonschema::validator_for(&s)
                .unwrap_or_else(|e| panic!("schema {} does not compile: {e}", schema.name))
        });
        let v: Value = serde_json::from_slice(&m.data)
            .unwrap_or_else(|e| panic!("{} at {}: not JSON: {e}", ch.topic, m.log_time));
        if let Some(e) = validator.iter_errors(&v).next() {
            panic!(
                "{} at {}: {e} (at {})",
                ch.topic,
                m.log_time,
                e.instance_path()
            );
        }
        assert_eq!(m.log_time, m.publish_time);
        out.push((ch.topic.clone(), schema.name.clone(), m.log_time, v));
    }
    (summary, out)
}

#[test]
fn mcap_reads_back_validates_and_draws_the_fused_skeleton() {
    let d = demo();
    let path = d.out.join(format!("pitch-{}.mcap", d.number));
    let (summary, messages) = read_validated(&path);
    let store = Store::open(db(d)).unwrap();
    let gesture = store.gesture(d.gesture).unwrap();
    let poses: Vec<SegmentPoseSeries> = store.poses(d.gesture).unwrap();
    let segments: Vec<&str> = poses.iter().map(|s| s.segment.as_str()).collect();
    assert_eq!(segments, ["waist", "chest", "upper_arm", "forearm", "hand"]);

    // every topic there, with its schema; the scene's are Foxglove's own
    let mut topics: BTreeMap<&str, (&str, usize)> = BTreeMap::new();
    for (t, s, _, _) in &messages {
        topics.entry(t).or_insert((s.as_str(), 0)).1 += 1;
    }
    let mut expected = vec![
        ("/tf".to_string(), "foxglove.FrameTransforms"),
        ("/skeleton".to_string(), "foxglove.SceneUpdate"),
    ];
    for node in ["hand", "forearm", "upper_arm", "chest", "hip"] {
        for kind in ["raw", "raw_low"] {
            expected.push((format!("/imu/{node}/{kind}"), "inkine.RawImu"));
        }
        expected.push((format!("/imu/{node}/calibrated"), "inkine.CalibratedImu"));
    }
    for s in &segments {
        expected.push((
            format!("/segments/{s}/orientation"),
            "inkine.SegmentOrientation",
        ));
    }
    for j in ["waist_ground", "trunk", "shoulder", "elbow", "wrist"] {
        expected.push((format!("/joints/{j}/loads"), "inkine.JointLoads"));
    }
    for j in ["trunk", "shoulder", "elbow", "wrist"] {
        expected.push((format!("/joints/{j}/angles"), "inkine.JointAngles"));
    }
    for (t, s) in &expected {
        let got = topics
            .get(t.as_str())
            .unwrap_or_else(|| panic!("no {t}: {topics:?}"));
        assert_eq!(got.0, *s, "{t}");
    }
    assert_eq!(topics.len(), expected.len(), "{topics:?}");
    for (name, file) in [
        (
            "foxglove.FrameTransforms",
            include_str!("../schemas/foxglove/FrameTransforms.json"),
        ),
        (
            "foxglove.SceneUpdate",
            include_str!("../schemas/foxglove/SceneUpdate.json"),
        ),
    ] {
        let s = summary.schemas.values().find(|s| s.name == name).unwrap();
        assert_eq!(&s.data[..], file.as_bytes(), "{name} is not the kept file");
    }

    // the time range is the gesture's, in base-station ns
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(stats.message_count, messages.len() as u64);
    assert!(stats.message_start_time + 1_000_000 >= ns(gesture.start_base_s));
    assert!(stats.message_end_time <= ns(gesture.end_base_s) + 1_000_000);
    let raw = store
        .raw_imu(d.gesture, 1, inkine_store::ImuRange::High)
        .unwrap();
    let hand: Vec<u64> = messages
        .iter()
        .filter(|m| m.0 == "/imu/hand/raw")
        .map(|m| m.2)
        .collect();
    assert_eq!(hand.len(), raw.len());
    assert_eq!(hand[0], ns(raw[0].base_time_s));
    assert_eq!(*hand.last().unwrap(), ns(raw.last().unwrap().base_time_s));
    // in log-time order
    assert!(messages.windows(2).all(|w| w[0].2 <= w[1].2));

    // the scene: one entity per segment, in its own frame, whenever drawn
    let mut local_distal: BTreeMap<String, Vector3<f64>> = BTreeMap::new();
    let scenes: Vec<&Value> = messages
        .iter()
        .filter(|m| m.0 == "/skeleton")
        .map(|m| &m.3)
        .collect();
    assert!(!scenes.is_empty());
    for scene in &scenes {
        let entities = scene["entities"].as_array().unwrap();
        let ids: BTreeSet<&str> = entities.iter().map(|e| e["id"].as_str().unwrap()).collect();
        assert_eq!(
            ids,
            segments.iter().copied().collect::<BTreeSet<_>>(),
            "{scene}"
        );
        assert_eq!(entities.len(), segments.len());
        for e in entities {
            assert_eq!(e["frame_id"], e["id"]);
            assert_eq!(e["frame_locked"], true);
            let c = &e["cylinders"][0];
            // the cylinder runs from the frame origin (the proximal joint)
            // to the distal joint: centre at half of it, z along it
            let centre = vec3(&c["pose"]["position"]);
            let axis = quat(&c["pose"]["orientation"]) * Vector3::z();
            let len = c["size"]["z"].as_f64().unwrap();
            assert!((centre.norm() * 2.0 - len).abs() < 1e-9);
            assert!((axis.dot(&centre.normalize()) - 1.0).abs() < 1e-9);
            local_distal.insert(e["id"].as_str().unwrap().to_string(), centre * 2.0);
        }
    }

    // transforms at every fused sample time, and the segments join up
    let tfs: Vec<(u64, &Value)> = messages
        .iter()
        .filter(|m| m.0 == "/tf")
        .map(|m| (m.2, &m.3))
        .collect();
    let fused: Vec<u64> = poses[0].samples.iter().map(|p| ns(p.base_time_s)).collect();
    assert!(fused.len() > 1000, "{} fused samples", fused.len());
    assert_eq!(tfs.iter().map(|t| t.0).collect::<Vec<_>>(), fused);
    let mut worst_gap_m: f64 = 0.0;
    for (_, tf) in &tfs {
        let list = tf["transforms"].as_array().unwrap();
        assert_eq!(list.len(), segments.len() + 1);
        assert_eq!(list[0]["parent_frame_id"], "ground");
        assert_eq!(list[0]["child_frame_id"], "world");
        // world's y (up) is ground's z (up)
        let up = quat(&list[0]["rotation"]) * Vector3::y();
        assert!((up - Vector3::z()).norm() < 1e-12);
        let mut pose = BTreeMap::new();
        for t in &list[1..] {
            assert_eq!(t["parent_frame_id"], "world");
            let child = t["child_frame_id"].as_str().unwrap();
            pose.insert(child, (vec3(&t["translation"]), quat(&t["rotation"])));
        }
        for w in segments.windows(2) {
            let (p, q) = pose[w[0]];
            let distal = p + q * local_distal[w[0]];
            worst_gap_m = worst_gap_m.max((distal - pose[w[1]].0).norm());
        }
    }
    assert!(worst_gap_m < 1e-3, "segments apart by {worst_gap_m} m");

    // the numeric series are the database's
    let physics = store.physics(d.gesture).unwrap();
    let elbow = physics.iter().find(|j| j.joint == "elbow").unwrap();
    let angles: Vec<&Value> = messages
        .iter()
        .filter(|m| m.0 == "/joints/elbow/angles")
        .map(|m| &m.3)
        .collect();
    assert_eq!(angles.len(), elbow.samples.len());
    for (a, s) in angles.iter().zip(&elbow.samples) {
        let first = a["first_deg"].as_f64().unwrap();
        assert!((first - s.angle_rad[0].to_degrees()).abs() < 1e-9);
    }
}

/// A tab-separated OpenSim file: (header lines before `endheader`, column
/// names, rows).
fn read_table(text: &str) -> (Vec<&str>, Vec<&str>, Vec<Vec<&str>>) {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.by_ref().take_while(|l| *l != "endheader").collect();
    let columns: Vec<&str> = lines.next().unwrap().split('\t').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split('\t').collect()).collect();
    (header, columns, rows)
}

fn key<'a>(header: &[&'a str], k: &str) -> &'a str {
    header
        .iter()
        .find_map(|l| l.strip_prefix(k).and_then(|r| r.strip_prefix('=')))
        .unwrap_or_else(|| panic!("no {k} in {header:?}"))
}

#[test]
fn opensim_files_parse_and_agree_with_the_database() {
    let d = demo();
    let store = Store::open(db(d)).unwrap();
    let poses = store.poses(d.gesture).unwrap();
    let n = poses[0].samples.len();

    let sto = std::fs::read_to_string(d.out.join(format!("pitch-{}.sto", d.number))).unwrap();
    let (header, columns, rows) = read_table(&sto);
    assert_eq!(key(&header, "DataType"), "Quaternion");
    assert_eq!(key(&header, "version"), "3");
    assert!(!key(&header, "OpenSimVersion").is_empty());
    let rate: f64 = key(&header, "DataRate").parse().unwrap();
    assert!((rate - 1000.0).abs() < 1.0, "DataRate {rate}");
    assert_eq!(
        columns,
        [
            "time",
            "pelvis_imu",
            "torso_imu",
            "humerus_r_imu",
            "radius_r_imu",
            "hand_r_imu"
        ]
    );
    assert_eq!(rows.len(), n);
    let mut last_t = f64::NEG_INFINITY;
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), columns.len(), "row {k}");
        let t: f64 = r[0].parse().unwrap();
        assert!(t > last_t);
        assert!((t - poses[0].samples[k].base_time_s).abs() < 1e-6);
        last_t = t;
        for cell in &r[1..] {
            let q: Vec<f64> = cell.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(q.len(), 4, "{cell}");
            let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() < 1e-6, "row {k}: |q| = {norm}");
        }
    }
    // OpenSim's y is up too: at the set position, before the throw, the
    // torso stands up, and its forward (OpenSim body x) is horizontal-ish
    let q: Vec<f64> = rows[0][2].split(',').map(|x| x.parse().unwrap()).collect();
    let torso = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
    assert!(
        (torso * Vector3::y()).y > 0.8,
        "torso up {:?}",
        torso * Vector3::y()
    );
    assert!((torso * Vector3::x()).y.abs() < 0.6);

    let mot = std::fs::read_to_string(d.out.join(format!("pitch-{}.mot", d.number))).unwrap();
    let (header, columns, rows) = read_table(&mot);
    assert_eq!(header[1], "version=1");
    assert_eq!(key(&header, "inDegrees"), "yes");
    let n_rows: usize = key(&header, "nRows").parse().unwrap();
    let n_cols: usize = key(&header, "nColumns").parse().unwrap();
    assert_eq!(rows.len(), n_rows);
    assert_eq!(columns.len(), n_cols);
    assert!(rows.iter().all(|r| r.len() == n_cols));
    assert_eq!(columns[0], "time");
    for c in [
        "lumbar_extension",
        "arm_flex_r",
        "arm_add_r",
        "arm_rot_r",
        "elbow_flex_r",
        "pro_sup_r",
        "wrist_flex_r",
    ] {
        assert!(columns.contains(&c), "no {c} in {columns:?}");
    }
    let col = |name: &str| -> Vec<f64> {
        let i = columns.iter().position(|c| *c == name).unwrap();
        rows.iter().map(|r| r[i].parse().unwrap()).collect()
    };
    // physical ranges, degrees
    for (name, lo, hi) in [
        ("elbow_flex_r", -15.0, 165.0),
        ("lumbar_extension", -90.0, 90.0),
        ("lumbar_bending", -90.0, 90.0),
        ("lumbar_rotation", -120.0, 120.0),
        ("wrist_flex_r", -100.0, 100.0),
        ("arm_flex_r", -180.0, 180.0),
        ("arm_add_r", -180.0, 180.0),
        ("arm_rot_r", -180.0, 180.0),
        ("shoulder_elv", 0.0, 180.0),
    ] {
        let c = col(name);
        let (min, max) = c
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        assert!(min >= lo && max <= hi, "{name} in [{min:.1}, {max:.1}]°");
    }
    // the elbow column is the stored angle, in degrees
    let physics = store.physics(d.gesture).unwrap();
    let elbow = physics.iter().find(|j| j.joint == "elbow").unwrap();
    let flex = col("elbow_flex_r");
    assert_eq!(flex.len(), elbow.samples.len());
    for (f, s) in flex.iter().zip(&elbow.samples) {
        assert!((f - s.angle_rad[0].to_degrees()).abs() < 1e-5);
    }
}

#[test]
fn export_writes_by_extension_and_refuses_bad_requests_in_one_line() {
    let d = demo();
    let dir = tempfile::tempdir().unwrap();
    let db = db(d);
    let g = d.gesture.0.to_string();
    // the format from the extension
    let file = dir.path().join("again.mcap");
    let out = run(
        &db,
        &["export", "--gesture", &g, "-o", file.to_str().unwrap()],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (_, again) = read_validated(&file);
    let (_, demo_messages) = read_validated(&d.out.join(format!("pitch-{}.mcap", d.number)));
    assert_eq!(again.len(), demo_messages.len());
    // .mot to standard output
    let out = run(&db, &["export", "--gesture", &g, "--format", "mot"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("inDegrees=yes"));

    let bad = |args: &[&str], expect: &str| {
        let out = run(&db, &[&["export"][..], args].concat());
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
    };
    bad(
        &["--gesture", "9999", "--format", "mcap", "-o", "x.mcap"],
        "gesture",
    );
    bad(&["--gesture", "9999", "--format", "sto"], "gesture");
    let unwritable = dir.path().join("no/such/folder/x.mcap");
    bad(
        &[
            "--gesture",
            &g,
            "--format",
            "mcap",
            "-o",
            unwritable.to_str().unwrap(),
        ],
        "no/such/folder",
    );
    let unwritable = dir.path().join("no/such/folder/x.sto");
    bad(
        &["--gesture", &g, "-o", unwritable.to_str().unwrap()],
        "no/such/folder",
    );
    bad(&["--gesture", &g, "--format", "mcap"], "--out");
    bad(&["--format", "mot"], "--gesture");
    bad(&["--gesture", &g, "--format", "gif"], "gif");
}
