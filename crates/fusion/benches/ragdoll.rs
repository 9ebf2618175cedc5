//! Fusing a framed 1 s five-node pitch (the simulator's, noise-free): the free ragdoll
//! (input application + Rapier step + kinetics), the pose-reset ragdoll and the direct
//! path (also as `inkine fuse` runs it: release searched for, essential series only),
//! next to 1000 bare Rapier steps of the same skeleton. One iteration is 1 s of data,
//! so real-time multiple = 1 s / time per iteration.

// The tests' simulator-to-fusion names and frames (one definition for both).
#[allow(dead_code)]
#[path = "../tests/sim_support/skeleton.rs"]
mod skeleton;

use criterion::{Criterion, criterion_group, criterion_main};
use inkine_fusion::kinetics::direct::{KineticsSettings, fuse_direct};
use inkine_fusion::kinetics::{GestureInput, NodeStream, Recorded};
use inkine_fusion::ragdoll::{Ragdoll, RagdollMode, RagdollSettings};
use inkine_fusion::skeleton::{
    Anthropometrics, BodyTable, NodePlacement, RootMount, SessionPlacement, Skeleton,
};
use inkine_sim::body::Segment;
use inkine_sim::gesture::GestureKind;
use inkine_sim::scenario::Scenario;
use inkine_sim::sensor::{MotionSource, Placement, SensorErrors};
use nalgebra::UnitQuaternion;
use skeleton::{node_of, orientation, q_isb};
use std::hint::black_box;

const DT: f64 = 1e-3;

/// The simulator's pitch as node streams, with the fusion's own default skeleton (the
/// bench measures time, not accuracy) and the simulator's node placement.
fn framed_pitch() -> (Skeleton, GestureInput) {
    let session = Scenario {
        gestures: vec![GestureKind::Pitch],
        errors: SensorErrors::none(),
        lead_in_s: 1.0,
        rest_s: 1.0,
        ..Scenario::default()
    }
    .build();
    let q = q_isb();
    let mut skeleton = Skeleton::pitcher(
        &Anthropometrics::default(),
        BodyTable::DeLeva,
        &SessionPlacement::default(),
    )
    .expect("valid");
    skeleton.root = RootMount::Free;
    let release = session.truth[0].instants().release_s.expect("pitch");
    let t0 = release - 0.8;
    let placements: Vec<Placement> = Segment::ALL
        .iter()
        .map(|&s| session.node(node_of(s)).expect("node").placement)
        .collect();
    for (s, p) in skeleton.segments.iter_mut().zip(&placements) {
        s.node = NodePlacement {
            position_m: q.transpose() * p.position_m,
            segment_to_node: orientation(&(p.node_to_segment.matrix().transpose() * q)),
        };
    }
    let mut nodes = vec![NodeStream::default(); 5];
    for k in 0..1000 {
        let t = t0 + k as f64 * DT;
        for (i, p) in placements.iter().enumerate() {
            let kin = session.motion.node_kinematics(p, t);
            nodes[i]
                .specific_force_node_m_s2
                .push(kin.specific_force_node_m_s2);
            nodes[i].omega_node_rad_s.push(kin.omega_node_rad_s);
            nodes[i]
                .orientation
                .push(UnitQuaternion::from_rotation_matrix(&kin.rot));
        }
    }
    let input = GestureInput {
        sample_period_s: DT,
        nodes,
        correction_samples: (0..1000).step_by(150).collect(),
        // the ball leaves the hand at the simulator's release (the bench times the
        // fusion, not the search for release)
        release_sample: Some(800),
    };
    (skeleton, input)
}

fn bench(c: &mut Criterion) {
    let (skeleton, input) = framed_pitch();
    let mut group = c.benchmark_group("fuse_1s_five_node_pitch");
    let mut free = Ragdoll::new(skeleton.clone(), RagdollSettings::default(), DT).expect("builds");
    group.bench_function("free_ragdoll", |b| {
        b.iter(|| black_box(free.fuse(black_box(&input)).expect("fuses")))
    });
    let reset_settings = RagdollSettings {
        mode: RagdollMode::PoseReset,
        ..RagdollSettings::default()
    };
    let mut reset = Ragdoll::new(skeleton.clone(), reset_settings, DT).expect("builds");
    group.bench_function("pose_reset_ragdoll", |b| {
        b.iter(|| black_box(reset.fuse(black_box(&input)).expect("fuses")))
    });
    group.bench_function("direct", |b| {
        b.iter(|| {
            black_box(
                fuse_direct(&skeleton, black_box(&input), &KineticsSettings::default())
                    .expect("fuses"),
            )
        })
    });
    // What `inkine fuse` runs: release found from the hand's momentum, and only the
    // series the angles, statistics and stored physics read.
    let search = GestureInput {
        release_sample: None,
        ..input.clone()
    };
    let essential = KineticsSettings {
        recorded: Recorded::Essential,
        ..KineticsSettings::default()
    };
    group.bench_function("direct_essential_release_search", |b| {
        b.iter(|| black_box(fuse_direct(&skeleton, black_box(&search), &essential).expect("fuses")))
    });
    let mut bare = Ragdoll::new(skeleton.clone(), RagdollSettings::default(), DT).expect("builds");
    group.bench_function("bare_rapier_1000_steps", |b| {
        b.iter(|| {
            for _ in 0..1000 {
                bare.step_engine();
            }
        })
    });
    // The same without joint limits: fewer joint rows for the solver.
    let mut open = skeleton.clone();
    open.set_limits_enabled(false);
    let mut free_open = Ragdoll::new(open.clone(), RagdollSettings::default(), DT).expect("builds");
    group.bench_function("free_ragdoll_no_limits", |b| {
        b.iter(|| black_box(free_open.fuse(black_box(&input)).expect("fuses")))
    });
    let mut bare_open = Ragdoll::new(open, RagdollSettings::default(), DT).expect("builds");
    group.bench_function("bare_rapier_1000_steps_no_limits", |b| {
        b.iter(|| {
            for _ in 0..1000 {
                bare_open.step_engine();
            }
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
