//! The ragdoll, the pose-reset ragdoll and the direct Newton–Euler path on the
//! simulator's noise-free pitch and swing (perfect calibration and placement, ideal
//! orientations), against their exact truth: the free ragdoll with the default joint
//! limits on, the swing with the bat in the hand.

#[allow(dead_code)]
mod sim_support;

use inkine_fusion::angles::{angle_series, wrap_pi};
use inkine_fusion::kinetics::direct::{KineticsSettings, fuse_direct};
use inkine_fusion::kinetics::{FusionOutput, GestureInput, NodeStream};
use inkine_fusion::ragdoll::{Ragdoll, RagdollMode, RagdollSettings};
use inkine_fusion::skeleton::Skeleton;
use inkine_sim::body::Segment;
use inkine_sim::gesture::GestureKind;
use inkine_sim::scenario::Scenario;
use inkine_sim::sensor::{MotionSource, SensorErrors};
use inkine_sim::skeleton::Handedness;
use inkine_sim::truth::TruthSample;
use sim_support::skeleton::{node_of, orientation, skeleton_of, v3};

const DT: f64 = 1e-3;

struct Case {
    skeleton: Skeleton,
    input: GestureInput,
    truth: Vec<TruthSample>,
}

/// The noise-free pitch from `before_release_s` before ball release to `after_s` after,
/// sampled at 1 kHz: ideal node outputs and orientations, and the truth.
fn noise_free_pitch(before_release_s: f64, after_s: f64) -> Case {
    noise_free(GestureKind::Pitch, before_release_s, after_s)
}

/// A noise-free gesture from `before_s` before its key instant (ball release, or the
/// swing's bat-speed peak) to `after_s` after.
fn noise_free(kind: GestureKind, before_release_s: f64, after_s: f64) -> Case {
    noise_free_at(kind, before_release_s, after_s, DT)
}

/// [`noise_free`] sampled every `dt` s.
fn noise_free_at(kind: GestureKind, before_release_s: f64, after_s: f64, dt: f64) -> Case {
    noise_free_of(Handedness::Right, kind, before_release_s, after_s, dt)
}

/// [`noise_free_at`] of a `hand`ed athlete.
fn noise_free_of(
    hand: Handedness,
    kind: GestureKind,
    before_release_s: f64,
    after_s: f64,
    dt: f64,
) -> Case {
    let scenario = Scenario {
        gestures: vec![kind],
        hand,
        errors: SensorErrors::none(),
        lead_in_s: 1.0,
        rest_s: 1.0,
        ..Scenario::default()
    };
    let session = scenario.build();
    let skeleton = skeleton_of(&session, true);
    let gt = &session.truth[0];
    let release = gt.instants().release_s.unwrap_or(gt.instants().peak_s);
    let t0 = release - before_release_s;
    let n = ((before_release_s + after_s) / dt).round() as usize;
    let mut nodes = vec![NodeStream::default(); 5];
    let mut truth = Vec::with_capacity(n);
    for k in 0..n {
        let t = t0 + k as f64 * dt;
        for (i, &seg) in Segment::ALL.iter().enumerate() {
            let placement = session.node(node_of(seg)).expect("node").placement;
            let kin = session.motion.node_kinematics(&placement, t);
            nodes[i]
                .specific_force_node_m_s2
                .push(kin.specific_force_node_m_s2);
            nodes[i].omega_node_rad_s.push(kin.omega_node_rad_s);
            nodes[i].orientation.push(orientation(kin.rot.matrix()));
        }
        truth.push(gt.at(t));
    }
    let release_sample = (before_release_s / dt).round() as usize;
    let input = GestureInput {
        sample_period_s: dt,
        nodes,
        correction_samples: (0..n).step_by((0.15 / dt).round() as usize).collect(),
        release_sample: (kind == GestureKind::Pitch).then_some(release_sample),
    };
    Case {
        skeleton,
        input,
        truth,
    }
}

/// Per joint (fusion order): (force RMS error, moment RMS error) in % of the true peak,
/// and per segment the largest orientation error, degrees; over the samples from `skip`
/// to `skip` before the end (α at the first and last samples is a one-sided
/// difference: on the re-timed pitch, whose trunk still accelerates 50 ms after release,
/// the last one alone is ~120 N off the waist and thorax loads, 0.2 % RMS of the peak).
struct Figures {
    force_pct: Vec<f64>,
    moment_pct: Vec<f64>,
    force_peak_pct: Vec<f64>,
    orientation_deg: Vec<f64>,
    isb_rms_deg: [f64; 4],
}

