//! The orientation filter on analytic motions with exactly known truth: constant-rate
//! spins, sequences of 90° turns, static poses with a biased gyro, magnetic
//! disturbances, high-g pulses, separate sensor rates, the thesis' filter, and the
//! smoother.

use inkine_fusion::frames::{CompassFrame, HeadingPitchRoll, Orientation, angle_between, world};
use inkine_fusion::orientation::{
    GyroIntegrator, HeadingInput, OrientationFilter, Sample, Settings, ThesisKalman, smooth,
};
use nalgebra::{UnitQuaternion, Vector3};

const DT: f64 = 0.001;
const G: f64 = world::STANDARD_GRAVITY_M_S2;

/// Earth field, µT: 48 µT with a 60° dip, pointing to magnetic north (world +z).
fn field_world() -> Vector3<f64> {
    let dip = 60f64.to_radians();
    (world::forward() * dip.cos() - world::up() * dip.sin()) * 48.0
}

/// A motion: rotation-rate segments (body axis × rate, duration) from an initial pose.
struct Motion {
    initial: Orientation,
    segments: Vec<(Vector3<f64>, f64)>,
}

/// Truth and measurements at every 1 ms step.
struct Run {
    truth: Vec<Orientation>,
    gyro: Vec<Vector3<f64>>,
    acc: Vec<Vector3<f64>>,
    mag: Vec<Vector3<f64>>,
}

fn simulate(m: &Motion) -> Run {
    let mut q = m.initial;
    let mut run = Run {
        truth: vec![],
        gyro: vec![],
        acc: vec![],
        mag: vec![],
    };
    for (w, dur) in &m.segments {
        let steps = (dur / DT).round() as usize;
        for _ in 0..steps {
            q *= UnitQuaternion::from_scaled_axis(w * DT);
            run.truth.push(q);
            run.gyro.push(*w);
            run.acc.push(q.inverse() * (world::up() * G));
            run.mag.push(q.inverse() * field_world());
        }
    }
    run
}

/// Feeds the run at gyro 1 kHz, acc every `acc_every` and mag every `mag_every`
/// samples; returns the filter and the max and RMS error (deg) after `settle` samples.
fn run_filter(
    settings: Settings,
    run: &Run,
    gyro_bias: Vector3<f64>,
    acc_every: usize,
    mag_every: usize,
    settle: usize,
) -> (OrientationFilter, f64, f64) {
    // The synthetic samples here are the exact rate over the preceding interval.
    let settings = Settings {
        trapezoidal_gyro: false,
        ..settings
    };
    let mut f = OrientationFilter::new(settings);
    let cf = settings.compass_frame;
    let (mut max, mut sq, mut n) = (0.0f64, 0.0, 0);
    for k in 0..run.truth.len() {
        let acc = k.is_multiple_of(acc_every).then_some(run.acc[k]);
        let heading = k
            .is_multiple_of(mag_every)
            .then(|| match settings.heading_source {
                inkine_fusion::orientation::HeadingSource::Compass => HeadingInput::Compass(
                    cf.to_orientation(&cf.to_heading_pitch_roll(&run.truth[k])),
                ),
                _ => HeadingInput::Magnetometer(run.mag[k]),
            });
        f.update(
            &(run.gyro[k] + gyro_bias),
            acc.as_ref(),
            heading.as_ref(),
            DT,
        );
        if k >= settle {
            let e = angle_between(&f.orientation(), &run.truth[k]).to_degrees();
            max = max.max(e);
            sq += e * e;
            n += 1;
        }
    }
    (f, max, (sq / n.max(1) as f64).sqrt())
}

fn rest(s: f64) -> (Vector3<f64>, f64) {
    (Vector3::zeros(), s)
}

fn turns() -> Motion {
    // 90° turns about node x, y, z and a skew axis, 0.5 s each, rests between.
    let q90 = core::f64::consts::FRAC_PI_2 / 0.5;
    let skew = Vector3::new(1.0, 1.0, -1.0).normalize();
    Motion {
        initial: UnitQuaternion::from_euler_angles(0.2, -0.4, 1.0),
        segments: vec![
            rest(1.0),
            (Vector3::x() * q90, 0.5),
            rest(0.5),
            (Vector3::y() * q90, 0.5),
            rest(0.5),
            (Vector3::z() * q90, 0.5),
            rest(0.5),
            (skew * q90, 0.5),
            rest(1.0),
        ],
    }
}

