//! The truth's segment momenta (the thesis' "impulses") and its
//! waist–ground load agree with Newton and Euler for the whole body: the
//! ground's force plus gravity is the rate of change of the summed linear
//! momenta, and the ground's moment plus gravity's is the rate of change of
//! the summed angular momenta about a fixed point — during a pitch, after
//! the ball has left the hand (so no payload momentum is missing).

use inkine_sim::body::{Anthropometrics, BspTable};
use inkine_sim::gesture::{Gesture, GestureParams};
use inkine_sim::math::Vec3;
use inkine_sim::skeleton::{Handedness, Held};
use inkine_sim::truth::{AthleteModel, GestureTruth, TruthSample};
use std::sync::Arc;

fn v(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// Total linear momentum and angular momentum about the world origin.
fn totals(s: &TruthSample) -> (Vec3, Vec3) {
    s.segments
        .iter()
        .fold((Vec3::zeros(), Vec3::zeros()), |(p, l), g| {
            let pi = v(g.momentum_kg_m_s);
            (
                p + pi,
                l + v(g.angular_momentum_kg_m2_s) + v(g.com_m).cross(&pi),
            )
        })
}

#[test]
fn whole_body_momentum_balance_of_the_truth() {
    for hand in [Handedness::Right, Handedness::Left] {
        let model = Arc::new(AthleteModel::new(
            Anthropometrics::default(),
            BspTable::Winter,
            hand,
        ));
        let release = 2.0;
        let gt = GestureTruth {
            model: model.clone(),
            gesture: Gesture::pitch(release, &GestureParams::default(), 3),
            index: 0,
            held: Held::Ball { release_s: release },
            margin_s: 0.0,
        };
        let mass: f64 = model.chain.links.iter().map(|l| l.mass_kg).sum();
        let g = model.gravity_m_s2;
        let h = 1e-5;
        for k in 1..=12 {
            let t = release + 0.008 * k as f64;
            let s = gt.at(t);
            let (p1, l1) = totals(&gt.at(t + h));
            let (p0, l0) = totals(&gt.at(t - h));
            let (dp, dl) = ((p1 - p0) / (2.0 * h), (l1 - l0) / (2.0 * h));
            let ground = &s.joints[4];
            let f = v(ground.force_world_n);
            let force_sum = f + g * mass;
            let scale_f = dp.norm().max(mass * 9.81);
            assert!(
                (dp - force_sum).norm() < 1e-4 * scale_f,
                "{hand:?} t {t:.3}: dp/dt {dp:?} vs forces {force_sum:?}"
            );
            let origin = v(s.segments[0].origin_m);
            let gravity_moment = s
                .segments
                .iter()
                .zip(&model.chain.links)
                .fold(Vec3::zeros(), |a, (seg, link)| {
                    a + v(seg.com_m).cross(&(g * link.mass_kg))
                });
            let moment_sum = v(ground.moment_world_n_m) + origin.cross(&f) + gravity_moment;
            let scale_m = dl.norm().max(mass * 9.81 * 0.5);
            assert!(
                (dl - moment_sum).norm() < 1e-4 * scale_m,
                "{hand:?} t {t:.3}: dL/dt {dl:?} vs moments {moment_sum:?}"
            );
            // Each segment's momentum is its mass times its CoM velocity.
            for (seg, link) in s.segments.iter().zip(&model.chain.links) {
                let mv = v(seg.com_vel_m_s) * link.mass_kg;
                assert!((v(seg.momentum_kg_m_s) - mv).norm() < 1e-9 * (1.0 + mv.norm()));
            }
        }
    }
}