fn figures(case: &Case, out: &FusionOutput, skip: usize) -> Figures {
    let q = inkine_frames::world::isb_from_segment();
    let end = out.len() - skip;
    let mut force_pct = Vec::new();
    let mut moment_pct = Vec::new();
    let mut force_peak_pct = Vec::new();
    for j in 0..5 {
        let t = 4 - j; // truth joints run distal to proximal
        let (mut ef, mut em, mut pf, mut pm, mut mf) = (0.0, 0.0, 0.0f64, 0.0f64, 0.0f64);
        for k in skip..end {
            let tj = &case.truth[k].joints[t];
            let (f_t, m_t) = (v3(tj.force_world_n), v3(tj.moment_world_n_m));
            ef += (out.joints[j].force_world_n[k] - f_t).norm_squared();
            em += (out.joints[j].moment_world_n_m[k] - m_t).norm_squared();
            pf = pf.max(f_t.norm());
            pm = pm.max(m_t.norm());
            mf = mf.max(out.joints[j].force_world_n[k].norm());
        }
        let count = (end - skip) as f64;
        force_pct.push(100.0 * (ef / count).sqrt() / pf);
        moment_pct.push(100.0 * (em / count).sqrt() / pm);
        force_peak_pct.push(100.0 * (mf - pf).abs() / pf);
    }
    let orientation_deg = (0..5)
        .map(|i| {
            (skip..end)
                .map(|k| {
                    let w = case.truth[k].segments[i].quat_wxyz;
                    let truth = inkine_frames::from_wxyz(w).expect("unit") * q;
                    inkine_frames::angle_between(&out.segments[i].orientation[k], &truth)
                        .to_degrees()
                })
                .fold(0.0, f64::max)
        })
        .collect();
    let angles = angle_series(
        &case.skeleton,
        out,
        inkine_fusion::skeleton::Handedness::Right,
    );
    let mut isb = [0.0; 4];
    for (a, truth) in angles.iter().zip(&case.truth).take(end).skip(skip) {
        let t = &truth.angles;
        let pairs = [
            (a.trunk_zxy_rad, t.trunk_zxy_rad),
            (a.shoulder_yxy_rad, t.shoulder_yxy_rad),
            (a.elbow_zxy_rad, t.elbow_zxy_rad),
            (a.wrist_zxy_rad, t.wrist_zxy_rad),
        ];
        for (s, (m, tr)) in pairs.iter().enumerate() {
            isb[s] += (0..3).map(|c| wrap_pi(m[c] - tr[c]).powi(2)).sum::<f64>() / 3.0;
        }
    }
    let isb_rms_deg = isb.map(|v| (v / (end - skip) as f64).sqrt().to_degrees());
    Figures {
        force_pct,
        moment_pct,
        force_peak_pct,
        orientation_deg,
        isb_rms_deg,
    }
}

fn report(name: &str, f: &Figures) {
    eprintln!(
        "{name}: force RMS % [waist, trunk, shoulder, elbow, wrist] {:.3?}, moment RMS % {:.3?}, peak force % {:.3?}, orientation max ° {:.3?}, ISB RMS ° [trunk, shoulder, elbow, wrist] {:.3?}",
        f.force_pct, f.moment_pct, f.force_peak_pct, f.orientation_deg, f.isb_rms_deg
    );
}

/// The direct path's and the pose-reset ragdoll's load error on noise-free data at 1 kHz,
/// % RMS of the peak. Their only error is α's central difference of the gyro,
/// O(Δt²): on the pitch's sharpest 20 ms around release it leaves 0.100–0.105 % at
/// 1 kHz (shoulder force, wrist moment) and a quarter of that at 2 kHz.
const EXACT_1KHZ_PCT: f64 = 0.15;

#[test]
fn direct_and_pose_reset_are_exact_on_noise_free_data() {
    let case = noise_free_pitch(0.25, 0.05);
    let direct =
        fuse_direct(&case.skeleton, &case.input, &KineticsSettings::default()).expect("fuses");
    let settings = RagdollSettings {
        mode: RagdollMode::PoseReset,
        ..RagdollSettings::default()
    };
    let mut ragdoll = Ragdoll::new(case.skeleton.clone(), settings, DT).expect("builds");
    let reset = ragdoll.fuse(&case.input).expect("fuses");
    // The first and last samples use one-sided differences for α.
    for (name, out) in [("direct", &direct), ("pose reset", &reset)] {
        let f = figures(&case, out, 1);
        report(name, &f);
        for j in 0..5 {
            assert!(
                f.force_pct[j] < EXACT_1KHZ_PCT,
                "{name}: joint {j} force RMS {:.4} % of peak",
                f.force_pct[j]
            );
            assert!(
                f.moment_pct[j] < EXACT_1KHZ_PCT,
                "{name}: joint {j} moment RMS {:.4} % of peak",
                f.moment_pct[j]
            );
        }
        for (i, e) in f.orientation_deg.iter().enumerate() {
            assert!(*e < 0.1, "{name}: segment {i} orientation error {e:.4}°");
        }
        for (s, e) in f.isb_rms_deg.iter().enumerate() {
            assert!(*e < 0.1, "{name}: ISB angle set {s} RMS error {e:.4}°");
        }
    }
}