#[test]
fn constant_rate_spin_noise_free_in_every_mode() {
    // 2 rad/s about world up (node y, with the node level), 5 s.
    let m = Motion {
        initial: UnitQuaternion::identity(),
        segments: vec![rest(0.2), (Vector3::y() * 2.0, 5.0)],
    };
    let run = simulate(&m);
    for settings in [
        Settings::default(),
        Settings::six_axis(),
        Settings::compass(),
    ] {
        let (f, max, _) = run_filter(settings, &run, Vector3::zeros(), 1, 150, 50);
        assert!(max < 0.1, "{:?}: max error {max}°", settings.heading_source);
        assert!(
            !f.flags().initialising
                || settings.heading_source
                    != inkine_fusion::orientation::HeadingSource::Magnetometer
        );
    }
}

#[test]
fn ninety_degree_turns_noise_free() {
    let run = simulate(&turns());
    let (f, max, rms) = run_filter(Settings::default(), &run, Vector3::zeros(), 1, 150, 50);
    assert!(max < 0.1 && rms < 0.05, "max {max}°, rms {rms}°");
    assert!(!f.flags().initialising);
    // The truth really turned: the end pose is far from the start.
    assert!(angle_between(&run.truth[0], run.truth.last().unwrap()).to_degrees() > 60.0);
}

#[test]
fn static_pose_with_biased_gyro() {
    let m = Motion {
        initial: UnitQuaternion::from_euler_angles(0.5, 0.3, -2.0),
        segments: vec![rest(20.0)],
    };
    let run = simulate(&m);
    let bias = Vector3::new(0.03, -0.05, 0.04); // rad/s: 1.7–2.9 °/s
    for settings in [Settings::default(), Settings::six_axis()] {
        let (f, max, _) = run_filter(settings, &run, bias, 1, 150, 2000);
        let tilt_err = {
            let up_est = f.orientation() * run.acc[0].normalize();
            up_est.angle(&world::up()).to_degrees()
        };
        assert!(
            tilt_err < 0.05,
            "{:?}: tilt error {tilt_err}°",
            settings.heading_source
        );
        assert!(
            (f.bias_rad_s() - bias).norm() < 2e-4,
            "{:?}: bias {:?}",
            settings.heading_source,
            f.bias_rad_s()
        );
        if settings.heading_source != inkine_fusion::orientation::HeadingSource::None {
            assert!(max < 0.5, "9-axis max error {max}°");
        }
        assert!(f.flags().at_rest);
        assert!(f.counters().rest_updates > 30);
    }
    // Gyro alone drifts by |b|·t.
    let mut g = GyroIntegrator::new(m.initial);
    for w in &run.gyro {
        g.update(&(w + bias), DT);
    }
    let drift = angle_between(&g.orientation(), run.truth.last().unwrap()).to_degrees();
    assert!(drift > 50.0, "gyro-only drift {drift}°");
}

#[test]
fn separate_sensor_rates() {
    // gyro 1 kHz, acc 333 Hz, magnetometer every 150 ms.
    let run = simulate(&turns());
    let (_, max, _) = run_filter(Settings::default(), &run, Vector3::zeros(), 3, 150, 50);
    assert!(max < 0.1, "max {max}°");
    // And a 100 Hz filter on every tenth sample of the same truth.
    let m = turns();
    let mut q = m.initial;
    let mut f = OrientationFilter::new(Settings {
        trapezoidal_gyro: false,
        ..Settings::default()
    });
    let mut worst = 0.0f64;
    let mut t = 0usize;
    for (w, dur) in &m.segments {
        for _ in 0..(dur / 0.01).round() as usize {
            q *= UnitQuaternion::from_scaled_axis(w * 0.01);
            let acc = q.inverse() * (world::up() * G);
            let mag = HeadingInput::Magnetometer(q.inverse() * field_world());
            f.update(w, Some(&acc), t.is_multiple_of(15).then_some(&mag), 0.01);
            if t > 10 {
                worst = worst.max(angle_between(&f.orientation(), &q).to_degrees());
            }
            t += 1;
        }
    }
    assert!(worst < 0.1, "100 Hz max {worst}°");
}

