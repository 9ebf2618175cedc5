//! Our online 9-axis filter against VQF (Laidig and Seel 2023, the `vqf-rs` crate) on
//! general motion: the simulator's slow arm roll, swing and pitch through the full
//! sensor model (logs, decoder, calibration), and a random smooth motion of a whole
//! node with a gyro bias nobody removes. Both run online from the recording's start
//! on the same samples with their default parameters; run with `--nocapture` for every
//! figure.
//!
//! What makes the comparison fair:
//! - One world frame. VQF's earth frame is ENU (x east, y magnetic north, z up); ours
//!   is y up, x to the left, z forward, with magnetic north along +z, so "east" is
//!   −x. VQF's 9D quaternion is put in our frame by that fixed rotation
//!   ([`enu_to_world`]), nothing fitted. A test checks the conversion on a node at rest.
//! - The 9D output of both (VQF's `quat_9d`, not its 6D one).
//! - Three figures per gesture and node: the full orientation error; the inclination
//!   error (the angle between the estimated and true directions of world up in node
//!   axes), which no heading convention can touch; and the error after removing the
//!   best constant heading offset over the gesture, so that a heading reference that
//!   differs by a constant (VQF's slow magnetometer filter still converging) is not
//!   counted against it. Ours must be at least as good on the last two, and is
//!   reported on the first.
//! - A lead-in at rest longer than VQF's rest-detection time (1.5 s) before the first
//!   gesture, so that its rest bias estimation has something to work on.

#[allow(dead_code)]
mod sim_support;

use inkine_fusion::frames::{Orientation, angle_between, world};
use inkine_fusion::orientation::{HeadingInput, OrientationFilter, Settings};
use inkine_sim::gesture::GestureKind;
use inkine_sim::scenario::Scenario;
use inkine_sim::sensor::SensorErrors;
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use sim_support::{DT, stream_of, truth_of};

/// VQF's ENU earth frame in ours: ENU x (east) is our −x, ENU y (north) our +z, ENU z
/// (up) our +y.
fn enu_to_world() -> UnitQuaternion<f64> {
    let m = Matrix3::from_columns(&[-Vector3::x(), Vector3::z(), Vector3::y()]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// One online VQF, its 9D estimate in our world frame after every sample.
struct Vqf {
    v: vqf_rs::VQF,
    to_world: UnitQuaternion<f64>,
}

impl Vqf {
    fn new(mag_period_s: f64) -> Self {
        Self {
            v: vqf_rs::VQF::new(DT, None, Some(mag_period_s), None),
            to_world: enu_to_world(),
        }
    }

    fn update(&mut self, gyro: &Vector3<f64>, acc: &Vector3<f64>, mag: Option<&Vector3<f64>>) {
        self.v.update_gyr([gyro.x, gyro.y, gyro.z]);
        self.v.update_acc([acc.x, acc.y, acc.z]);
        if let Some(m) = mag {
            self.v.update_mag([m.x, m.y, m.z]);
        }
    }

    fn orientation(&self) -> Orientation {
        let q = self.v.quat_9d();
        self.to_world * UnitQuaternion::from_quaternion(Quaternion::new(q.0, q.1, q.2, q.3))
    }
}

/// RMS of the three figures over one gesture, degrees.
#[derive(Debug, Clone, Copy, Default)]
struct Figures {
    full: f64,
    tilt: f64,
    heading_aligned: f64,
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (n, sq) = v.fold((0usize, 0.0), |(n, s), x| (n + 1, s + x * x));
    (sq / n.max(1) as f64).sqrt()
}

/// The twist of a world-frame rotation about world up, rad.
fn heading_of(e: &Orientation) -> f64 {
    let up = world::up();
    2.0 * e.imag().dot(&up).atan2(e.w)
}

fn figures(est: &[Orientation], truth: &[Orientation]) -> Figures {
    let up = world::up();
    let full = rms(est
        .iter()
        .zip(truth)
        .map(|(a, b)| angle_between(a, b).to_degrees()));
    let tilt = rms(est
        .iter()
        .zip(truth)
        .map(|(a, b)| (a.inverse() * up).angle(&(b.inverse() * up)).to_degrees()));
    // The best constant heading offset: the circular mean of the world-frame errors'
    // twists about up.
    let (s, c) = est.iter().zip(truth).fold((0.0, 0.0), |(s, c), (a, b)| {
        let psi = heading_of(&(b * a.inverse()));
        (s + psi.sin(), c + psi.cos())
    });
    let offset = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), f64::atan2(s, c));
    let heading_aligned = rms(est
        .iter()
        .zip(truth)
        .map(|(a, b)| angle_between(&(offset * a), b).to_degrees()));
    Figures {
        full,
        tilt,
        heading_aligned,
    }
}

/// Sums of the figures over nodes or gestures, ours and VQF's.
#[derive(Debug, Default)]
struct Tally {
    ours: [f64; 3],
    vqf: [f64; 3],
}