#[test]
fn direct_path_converges_as_the_sample_period_squared() {
    // Half the sample period, a quarter of the error: α's central difference is all
    // there is (measured 0.017–0.026 % at 2 kHz against 0.042–0.105 % at 1 kHz).
    let case = noise_free_at(GestureKind::Pitch, 0.25, 0.05, DT / 2.0);
    let direct =
        fuse_direct(&case.skeleton, &case.input, &KineticsSettings::default()).expect("fuses");
    let f = figures(&case, &direct, 1);
    report("direct at 2 kHz", &f);
    for j in 0..5 {
        assert!(
            f.force_pct[j] < 0.04 && f.moment_pct[j] < 0.04,
            "joint {j} force {:.4} %, moment {:.4} % RMS of peak at 2 kHz",
            f.force_pct[j],
            f.moment_pct[j]
        );
    }
}

#[test]
fn free_ragdoll_follows_the_noise_free_pitch() {
    let case = noise_free_pitch(0.25, 0.05);
    let mut ragdoll =
        Ragdoll::new(case.skeleton.clone(), RagdollSettings::default(), DT).expect("builds");
    let out = ragdoll.fuse(&case.input).expect("fuses");
    let f = figures(&case, &out, 1);
    report("free ragdoll", &f);
    for j in 2..5 {
        assert!(
            f.force_pct[j] < 1.5,
            "joint {j} force RMS {:.3} % of peak",
            f.force_pct[j]
        );
        assert!(
            f.moment_pct[j] < 1.5,
            "joint {j} moment RMS {:.3} % of peak",
            f.moment_pct[j]
        );
    }
    for i in 2..5 {
        assert!(
            f.orientation_deg[i] < 1.0,
            "segment {i} orientation error {:.3}°",
            f.orientation_deg[i]
        );
    }
}

/// The fusion's name for a simulator handedness.
fn fusion_hand(hand: Handedness) -> inkine_fusion::skeleton::Handedness {
    match hand {
        Handedness::Right => inkine_fusion::skeleton::Handedness::Right,
        Handedness::Left => inkine_fusion::skeleton::Handedness::Left,
    }
}