#[test]
fn magnetic_disturbance_is_rejected() {
    let m = Motion {
        initial: UnitQuaternion::identity(),
        segments: vec![rest(3.0), (Vector3::y() * 1.0, 1.0), rest(3.0)],
    };
    let mut run = simulate(&m);
    // A steel object near the node from 2 s to 5 s adds 30 µT sideways.
    for k in 2000..5000 {
        run.mag[k] += run.truth[k].inverse() * Vector3::new(30.0, 0.0, 0.0);
    }
    let (f, max, _) = run_filter(Settings::default(), &run, Vector3::zeros(), 1, 150, 50);
    assert!(max < 0.2, "max {max}° under disturbance");
    assert!(f.counters().heading_rejections >= 15, "{:?}", f.counters());
}

#[test]
fn high_g_pulse_is_rejected() {
    // Static node; a 4 g linear acceleration along node z for 0.2 s.
    let m = Motion {
        initial: UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        segments: vec![rest(6.0)],
    };
    let mut run = simulate(&m);
    for k in 3000..3200 {
        run.acc[k] += Vector3::z() * 4.0 * G;
    }
    let (f, max, _) = run_filter(Settings::default(), &run, Vector3::zeros(), 1, 150, 50);
    assert!(max < 0.05, "max {max}° through the pulse");
    assert!(f.counters().gravity_rejections >= 19, "{:?}", f.counters());
    assert!(!f.flags().gravity_rejected, "the last window was fine");
}

#[test]
fn compass_mode_uses_the_compass_only_when_quasi_static() {
    let run = simulate(&turns());
    let (f, max, _) = run_filter(Settings::compass(), &run, Vector3::zeros(), 1, 150, 50);
    assert!(max < 0.1, "max {max}°");
    // During the turns (1 rad/s and more) compass samples are refused.
    assert!(f.counters().heading_rejections > 5, "{:?}", f.counters());
    assert!(f.counters().heading_updates > 10, "{:?}", f.counters());
}

#[test]
fn bad_samples_do_not_panic_or_corrupt() {
    let mut f = OrientationFilter::new(Settings::default());
    let up = Vector3::new(0.0, G, 0.0);
    for _ in 0..100 {
        f.update(&Vector3::zeros(), Some(&up), None, DT);
    }
    let q = f.orientation();
    f.update(
        &Vector3::new(f64::NAN, 0.0, 0.0),
        Some(&Vector3::repeat(f64::INFINITY)),
        None,
        DT,
    );
    f.update(
        &Vector3::zeros(),
        None,
        Some(&HeadingInput::Magnetometer(Vector3::zeros())),
        -1.0,
    );
    f.update(&Vector3::zeros(), None, None, f64::NAN);
    let nan = CompassFrame::default().to_orientation(&HeadingPitchRoll {
        heading_rad: f64::NAN,
        ..Default::default()
    });
    let mut compass = OrientationFilter::new(Settings::compass());
    compass.update_heading(&HeadingInput::Compass(nan));
    assert_eq!(compass.counters().invalid_samples, 1);
    assert_eq!(f.orientation(), q);
    assert!(f.counters().invalid_samples >= 4);
}

#[test]
fn thesis_filter_tracks_turns_with_compass_at_rest() {
    let run = simulate(&turns());
    let cf = CompassFrame::default();
    let mut k = ThesisKalman::new(run.truth[0], 1e-2, 1e-6, 1e-4, DT);
    let mut max = 0.0f64;
    for i in 0..run.truth.len() {
        k.predict(&run.gyro[i]);
        if i % 150 == 0 {
            let hpr = cf.to_heading_pitch_roll(&run.truth[i]);
            k.correct(&cf.to_orientation(&hpr));
        }
        max = max.max(angle_between(&k.orientation(), &run.truth[i]).to_degrees());
    }
    // First-order integration at π rad/s: small but not zero error.
    assert!(max < 0.5, "thesis filter max {max}°");
}

