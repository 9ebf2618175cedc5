//! `inkine sim`: a virtual session from the simulator, written as the
//! files a real session leaves: one SD image per node; per node the SD
//! images of its bench calibration (static poses, turntable, drill) with
//! the operator's step sheets, and of the standing alignment pose; plus the
//! ground truth the evaluation compares against.

use crate::args::SimArgs;
use crate::output::json;
use anyhow::Context;
use inkine_calib::rig::{RigAxis, RigReference, RigSheet, RigSheetStep};
use inkine_sim::body::Anthropometrics;
use inkine_sim::calibration::{self, CalibrationRecording, StepReference};
use inkine_sim::gesture::GestureKind;
use inkine_sim::scenario::Scenario;
use inkine_sim::sensor::{NodeId, NodeSensor};
use inkine_sim::skeleton::Handedness;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One written card.
#[derive(Debug, Serialize)]
pub struct SimCard {
    /// Node id.
    pub node: u8,
    /// The segment it sits on.
    pub segment: String,
    /// The image file.
    pub file: PathBuf,
    /// Image size.
    pub bytes: u64,
    /// Records the node generated.
    pub records_generated: u64,
    /// Records lost to SD stalls (announced in the log).
    pub records_lost_stall: u64,
}

/// What `sim` wrote.
#[derive(Debug, Serialize)]
pub struct SimOutput {
    /// The folder.
    pub out: PathBuf,
    /// The scenario (JSON next to the cards).
    pub scenario_file: PathBuf,
    /// Session length, s.
    pub duration_s: f64,
    /// Gestures simulated.
    pub gestures: usize,
    /// The cards.
    pub cards: Vec<SimCard>,
    /// Each node's true calibration (inkine-calib JSON).
    pub calibration_files: Vec<PathBuf>,
    /// Per node, its rig step sheets (static, turntable, drill), each
    /// naming its SD image: what `node calibrate --rig` fits from.
    pub rig_sheets: Vec<(u8, Vec<PathBuf>)>,
    /// Per node, its SD image of the standing alignment pose (for
    /// `session align`).
    pub alignment_images: Vec<(u8, PathBuf)>,
    /// Ground truth per gesture at 1 kHz (CSV).
    pub truth_files: Vec<PathBuf>,
}

/// The scenario the arguments describe.
pub fn scenario(a: &SimArgs) -> anyhow::Result<Scenario> {
    let athlete = Anthropometrics {
        height_m: a.height_m,
        mass_kg: a.mass_kg,
        ..Anthropometrics::default()
    };
    if !(a.height_m.is_finite() && (1.2..2.4).contains(&a.height_m)) {
        anyhow::bail!(
            "--height-m {}: a simulated athlete is 1.2 to 2.4 m tall",
            a.height_m
        );
    }
    if !(a.mass_kg.is_finite() && (40.0..200.0).contains(&a.mass_kg)) {
        anyhow::bail!(
            "--mass-kg {}: a simulated athlete weighs 40 to 200 kg",
            a.mass_kg
        );
    }
    if a.gestures == 0 || a.gestures > 2000 {
        anyhow::bail!("--gestures {}: between 1 and 2000", a.gestures);
    }
    let kind = match a.kind.as_str() {
        "pitch" => GestureKind::Pitch,
        "swing" => GestureKind::Swing,
        "arm-roll" => GestureKind::ArmRoll,
        other => anyhow::bail!("--kind {other}: one of pitch, swing, arm-roll"),
    };
    Ok(Scenario {
        athlete,
        hand: if a.left_handed {
            Handedness::Left
        } else {
            Handedness::Right
        },
        gestures: vec![kind; a.gestures],
        seed: a.seed,
        ..Scenario::default()
    })
}

