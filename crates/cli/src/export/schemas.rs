//! The JSON schemas of the MCAP export, kept as files in `crates/cli/schemas`:
//! Foxglove's own for the 3D scene (`schemas/foxglove`, copied unchanged) and
//! ours for the numeric series (`schemas/inkine`).

/// `foxglove.FrameTransforms`.
pub const FRAME_TRANSFORMS: (&str, &str) = (
    "foxglove.FrameTransforms",
    include_str!("../../schemas/foxglove/FrameTransforms.json"),
);
/// `foxglove.SceneUpdate`.
pub const SCENE_UPDATE: (&str, &str) = (
    "foxglove.SceneUpdate",
    include_str!("../../schemas/foxglove/SceneUpdate.json"),
);
/// A raw IMU sample, counts.
pub const RAW_IMU: (&str, &str) = (
    "inkine.RawImu",
    include_str!("../../schemas/inkine/RawImu.json"),
);
/// A calibrated IMU sample, SI.
pub const CALIBRATED_IMU: (&str, &str) = (
    "inkine.CalibratedImu",
    include_str!("../../schemas/inkine/CalibratedImu.json"),
);
/// A segment orientation.
pub const SEGMENT_ORIENTATION: (&str, &str) = (
    "inkine.SegmentOrientation",
    include_str!("../../schemas/inkine/SegmentOrientation.json"),
);
/// A joint's angles, degrees.
pub const JOINT_ANGLES: (&str, &str) = (
    "inkine.JointAngles",
    include_str!("../../schemas/inkine/JointAngles.json"),
);
/// A joint's force and torque.
pub const JOINT_LOADS: (&str, &str) = (
    "inkine.JointLoads",
    include_str!("../../schemas/inkine/JointLoads.json"),
);

/// Every schema, by name.
pub const ALL: [(&str, &str); 7] = [
    FRAME_TRANSFORMS,
    SCENE_UPDATE,
    RAW_IMU,
    CALIBRATED_IMU,
    SEGMENT_ORIENTATION,
    JOINT_ANGLES,
    JOINT_LOADS,
];

/// The schema text of `name`.
pub fn text(name: &str) -> Option<&'static str> {
    ALL.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_schema_is_json_and_titled_with_its_name() {
        for (name, text) in ALL {
            let v: serde_json::Value = serde_json::from_str(text).unwrap();
            assert_eq!(v["title"], name);
            assert_eq!(v["type"], "object");
        }
    }
}