impl Tally {
    fn add(&mut self, ours: Figures, vqf: Figures) {
        for (t, f) in self
            .ours
            .iter_mut()
            .zip([ours.full, ours.tilt, ours.heading_aligned])
        {
            *t += f;
        }
        for (t, f) in self
            .vqf
            .iter_mut()
            .zip([vqf.full, vqf.tilt, vqf.heading_aligned])
        {
            *t += f;
        }
    }

    /// Ours at least as good on the inclination and heading-aligned figures.
    fn assert_ours_at_least_as_good(&self, what: &str) {
        assert!(
            self.ours[1] <= self.vqf[1] && self.ours[2] <= self.vqf[2],
            "{what}: ours tilt {:.3} / aligned {:.3} vs VQF {:.3} / {:.3} (sums)",
            self.ours[1],
            self.ours[2],
            self.vqf[1],
            self.vqf[2]
        );
    }
}

fn print(what: &str, ours: &Figures, vqf: &Figures) {
    eprintln!(
        "{what}: RMS full / tilt / heading-aligned: ours {:.3}° / {:.3}° / {:.3}°, VQF 9D {:.3}° / {:.3}° / {:.3}°",
        ours.full, ours.tilt, ours.heading_aligned, vqf.full, vqf.tilt, vqf.heading_aligned
    );
}

/// Every node of a simulated session of `kind` with the full sensor model: both filters
/// from the recording's start, the figures over the gesture (from its first motion to
/// its end, session time through each node's clock).
fn sim_gesture(kind: GestureKind, seed: u64) -> Tally {
    let s = Scenario {
        gestures: vec![kind],
        errors: SensorErrors::all(),
        seed,
        lead_in_s: 2.5,
        rest_s: 1.0,
        ..Scenario::default()
    }
    .build();
    let inst = s.truth[0].instants();
    let mut tally = Tally::default();
    for node in &s.nodes {
        let stream = stream_of(&s, node);
        let truth = truth_of(node, &stream);
        let mut ours = OrientationFilter::new(Settings::default());
        let mut vqf = Vqf::new(s.scenario.log.compass_period_ms as f64 * 1e-3);
        let mut est_ours = Vec::new();
        let mut est_vqf = Vec::new();
        let mut truth_in = Vec::new();
        for (x, t) in stream.samples.iter().zip(&truth) {
            let (w, a) = (&x.angular_rate_rad_s, &x.specific_force_m_s2);
            let h = x.magnetic_field_node_ut.map(HeadingInput::Magnetometer);
            ours.update(w, Some(a), h.as_ref(), DT);
            vqf.update(w, a, x.magnetic_field_node_ut.as_ref());
            let session_s = node.clock.session_s(x.time_ms * 1000);
            if (inst.start_s..=inst.end_s).contains(&session_s) {
                est_ours.push(ours.orientation());
                est_vqf.push(vqf.orientation());
                truth_in.push(*t);
            }
        }
        assert!(
            truth_in.len() > 500,
            "{kind:?} {:?}: gesture not in the stream",
            node.node
        );
        let (fo, fv) = (figures(&est_ours, &truth_in), figures(&est_vqf, &truth_in));
        print(&format!("{kind:?} {:?}", node.node), &fo, &fv);
        tally.add(fo, fv);
    }
    tally
}

#[test]
fn slow_arm_roll_at_least_as_accurate_as_vqf() {
    sim_gesture(GestureKind::ArmRoll, 21).assert_ours_at_least_as_good("arm roll");
}

#[test]
fn swing_at_least_as_accurate_as_vqf() {
    sim_gesture(GestureKind::Swing, 22).assert_ours_at_least_as_good("swing");
}

#[test]
fn pitch_at_least_as_accurate_as_vqf() {
    sim_gesture(GestureKind::Pitch, 23).assert_ours_at_least_as_good("pitch");
}

// ---- a random smooth motion of one node ----

/// A small deterministic Gaussian generator (xorshift and Box–Muller).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (core::f64::consts::TAU * v).cos()
    }
    fn vec(&mut self, sigma: f64) -> Vector3<f64> {
        Vector3::new(self.gauss(), self.gauss(), self.gauss()) * sigma
    }
}

/// A smooth random vector signal: a sum of sinusoids per axis, RMS `rms` per axis,
/// frequencies in `f_lo..f_hi` Hz, faded in over the first second of motion.
struct Smooth {
    terms: Vec<(Vector3<f64>, f64, Vector3<f64>)>,
}

impl Smooth {
    fn new(rng: &mut Rng, rms: f64, f_lo: f64, f_hi: f64) -> Self {
        let n = 5;
        // Each term contributes amp²/2 of variance per axis.
        let amp = rms * (2.0 / n as f64).sqrt();
        let terms = (0..n)
            .map(|_| {
                let f = f_lo + (f_hi - f_lo) * rng.uniform();
                let a = Vector3::new(rng.gauss(), rng.gauss(), rng.gauss()) * amp;
                let phase = Vector3::new(rng.uniform(), rng.uniform(), rng.uniform())
                    * core::f64::consts::TAU;
                (a, core::f64::consts::TAU * f, phase)
            })
            .collect();
        Self { terms }
    }