#[test]
fn smoother_removes_drift_inside_a_gesture() {
    // 6-axis with a biased gyro the filter has not learnt yet: rest, turns, rest.
    let bias = Vector3::new(0.02, 0.0, -0.02);
    let run = simulate(&turns());
    let samples: Vec<Sample> = (0..run.truth.len())
        .map(|k| Sample {
            gyro_rad_s: run.gyro[k] + bias,
            acc_m_s2: Some(run.acc[k]),
            heading: None,
            dt_s: DT,
        })
        .collect();
    let settings = Settings {
        rest_bias_estimation: false,
        trapezoidal_gyro: false,
        ..Settings::six_axis()
    };
    let smoothed = smooth(&settings, &samples);
    let mut fwd = OrientationFilter::new(settings);
    let (mut e_f, mut e_s) = (0.0f64, 0.0f64);
    for k in 0..samples.len() {
        fwd.update(
            &samples[k].gyro_rad_s,
            samples[k].acc_m_s2.as_ref(),
            None,
            DT,
        );
        // Tilt error only (6-axis: heading is unobservable).
        let up = run.acc[k].normalize();
        e_f = e_f.max((fwd.orientation() * up).angle(&world::up()).to_degrees());
        e_s = e_s.max((smoothed[k] * up).angle(&world::up()).to_degrees());
    }
    assert!(e_s < e_f, "smoothed {e_s}° vs forward {e_f}°");
    assert!(e_s < 0.5, "smoothed tilt error {e_s}°");
}

/// A fast, non-commuting motion known in closed form: yaw and pitch oscillating out
/// of phase (coning), peak rate about 100 rad/s (5700 °/s, a pitch's), 1 s.
fn coning(t: f64) -> Orientation {
    let (a, b, w) = (1.2, 0.9, 2.0 * core::f64::consts::PI * 12.0);
    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), a * (w * t).sin())
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), b * (w * t).cos())
}

/// The instantaneous body rate of [`coning`] at `t`: 2·q⁻¹·q̇ by a central difference
/// (error far below the integration errors measured).
fn coning_rate(t: f64) -> Vector3<f64> {
    let h = 1e-6;
    let d = coning(t).inverse() * coning(t + h);
    let d0 = coning(t).inverse() * coning(t - h);
    (d.scaled_axis() - d0.scaled_axis()) / (2.0 * h)
}

#[test]
fn instantaneous_rate_samples_are_integrated_with_simpson_and_coning() {
    // Gyro samples are the rate at the sample instant (what the sensor and the
    // simulator give), not the mean over the interval. The default step (the parabola
    // through the last three samples, Simpson and the two-sample coning correction)
    // integrates them far better than the rectangle rule.
    let err_of = |trapezoidal: bool| {
        let settings = Settings {
            trapezoidal_gyro: trapezoidal,
            heading_source: inkine_fusion::orientation::HeadingSource::None,
            ..Settings::default()
        };
        let mut f = OrientationFilter::with_orientation(settings, coning(0.0), 1e-3);
        f.prime_gyro(&coning_rate(0.0));
        let mut worst = 0.0f64;
        for k in 1..=1000 {
            let t = k as f64 * DT;
            let q = coning(t);
            // A sensor at the centre of rotation: the specific force is gravity.
            f.update(
                &coning_rate(t),
                Some(&(q.inverse() * (world::up() * G))),
                None,
                DT,
            );
            worst = worst.max(angle_between(&f.orientation(), &q).to_degrees());
        }
        worst
    };
    let peak = (0..1000)
        .map(|k| coning_rate(k as f64 * DT).norm())
        .fold(0.0, f64::max);
    assert!(peak > 80.0, "peak rate {peak} rad/s");
    let (second, first) = (err_of(true), err_of(false));
    eprintln!("coning at {peak:.0} rad/s: parabola {second}°, rectangle {first}°");
    // Measured: 0.004° (the trapezoid with its coning term: 1.14°; the rectangle
    // rule: 5.2°), over a second of 12 Hz coning, far harsher than a pitch's burst.
    assert!(second < 0.02, "parabola + coning: max {second}°");
    assert!(first > 100.0 * second, "rectangle {first}° vs {second}°");
}

