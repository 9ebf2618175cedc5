//! What the simulator-based tests share: a session's nodes, the decoded
//! records of a sim log, and the sim's true calibration in this crate's
//! model (the offset moved by the node's turn-on bias, which is what a
//! calibration session measures).

#![allow(dead_code)]

use inkine_calib::{ChannelCal, NodeCalibration, Sensor, SensorCal};
use inkine_protocol::{TimedRecord, decode_all};
use inkine_sim::gesture::GestureKind;
use inkine_sim::log::NodeLog;
use inkine_sim::scenario::{Scenario, Session};
use inkine_sim::sensor::{self as sim_sensor, NodeSensor, SensorErrors};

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

/// The sim's sensor for one of ours.
pub fn sim(sensor: Sensor) -> sim_sensor::Sensor {
    match sensor {
        Sensor::HighAcc => sim_sensor::Sensor::HighAcc,
        Sensor::LowAcc => sim_sensor::Sensor::LowAcc,
        Sensor::HighGyro => sim_sensor::Sensor::HighGyro,
        Sensor::LowGyro => sim_sensor::Sensor::LowGyro,
    }
}

/// The true channel as a session sees it: the sim's slope, and its offset
/// moved by the turn-on bias (zero when bias is off).
pub fn true_channel(node: &NodeSensor, sensor: Sensor, axis: usize) -> ChannelCal {
    let s = sim(sensor);
    let c = node.calibration.channel(s, axis);
    let bias = if node.errors.bias {
        node.bias_si[s as usize][axis]
    } else {
        0.0
    };
    ChannelCal {
        slope_counts_per_si: c.slope_counts_per_si,
        offset_counts: c.offset_counts + c.slope_counts_per_si * bias,
        offset_sigma_counts: None,
    }
}

/// The node's true calibration in our model (identity mounting).
pub fn true_calibration(node: &NodeSensor) -> NodeCalibration {
    let mut cal = NodeCalibration::nominal(node.node.id(), 1);
    for sensor in Sensor::ALL {
        *cal.sensor_mut(sensor) = SensorCal {
            axes: [0, 1, 2].map(|a| true_channel(node, sensor, a)),
            full: None,
        };
    }
    cal
}