#[test]
fn pitch_metrics_match_the_truth_on_noise_free_data() {
    // The left-hander is the right-hander's pitch mirrored: its clinical peaks are the
    // arm's own varus and IR moments, of the same sign as the right arm's.
    for hand in [Handedness::Right, Handedness::Left] {
        let case = noise_free_of(hand, GestureKind::Pitch, 0.25, 0.05, DT);
        let out =
            fuse_direct(&case.skeleton, &case.input, &KineticsSettings::default()).expect("fuses");
        let angles = angle_series(&case.skeleton, &out, fusion_hand(hand));
        let m = inkine_fusion::stats::pitch_metrics(
            &case.skeleton,
            &out,
            &angles,
            fusion_hand(hand),
            case.input.release_sample,
        )
        .expect("arm");
        let best = |f: &dyn Fn(&TruthSample) -> f64| {
            case.truth
                .iter()
                .skip(1)
                .map(f)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let er = best(&|t| t.angles.shoulder_external_rotation_rad);
        let varus = best(&|t| t.clinical.elbow_varus_moment_n_m);
        let ir = best(&|t| t.clinical.shoulder_ir_moment_n_m);
        let compression = best(&|t| t.clinical.shoulder_compression_n);
        eprintln!(
            "{hand:?} pitch metrics: max ER {:.2}° (truth {:.2}°), varus {:.2} N·m ({:.2}), IR moment {:.2} N·m ({:.2}), distraction {:.1} N ({:.1}), IR velocity {:.0} °/s",
            m.max_external_rotation_rad.0.to_degrees(),
            er.to_degrees(),
            m.peak_elbow_varus_n_m.0,
            varus,
            m.peak_shoulder_internal_rotation_n_m.0,
            ir,
            m.peak_shoulder_distraction_n.0,
            compression,
            m.peak_internal_rotation_velocity_rad_s.0.to_degrees()
        );
        assert!((m.max_external_rotation_rad.0 - er).abs().to_degrees() < 0.1);
        assert!(
            (m.peak_elbow_varus_n_m.0 - varus).abs() < 0.005 * varus.abs(),
            "{hand:?}: varus {:.2} N·m, truth {varus:.2}",
            m.peak_elbow_varus_n_m.0
        );
        assert!(
            (m.peak_shoulder_internal_rotation_n_m.0 - ir).abs() < 0.005 * ir.abs(),
            "{hand:?}: IR moment {:.2} N·m, truth {ir:.2}",
            m.peak_shoulder_internal_rotation_n_m.0
        );
        assert!((m.peak_shoulder_distraction_n.0 - compression).abs() < 0.005 * compression.abs());
        assert_eq!(m.ball_release_index, 250);
    }
}

#[test]
fn swing_carries_the_bat_and_predicts_its_speed() {
    // From 0.25 s before the bat-speed peak to 0.05 s after.
    let case = noise_free(GestureKind::Swing, 0.25, 0.05);
    let direct =
        fuse_direct(&case.skeleton, &case.input, &KineticsSettings::default()).expect("fuses");
    let mut ragdoll =
        Ragdoll::new(case.skeleton.clone(), RagdollSettings::default(), DT).expect("builds");
    let free = ragdoll.fuse(&case.input).expect("fuses");
    for (name, out, tolerance_pct) in [("direct", &direct, 0.1), ("free ragdoll", &free, 1.5)] {
        let f = figures(&case, out, 1);
        report(&format!("swing, {name}"), &f);
        // The wrist, elbow and shoulder carry the bat: its 0.88 kg dominate their loads.
        for j in 2..5 {
            assert!(
                f.force_pct[j] < tolerance_pct && f.moment_pct[j] < tolerance_pct,
                "{name}: joint {j} force {:.3} %, moment {:.3} % RMS of peak",
                f.force_pct[j],
                f.moment_pct[j]
            );
        }
    }
    // Without the bat the wrist would miss most of its load.
    let mut bare = case.skeleton.clone();
    bare.held = None;
    let without = fuse_direct(&bare, &case.input, &KineticsSettings::default()).expect("fuses");
    assert!(figures(&case, &without, 1).force_pct[4] > 30.0);

    let n = case.input.len();
    let m =
        inkine_fusion::stats::swing_metadata(&case.skeleton, &direct, 0, n - 1).expect("a hand");
    let truth_at = &case.truth[m.impact_index];
    let hand_truth = v3(truth_at.segments[4].com_vel_m_s).norm();
    let bat_truth = truth_at.held_speed_m_s;
    let (bat_peak_truth, bat_peak_k) = case
        .truth
        .iter()
        .map(|t| t.held_speed_m_s)
        .enumerate()
        .fold((0.0, 0), |b, (k, v)| if v > b.0 { (v, k) } else { b });
    eprintln!(
        "swing: impact {} (truth bat peak {bat_peak_k}), bat {:.2} m/s (truth {bat_truth:.2}, peak {bat_peak_truth:.2}), hand {:.2} m/s (truth {hand_truth:.2}), hand {:.1} % of bat",
        m.impact_index,
        m.predicted_bat_speed_m_s,
        m.hand_speed_at_impact_m_s,
        m.hand_percent_of_bat_speed
    );
    assert!((m.predicted_bat_speed_m_s - bat_truth).abs() < 0.005 * bat_truth);
    assert!((m.hand_speed_at_impact_m_s - hand_truth).abs() < 0.005 * hand_truth);
    assert!(
        (m.hand_percent_of_bat_speed - 100.0 * hand_truth / bat_truth).abs() < 0.5,
        "{m:?}"
    );
    // A free swing (no ball): impact is the hand's speed peak, near the bat's.
    assert!(m.efficiency > 0.999);
    assert!((m.bat_minus_hand_peak_s).abs() < 0.05);
}

#[test]
fn free_ragdoll_joints_hold_at_ball_release() {
    // Up to the instant of the largest rates: the joints' separation is what the solver
    // leaves. On the re-timed pitch (IR velocity ~7500 °/s raw at release) it is
    // 0.67 mm at the default 2 iterations, 0.37 mm at 3 and 0.24 mm at 4.
    let case = noise_free_pitch(0.25, 0.0);
    let mut ragdoll =
        Ragdoll::new(case.skeleton.clone(), RagdollSettings::default(), DT).expect("builds");
    ragdoll.fuse(&case.input).expect("fuses");
    let engine = ragdoll.engine();
    let mut worst: f64 = 0.0;
    for i in 1..case.skeleton.len() {
        let parent = engine.world.bodies.get(engine.bodies[i - 1]).expect("body");
        let child = engine.world.bodies.get(engine.bodies[i]).expect("body");
        let d = case.skeleton.segments[i - 1].distal_joint_m;
        let anchor = *parent.position() * rapier3d_f64::math::Vector::new(d.x, d.y, d.z);
        worst = worst.max((anchor - child.position().translation).length());
    }
    eprintln!("largest joint separation at release: {:.4} mm", worst * 1e3);
    assert!(worst < 0.75e-3, "joint separation {:.3} mm", worst * 1e3);
}