#[test]
fn smoother_ignores_gravity_under_horizontal_acceleration() {
    // Rest, a 90° turn, rest with a 1.5 m/s² sideways push (|f| changes by 1.2 %, so
    // the |f| gate passes it; its direction is 8.7° off up), rest. The smoother's
    // two-sided quasi-static test keeps gravity out of the push.
    let m = Motion {
        initial: UnitQuaternion::from_euler_angles(0.2, -0.4, 1.0),
        segments: vec![
            rest(1.0),
            (Vector3::x() * core::f64::consts::PI, 0.5),
            rest(3.0),
        ],
    };
    let run = simulate(&m);
    let n = run.truth.len();
    let mut samples: Vec<Sample> = (0..n)
        .map(|k| Sample {
            gyro_rad_s: run.gyro[k],
            acc_m_s2: Some(run.acc[k]),
            heading: (k % 150 == 0).then_some(HeadingInput::Magnetometer(run.mag[k])),
            dt_s: DT,
        })
        .collect();
    let push = 2000..2500;
    for k in push.clone() {
        let u = (k - push.start) as f64 / push.len() as f64;
        let a_world = world::left() * 1.5 * (u * core::f64::consts::PI).sin().powi(2);
        let f = samples[k].acc_m_s2.unwrap() + run.truth[k].inverse() * a_world;
        samples[k].acc_m_s2 = Some(f);
    }
    let worst = |settings: &Settings| {
        // After the first accelerometer window and heading sample.
        smooth(settings, &samples)
            .iter()
            .zip(&run.truth)
            .skip(20)
            .map(|(a, b)| angle_between(a, b).to_degrees())
            .fold(0.0, f64::max)
    };
    // The synthetic samples here are the exact rate over the preceding interval.
    let settings = Settings {
        trapezoidal_gyro: false,
        ..Settings::default()
    };
    let ours = worst(&settings);
    let one_sided = worst(&Settings {
        smoother_static_window_s: 0.0,
        ..settings
    });
    eprintln!("push: smoothed max {ours}°, one-sided {one_sided}°");
    // Measured 0.10° (exact without the push): the push's gentle edges, under the
    // spread gate, still reach both passes a little.
    assert!(ours < 0.15, "smoothed max {ours}°");
    assert!(
        one_sided > 10.0 * ours,
        "without the two-sided test {one_sided}° vs {ours}°"
    );
}

#[test]
fn gravity_gate_refuses_sideways_acceleration_but_not_its_own_error_at_rest() {
    // A level node that believes, confidently, that it is tilted by 10°: at rest the
    // innovation gate must not lock that error in.
    let truth = UnitQuaternion::identity();
    let wrong = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 10f64.to_radians());
    let up = truth.inverse() * (world::up() * G);
    let at_rest = |gate: f64| {
        let settings = Settings {
            gravity_innovation_gate: gate,
            ..Settings::six_axis()
        };
        let mut f = OrientationFilter::with_orientation(settings, wrong, 1e-3);
        for _ in 0..3000 {
            f.update(&Vector3::zeros(), Some(&up), None, DT);
        }
        (f.orientation() * up).angle(&world::up()).to_degrees()
    };
    // How fast the error goes is the stated confidence's business (1 mrad here); the
    // gate must not slow it once the rest detector has seen rest.
    let (gated, ungated) = (at_rest(9.0), at_rest(0.0));
    assert!(gated < 1.0, "tilt error after 3 s at rest {gated}°");
    assert!(
        gated < ungated + 0.05,
        "gated {gated}° vs ungated {ungated}°"
    );
    // Turning slowly (0.5 rad/s about up, not rest) under a 1 m/s² sideways push that
    // the |f| gate passes: the gate refuses it, the ungated filter tilts.
    let run = |gate: f64| {
        let mut f = OrientationFilter::with_orientation(
            Settings {
                gravity_innovation_gate: gate,
                trapezoidal_gyro: false,
                ..Settings::six_axis()
            },
            truth,
            1e-3,
        );
        // The bias learnt at an earlier rest: otherwise its prior uncertainty opens
        // the gate within a second and the push is taken for bias.
        f.set_bias(Vector3::zeros(), 1e-4);
        let mut q = truth;
        let w = Vector3::y() * 0.5;
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            q *= UnitQuaternion::from_scaled_axis(w * DT);
            let f_world = world::up() * G + world::left();
            f.update(&w, Some(&(q.inverse() * f_world)), None, DT);
            let up_node = q.inverse() * world::up();
            worst = worst.max((f.orientation() * up_node).angle(&world::up()).to_degrees());
        }
        worst
    };
    let (gated, ungated) = (run(9.0), run(0.0));
    eprintln!(
        "slow turn under a sideways push: tilt error gated {gated:.3}°, ungated {ungated:.3}°"
    );
    assert!(gated < 0.2, "gated tilt error {gated}°");
    assert!(ungated > 1.0, "ungated tilt error {ungated}°");
}