/// A node's true per-channel slopes and offsets as an inkine-calib model:
/// what a perfect bench calibration of the simulated node would find (the
/// turn-on bias and thermal drift of a session are not in it, as they are
/// not in a real bench calibration either), and the node's true mounting on
/// its segment, as the alignment procedure measures it.
pub fn true_calibration(n: &inkine_sim::sensor::NodeSensor) -> inkine_calib::NodeCalibration {
    use inkine_sim::sensor::Sensor as SimSensor;
    let mut cal = inkine_calib::NodeCalibration::nominal(n.node.id(), 1);
    for (sim, ours) in [
        (SimSensor::HighAcc, inkine_calib::Sensor::HighAcc),
        (SimSensor::LowAcc, inkine_calib::Sensor::LowAcc),
        (SimSensor::HighGyro, inkine_calib::Sensor::HighGyro),
        (SimSensor::LowGyro, inkine_calib::Sensor::LowGyro),
    ] {
        for axis in 0..3 {
            let c = n.calibration.channel(sim, axis);
            let ch = &mut cal.sensor_mut(ours).axes[axis];
            ch.slope_counts_per_si = c.slope_counts_per_si;
            ch.offset_counts = c.offset_counts;
        }
    }
    // what the node-to-segment alignment procedure measures: the node's
    // true rotation on its segment (the simulator's misplacement included)
    cal.mounting.measured_segment_from_node = Some(nalgebra::UnitQuaternion::from_rotation_matrix(
        &nalgebra::Rotation3::from_matrix_unchecked(*n.placement.node_to_segment.matrix()),
    ));
    cal
}

/// The length of each rig step and of the alignment pose, s: short enough
/// for tests, long enough for the fits (calib's sim tests use the same).
pub const RIG_STEP_S: f64 = 3.0;
/// The alignment pose's length, s.
pub const ALIGNMENT_POSE_S: f64 = 4.0;

/// The operator's sheet for a simulated rig recording: each step's window
/// in node time, trimmed of the 50 ms the rig takes to settle at its start
/// and the last 5 ms (a low record's earlier axes), with its reference.
pub fn rig_sheet(rec: &CalibrationRecording, image: &Path) -> RigSheet {
    let steps = rec
        .steps
        .iter()
        .map(|st| {
            let (a, b) = rec.step_window_ms(st);
            let axis = |i: usize| RigAxis {
                axis: i.min(2),
                negated: false,
            };
            let reference = match st.reference {
                StepReference::Pose {
                    axis: i,
                    g_along_axis,
                } => RigReference::Static {
                    axis: axis(i),
                    g: g_along_axis,
                },
                StepReference::Turntable {
                    axis: i,
                    tachometer_rpm,
                    stripes,
                } => RigReference::Turntable {
                    axis: axis(i),
                    tachometer_rpm,
                    stripes,
                },
                StepReference::Drill {
                    axis: i,
                    radial_axis,
                    tachometer_rpm,
                    radius_m,
                } => RigReference::Drill {
                    axis: axis(i),
                    radial_axis: axis(radial_axis),
                    tachometer_rpm,
                    radius_m,
                    stripes: 1,
                },
            };
            RigSheetStep {
                window_ms: [a + 50, b.saturating_sub(5).max(a + 51)],
                reference,
            }
        })
        .collect();
    RigSheet {
        node: rec.node.node.id(),
        hardware_revision: None,
        image: image
            .file_name()
            .map_or_else(|| image.to_path_buf(), PathBuf::from),
        steps,
    }
}

/// A simulated rig procedure of one node.
type RigRun = fn(&NodeSensor) -> CalibrationRecording;

/// Records and writes one node's rig sessions: images and sheets.
fn write_rig(node: &NodeSensor, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let id = node.node.id();
    let runs: [(&str, RigRun); 3] = [
        ("static", |n| calibration::static_poses(n, RIG_STEP_S, 1)),
        ("turntable", |n| calibration::turntable(n, RIG_STEP_S, 4)),
        ("drill", |n| calibration::drill(n, RIG_STEP_S, 0.032)),
    ];
    runs.par_iter()
        .map(|(name, record)| -> anyhow::Result<PathBuf> {
            let rec = record(node);
            let image = out.join(format!("node{id}-rig-{name}.img"));
            std::fs::write(&image, &rec.log.image).with_context(|| image.display().to_string())?;
            let sheet = out.join(format!("node{id}-rig-{name}.json"));
            std::fs::write(
                &sheet,
                serde_json::to_string_pretty(&rig_sheet(&rec, &image))?,
            )
            .with_context(|| sheet.display().to_string())?;
            Ok(sheet)
        })
        .collect()
}

/// Simulates and writes everything into `out` (the rig and alignment
/// recordings too).
pub fn write(scenario: &Scenario, out: &Path, truth: bool) -> anyhow::Result<SimOutput> {
    write_with(scenario, out, truth, true)
}