    fn at(&self, t_s: f64) -> Vector3<f64> {
        let fade = if t_s <= 0.0 {
            0.0
        } else if t_s >= 1.0 {
            1.0
        } else {
            0.5 - 0.5 * (core::f64::consts::PI * t_s).cos()
        };
        let v = self.terms.iter().fold(Vector3::zeros(), |acc, (a, w, p)| {
            acc + a.component_mul(&Vector3::new(
                (w * t_s + p.x).sin(),
                (w * t_s + p.y).sin(),
                (w * t_s + p.z).sin(),
            ))
        });
        v * fade
    }
}

/// One node in random smooth motion after `rest_s` at rest: true orientation and the
/// three sensors (gyro with a constant bias and white noise, accelerometer with white
/// noise, the HMC6343's raw field at its own 10 Hz updates, quantised to 0.1 µT and
/// logged every 150 ms).
struct RandomMotion {
    truth: Vec<Orientation>,
    gyro: Vec<Vector3<f64>>,
    acc: Vec<Vector3<f64>>,
    mag: Vec<Option<Vector3<f64>>>,
    motion_start: usize,
}

fn random_motion(seed: u64, rest_s: f64, motion_s: f64) -> RandomMotion {
    let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    // Human-limb-like: about 1.5 rad/s and 2 m/s² RMS per axis, up to 2 Hz.
    let rate = Smooth::new(&mut rng, 1.5, 0.1, 2.0);
    let accel = Smooth::new(&mut rng, 2.0, 0.2, 2.0);
    let bias = rng.vec(0.01);
    let dip = 60f64.to_radians();
    let field = (world::forward() * dip.cos() - world::up() * dip.sin()) * 50.0;
    let g_up = world::up() * world::STANDARD_GRAVITY_M_S2;
    let n = ((rest_s + motion_s) / DT) as usize;
    let mut q = UnitQuaternion::from_euler_angles(rng.gauss(), rng.gauss(), rng.gauss());
    let mut m = RandomMotion {
        truth: vec![],
        gyro: vec![],
        acc: vec![],
        mag: vec![],
        motion_start: (rest_s / DT) as usize,
    };
    let mut chip_field = None;
    let sub = 10;
    for k in 0..n {
        let t = k as f64 * DT;
        if k > 0 {
            // The truth: the exact exponential at each sub-step's midpoint.
            for j in 0..sub {
                let tm = t - DT + (j as f64 + 0.5) * DT / sub as f64;
                q *= UnitQuaternion::from_scaled_axis(rate.at(tm - rest_s) * (DT / sub as f64));
            }
        }
        if k % 100 == 0 {
            let b = q.inverse() * field;
            chip_field = Some(b.map(|v| (v * 10.0).round() / 10.0));
        }
        m.truth.push(q);
        m.gyro.push(rate.at(t - rest_s) + bias + rng.vec(0.01));
        m.acc
            .push(q.inverse() * (g_up + accel.at(t - rest_s)) + rng.vec(0.05));
        m.mag.push(if k % 150 == 0 { chip_field } else { None });
    }
    m
}

#[test]
fn random_smooth_motion_at_least_as_accurate_as_vqf() {
    let mut tally = Tally::default();
    for seed in 1..=3 {
        let m = random_motion(seed, 3.0, 20.0);
        let mut ours = OrientationFilter::new(Settings::default());
        let mut vqf = Vqf::new(0.15);
        let mut est_ours = Vec::new();
        let mut est_vqf = Vec::new();
        for k in 0..m.truth.len() {
            let h = m.mag[k].map(HeadingInput::Magnetometer);
            ours.update(&m.gyro[k], Some(&m.acc[k]), h.as_ref(), DT);
            vqf.update(&m.gyro[k], &m.acc[k], m.mag[k].as_ref());
            if k >= m.motion_start {
                est_ours.push(ours.orientation());
                est_vqf.push(vqf.orientation());
            }
        }
        let truth = &m.truth[m.motion_start..];
        let (fo, fv) = (figures(&est_ours, truth), figures(&est_vqf, truth));
        print(&format!("random smooth motion, seed {seed}"), &fo, &fv);
        tally.add(fo, fv);
    }
    tally.assert_ours_at_least_as_good("random smooth motion");
}

#[test]
fn vqf_frame_conversion_matches_the_truth_at_rest() {
    // A node at rest in a known orientation, exact sensors: VQF's 9D estimate, put in
    // our frame, is the truth (its heading filter converges within its first samples).
    let q = UnitQuaternion::from_euler_angles(0.3, -1.1, 2.0);
    let dip = 60f64.to_radians();
    let field = (world::forward() * dip.cos() - world::up() * dip.sin()) * 50.0;
    let acc = q.inverse() * (world::up() * world::STANDARD_GRAVITY_M_S2);
    let mag = q.inverse() * field;
    let mut vqf = Vqf::new(0.15);
    for k in 0..3000 {
        vqf.update(&Vector3::zeros(), &acc, (k % 150 == 0).then_some(&mag));
    }
    let err = angle_between(&vqf.orientation(), &q).to_degrees();
    assert!(err < 0.5, "VQF in our frame is {err}° off at rest");
}
