//! Node-to-segment alignment against the simulator's alignment pose: the
//! athlete stands with the arms flat against the sides, every node
//! misplaced on its segment (up to ±60° of twist on the upper arm, as in
//! the thesis), and the recovered offset must be within 2° of the true
//! placement for every node. The stream is built with the sim's true
//! calibration (offset moved by the turn-on bias), so this isolates the
//! alignment; the fits are tested in `sim_calibration.rs`.

mod common;

use common::{records, session, true_calibration};
use inkine_calib::procedure::{AlignmentSettings, align_node};
use inkine_calib::{StreamSettings, assemble_node_stream};
use inkine_frames::{angle_between, from_wxyz};
use inkine_sim::body::Segment;
use inkine_sim::calibration::alignment_pose;
use inkine_sim::sensor::SensorErrors;

#[test]
fn alignment_pose_recovers_every_placement_within_two_degrees() {
    // Every error on: spread, noise, bias, thermal drift, LED spikes,
    // misplacement, clock drift, compass heading noise.
    // Four sessions, so that the upper arm's large twist shows up.
    let mut worst: f64 = 0.0;
    let mut largest_misplacement: f64 = 0.0;
    for seed in 21..25 {
        let s = session(SensorErrors::all(), seed);
        let rec = alignment_pose(&s, 4.0);
        for (k, node) in s.nodes.iter().enumerate() {
            let recs = records(&rec.logs[k]);
            let cal = true_calibration(node);
            let stream = assemble_node_stream(&recs, &cal, &StreamSettings::default())
                .unwrap_or_else(|e| panic!("{e}"));
            // Leave the first half second: the node is still settling in.
            let start = stream.start_ms().unwrap_or(0) + 500;
            let from = stream.samples.partition_point(|x| x.time_ms < start);
            let seg = Segment::ALL
                .iter()
                .position(|&g| g == node.node.segment())
                .unwrap_or(0);
            let world_from_segment = from_wxyz(rec.segment_quat_wxyz[seg]).unwrap();
            let what = format!("seed {seed} node {}", node.node.id());
            let a = align_node(
                &what,
                &stream.samples[from..],
                &world_from_segment,
                &AlignmentSettings::default(),
            )
            .unwrap_or_else(|e| panic!("{e}"));
            let truth = from_wxyz(rec.node_to_segment_wxyz[k]).unwrap();
            let err = angle_between(&a.segment_from_node, &truth).to_degrees();
            let misplaced =
                angle_between(&truth, &nalgebra::UnitQuaternion::identity()).to_degrees();
            eprintln!(
                "{what}: misplaced by {misplaced:.1}°, recovered within {err:.2}° \
             (compass tilt off by {:.2}°, spread {:.2}°)",
                a.tilt_disagreement_rad.to_degrees(),
                a.compass_spread_rad.to_degrees()
            );
            worst = worst.max(err);
            largest_misplacement = largest_misplacement.max(misplaced);
            assert!(err < 2.0, "{what}: {err:.2}° from the true placement");
        }
    }
    eprintln!(
        "worst alignment error {worst:.2}° over misplacements up to {largest_misplacement:.1}°"
    );
}
