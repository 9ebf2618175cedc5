//! What the simulator-based tests share: a session's nodes, the decoded
//! records of a sim log, and the sim's true calibration in this crate's
//! model (the offset moved by the node's turn-on bias, which is what a
//! calibration session measures).

#![allow(dead_code)]

use inkine_calib::{ChannelCal, NodeCalibration, Sensor};
use inkine_protocol::{TimedRecord, decode_all};
use inkine_sim::gesture::GestureKind;
use inkine_sim::log::NodeLog;
use inkine_sim::scenario::{Scenario, Session};
use inkine_sim::sensor::{NodeSensor, SensorErrors};
use inkine_simlink::Offsets;

/// Every error of the sensor model on except thermal drift, which moves
/// offsets during a session by design (the sim documents it; offset
/// recalibration in real recordings is what handles it).
pub fn calibration_errors() -> SensorErrors {
    SensorErrors {
        thermal: false,
        ..SensorErrors::all()
    }
}

/// A one-pitch session (its nodes are what the calibration rigs record).
pub fn session(errors: SensorErrors, seed: u64) -> Session {
    Scenario {
        gestures: vec![GestureKind::Pitch],
        errors,
        seed,
        ..Scenario::default()
    }
    .build()
}

/// The decoded records of a sim log.
pub fn records(log: &NodeLog) -> Vec<TimedRecord> {
    decode_all(&log.image[..])
        .map(|(r, _)| r)
        .unwrap_or_default()
}

/// The true channel as a session sees it: the sim's slope, and its offset
/// moved by the turn-on bias (zero when bias is off).
pub fn true_channel(node: &NodeSensor, sensor: Sensor, axis: usize) -> ChannelCal {
    true_calibration(node).sensor(sensor).axes[axis]
}

/// The node's true calibration in our model (identity mounting): simlink's,
/// with the offsets a calibration at power-on measures.
pub fn true_calibration(node: &NodeSensor) -> NodeCalibration {
    let mut cal = inkine_simlink::true_calibration(node, Offsets::AtPowerOn);
    cal.mounting.measured_segment_from_node = None;
    cal
}