/// Simulates and writes into `out`; `rig` adds each node's calibration
/// and alignment recordings.
pub fn write_with(
    scenario: &Scenario,
    out: &Path,
    truth: bool,
    rig: bool,
) -> anyhow::Result<SimOutput> {
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let session = scenario.build();
    let scenario_file = out.join("scenario.json");
    std::fs::write(&scenario_file, serde_json::to_string_pretty(scenario)?)
        .with_context(|| scenario_file.display().to_string())?;
    let mut cards = Vec::new();
    for log in session.logs() {
        let segment = NodeId::ALL
            .iter()
            .find(|n| n.id() == log.node_id)
            .map_or_else(|| "node".to_string(), |n| format!("{n:?}").to_lowercase());
        let file = out.join(format!("node{}-{segment}.img", log.node_id));
        std::fs::write(&file, &log.image).with_context(|| file.display().to_string())?;
        cards.push(SimCard {
            node: log.node_id,
            segment,
            bytes: log.image.len() as u64,
            file,
            records_generated: log.stats.generated.iter().sum(),
            records_lost_stall: log.stats.lost_stall,
        });
    }
    let mut calibration_files = Vec::new();
    for n in &session.nodes {
        let cal = true_calibration(n);
        let file = out.join(format!("node{}-calibration.json", cal.node));
        std::fs::write(&file, serde_json::to_string_pretty(&cal)?)
            .with_context(|| file.display().to_string())?;
        calibration_files.push(file);
    }
    let mut rig_sheets = Vec::new();
    let mut alignment_images = Vec::new();
    if rig {
        rig_sheets = session
            .nodes
            .par_iter()
            .map(|n| -> anyhow::Result<(u8, Vec<PathBuf>)> {
                Ok((n.node.id(), write_rig(n, out)?))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let pose = calibration::alignment_pose(&session, ALIGNMENT_POSE_S);
        for (n, log) in session.nodes.iter().zip(&pose.logs) {
            let file = out.join(format!("node{}-align.img", n.node.id()));
            std::fs::write(&file, &log.image).with_context(|| file.display().to_string())?;
            alignment_images.push((n.node.id(), file));
        }
    }
    let mut truth_files = Vec::new();
    if truth {
        for (i, t) in session.truth.iter().enumerate() {
            let file = out.join(format!("truth-{:03}.csv", i + 1));
            let f = std::fs::File::create(&file).with_context(|| file.display().to_string())?;
            t.node_grid()
                .write_csv(std::io::BufWriter::new(f))
                .with_context(|| file.display().to_string())?;
            truth_files.push(file);
        }
    }
    Ok(SimOutput {
        out: out.to_path_buf(),
        scenario_file,
        duration_s: session.duration_s,
        gestures: session.truth.len(),
        cards,
        calibration_files,
        rig_sheets,
        alignment_images,
        truth_files,
    })
}

/// `inkine sim`
pub fn run(a: &SimArgs) -> anyhow::Result<()> {
    let s = scenario(a)?;
    let out = write_with(&s, &a.out, !a.no_truth, !a.no_rig)?;
    if a.json {
        return json(&out);
    }
    println!(
        "{}: {} gestures over {:.1} s, {} cards",
        out.out.display(),
        out.gestures,
        out.duration_s,
        out.cards.len()
    );
    for c in &out.cards {
        println!(
            "  {} (node {}, {}): {} bytes, {} records, {} lost to SD stalls",
            c.file.display(),
            c.node,
            c.segment,
            c.bytes,
            c.records_generated,
            c.records_lost_stall
        );
    }
    println!(
        "  calibration models: {} JSON files (nodeN-calibration.json)",
        out.calibration_files.len()
    );
    if !out.rig_sheets.is_empty() {
        println!(
            "  calibration rig: {} nodes, static poses, turntable and drill \
             (nodeN-rig-*.img with their step sheets nodeN-rig-*.json); \
             alignment pose: nodeN-align.img",
            out.rig_sheets.len()
        );
    }
    if !out.truth_files.is_empty() {
        println!(
            "  ground truth: {} CSV files (truth-NNN.csv)",
            out.truth_files.len()
        );
    }
    Ok(())
}
