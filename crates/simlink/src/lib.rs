//! The simulator's scenario in inkine's types, for tests and `inkine sim`: what a
//! perfect bench calibration and alignment of a simulated node would find, as an
//! `inkine-calib` [`NodeCalibration`], and the operator's step sheet of a simulated
//! calibration-rig recording, as an `inkine-calib` [`RigSheet`]. One definition of each
//! conversion, so tests and the command line judge against the same "truth".
//!
//! Depends only on `inkine-sim` and `inkine-calib` (and through them `inkine-protocol`): fusion's tests
//! dev-depend on it, so it must not depend on fusion or anything above it.

use inkine_calib::rig::{RigAxis, RigReference, RigSheet, RigSheetStep};
use inkine_calib::{ChannelCal, NodeCalibration, Sensor, SensorCal};
use inkine_sim::calibration::{CalibrationRecording, StepReference};
use inkine_sim::sensor::{self as sim_sensor, NodeSensor};
use nalgebra::{Rotation3, UnitQuaternion};
use std::path::{Path, PathBuf};

/// The simulator's sensor for an `inkine-calib` sensor.
pub fn sim_sensor_of(sensor: Sensor) -> sim_sensor::Sensor {
    match sensor {
        Sensor::HighAcc => sim_sensor::Sensor::HighAcc,
        Sensor::LowAcc => sim_sensor::Sensor::LowAcc,
        Sensor::HighGyro => sim_sensor::Sensor::HighGyro,
        Sensor::LowGyro => sim_sensor::Sensor::LowGyro,
    }
}

/// Which offsets a calibration carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Offsets {
    /// The bench's: the node's true offsets, without the turn-on bias of a session
    /// (a real bench calibration does not see it either).
    Bench,
    /// A calibration at power-on of the session: the offsets moved by the node's
    /// turn-on bias (when the scenario has that error on).
    AtPowerOn,
}

/// The node's true per-channel slopes and offsets ([`Offsets`] says which), and its
/// true mounting on its segment as the alignment procedure measures it (the
/// simulator's misplacement included).
pub fn true_calibration(node: &NodeSensor, offsets: Offsets) -> NodeCalibration {
    let mut cal = NodeCalibration::nominal(node.node.id(), 1);
    for sensor in Sensor::ALL {
        let s = sim_sensor_of(sensor);
        *cal.sensor_mut(sensor) = SensorCal {
            axes: [0, 1, 2].map(|a| {
                let c = node.calibration.channel(s, a);
                let bias = match offsets {
                    Offsets::AtPowerOn if node.errors.bias => node.bias_si[s as usize][a],
                    _ => 0.0,
                };
                ChannelCal {
                    slope_counts_per_si: c.slope_counts_per_si,
                    offset_counts: c.offset_counts + c.slope_counts_per_si * bias,
                    offset_sigma_counts: None,
                }
            }),
            full: None,
        };
    }
    cal.mounting.measured_segment_from_node = Some(segment_from_node(node));
    cal
}

/// The node's true node-to-segment rotation (`v_segment = q · v_node`, in the
/// simulator's ISB segment axes).
pub fn segment_from_node(node: &NodeSensor) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        *node.placement.node_to_segment.matrix(),
    ))
}

/// The settling time trimmed off each rig step's start, ms (the rig's motor and the
/// node's mount ring for about that long).
pub const RIG_SETTLE_MS: u64 = 50;
/// Trimmed off each step's end, ms (a low-range record's earlier axes).
pub const RIG_TAIL_MS: u64 = 5;

/// The operator's sheet for a simulated rig recording: each step's window in node
/// time, less [`RIG_SETTLE_MS`] at its start and [`RIG_TAIL_MS`] at its end, with its
/// reference; `image` names the SD image (its file name only).
pub fn rig_sheet(rec: &CalibrationRecording, image: &Path) -> RigSheet {
    let axis = |i: usize| RigAxis {
        axis: i.min(2),
        negated: false,
    };
    let steps = rec
        .steps
        .iter()
        .map(|st| {
            let (a, b) = rec.step_window_ms(st);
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
                window_ms: [
                    a + RIG_SETTLE_MS,
                    b.saturating_sub(RIG_TAIL_MS).max(a + RIG_SETTLE_MS + 1),
                ],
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

#[cfg(test)]
mod tests {
    use super::*;
    use inkine_sim::scenario::Scenario;
    use inkine_sim::sensor::{NodeId, SensorErrors};

    #[test]
    fn power_on_offsets_carry_the_turn_on_bias_and_bench_ones_do_not() {
        let session = Scenario {
            gestures: vec![],
            errors: SensorErrors::all(),
            ..Scenario::default()
        }
        .build();
        let node = session.node(NodeId::Forearm).expect("five nodes");
        let bench = true_calibration(node, Offsets::Bench);
        let on = true_calibration(node, Offsets::AtPowerOn);
        let s = sim_sensor::Sensor::LowGyro;
        let c = node.calibration.channel(s, 1);
        let got = |cal: &NodeCalibration| cal.sensor(Sensor::LowGyro).axes[1];
        assert_eq!(got(&bench).offset_counts, c.offset_counts);
        assert_eq!(got(&bench).slope_counts_per_si, c.slope_counts_per_si);
        let moved = c.slope_counts_per_si * node.bias_si[s as usize][1];
        assert!((got(&on).offset_counts - c.offset_counts - moved).abs() < 1e-12);
        assert!(moved.abs() > 0.0, "the scenario's turn-on bias is on");
        assert_eq!(
            bench.mounting.measured_segment_from_node,
            Some(segment_from_node(node))
        );
    }

    #[test]
    fn rig_sheet_windows_are_trimmed_and_named_by_file() {
        let session = Scenario {
            gestures: vec![],
            ..Scenario::default()
        }
        .build();
        let node = session.node(NodeId::Hand).expect("five nodes");
        let rec = inkine_sim::calibration::static_poses(node, 1.0, 1);
        let sheet = rig_sheet(&rec, Path::new("/cards/node1-rig-static.img"));
        assert_eq!(sheet.node, node.node.id());
        assert_eq!(sheet.image, PathBuf::from("node1-rig-static.img"));
        assert_eq!(sheet.steps.len(), rec.steps.len());
        for (step, st) in sheet.steps.iter().zip(&rec.steps) {
            let (a, b) = rec.step_window_ms(st);
            assert_eq!(step.window_ms, [a + RIG_SETTLE_MS, b - RIG_TAIL_MS]);
        }
    }
}
