//! Prints a simulated pitch as a marker lab reports it: elbow flexion and
//! abduction at fixed times from release, maximum external rotation to
//! release and the speed peaks of the elbow, wrist and hand, for the seeds
//! given on the command line (default 7 8 9), beside the real fastballs'
//! means that `tests/pitch_shape.rs` holds it to.
//!
//! `cargo run -p inkine-sim --example pitch_shape -- 1 2 3`
use inkine_sim::body::{Anthropometrics, BspTable};
use inkine_sim::gesture::{Gesture, GestureParams};
use inkine_sim::landmarks::PitchShape;
use inkine_sim::math::G0;
use inkine_sim::poi::PitchPoi;
use inkine_sim::sensor::{NodeId, NodeKinematics, nominal_placement};
use inkine_sim::skeleton::{Handedness, Held};
use inkine_sim::truth::{AthleteModel, GestureTruth};
use std::sync::Arc;

use inkine_sim::landmarks::recorded::{ABDUCTION_DEG, ELBOW_FLEXION_DEG, TIMES_S};

fn main() {
    let seeds: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let seeds = if seeds.is_empty() {
        vec![7, 8, 9]
    } else {
        seeds
    };
    let model = Arc::new(AthleteModel::new(
        Anthropometrics::default(),
        BspTable::DeLeva,
        Handedness::Right,
    ));
    let row = |name: &str, v: &[f64]| {
        let cells: Vec<String> = v.iter().map(|x| format!("{x:6.1}")).collect();
        println!("{name:<16}{}", cells.join(""));
    };
    let t: Vec<String> = TIMES_S.iter().map(|x| format!("{:6.0}", x * 1e3)).collect();
    println!("{:<16}{}", "ms from release", t.join(""));
    row("elbow real", &ELBOW_FLEXION_DEG.map(|b| b.0));
    row("abduction real", &ABDUCTION_DEG.map(|b| b.0));
    for seed in seeds {
        let gesture = model.released(Gesture::pitch(2.0, &GestureParams::default(), seed));
        let release = gesture.instants.release_s.unwrap_or(2.0);
        let gt = GestureTruth {
            model: model.clone(),
            gesture,
            index: 0,
            held: Held::Ball { release_s: release },
            margin_s: 0.0,
        };
        let samples: Vec<_> = (-400..=200)
            .map(|k| gt.at(release + k as f64 * 1e-3))
            .collect();
        let Ok(shape) = PitchShape::measure(&samples, release) else {
            continue;
        };
        let at = |f: &dyn Fn(f64) -> Option<f64>| -> Vec<f64> {
            TIMES_S.iter().map(|&t| f(t).unwrap_or(f64::NAN)).collect()
        };
        row(
            &format!("elbow seed {seed}"),
            &at(&|t| shape.elbow_flexion_at(t)),
        );
        row(&format!("abd seed {seed}"), &at(&|t| shape.abduction_at(t)));
        println!(
            "  MER→release {:.0} ms (real 31 ± 2); peaks, arm lengths/s at ms: elbow {:.1} at {:.0} (real 23.9 at −61), \
             wrist {:.1} at {:.0} (real 32.4), hand {:.1} at {:.0} (real 39.1; both −8…−17); arm {:.3} m",
            shape.mer_to_release_s * 1e3,
            shape.elbow.arm_lengths_per_s,
            shape.elbow.t_from_release_s * 1e3,
            shape.wrist.arm_lengths_per_s,
            shape.wrist.t_from_release_s * 1e3,
            shape.hand.arm_lengths_per_s,
            shape.hand.t_from_release_s * 1e3,
            shape.arm_length_m,
        );
        if let Ok(p) = PitchPoi::measure(&samples, release, 1e-3) {
            println!(
                "  POI: ER {:.0}° (169±10), IR {:.0} ({:.0} raw at {:+.0} ms; 4531±316), elbow ext {:.0} (2465±239), \
                 torso {:.0} (1055±88), pelvis {:.0} (752±94), varus {:.0} (111±20) at {:+.0} ms, IR moment {:.0} (106±19) at {:+.0} ms, \
                 ball {:.1} m/s (37.9±2.1) hand {:.1}, max elbow flex {:.0}, max hor abd {:.0}, distraction {:.0}/{:.0} N",
                p.max_er_deg,
                p.ir_velocity_deg_s.filtered,
                p.ir_velocity_deg_s.raw,
                p.ir_velocity_deg_s.raw_t_s * 1e3,
                p.elbow_extension_deg_s.filtered,
                p.torso_velocity_deg_s.filtered,
                p.pelvis_velocity_deg_s.filtered,
                p.varus_n_m.filtered,
                p.varus_n_m.filtered_t_s * 1e3,
                p.shoulder_ir_n_m.filtered,
                p.shoulder_ir_n_m.filtered_t_s * 1e3,
                p.ball_speed_m_s,
                p.hand_at_release_m_s,
                p.max_elbow_flexion_deg,
                p.max_horizontal_abduction_deg,
                p.distraction_after_n,
                p.distraction_before_n,
            );
        }
        let mut nodes = Vec::new();
        for node in NodeId::ALL {
            let seg = node.segment();
            let place = nominal_placement(node, model.body.segment(seg).length_m);
            let (mut f, mut axis) = (0.0f64, 0.0f64);
            for k in -300..=300 {
                let kin = model.kinematics(&gt.gesture, release + k as f64 * 1e-3);
                let nk = NodeKinematics::from_link(&kin[seg.index()], &place, &model.gravity_m_s2);
                f = f.max(nk.specific_force_node_m_s2.norm() / G0);
                axis = axis.max(nk.specific_force_node_m_s2.amax() / G0);
            }
            nodes.push(format!("{node:?} {f:.0} g ({axis:.0} one axis)"));
        }
        println!("  nodes: {}", nodes.join(", "));
    }
}
