//! Earth-fixed frames other tools expect: the project's y-up world, ENU and NED.
//!
//! The project world has +z = north (magnetic north, or true north once a session's
//! heading offset is applied), +x = west and +y = up, so ENU is (−x, z, y) and NED is
//! (z, −x, −y). Only the world axes change: the body axes of an exported orientation
//! stay the node's (compose with [`crate::compass::chip_from_node`] for the compass
//! chip's forward-right-down body axes).

use core::fmt;
use core::str::FromStr;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::{FrameError, Orientation};

/// An earth-fixed frame to express world vectors and orientations in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum EarthFrame {
    /// The project's world: x west (athlete's left), y up, z north (forward).
    #[default]
    YUp,
    /// East, north, up.
    Enu,
    /// North, east, down.
    Ned,
}

impl EarthFrame {
    /// All frames, for listings and tests.
    pub const ALL: [EarthFrame; 3] = [Self::YUp, Self::Enu, Self::Ned];

    /// The rotation whose matrix turns y-up world coordinates into this frame's.
    pub fn from_world(self) -> UnitQuaternion<f64> {
        #[rustfmt::skip]
        let m = match self {
            Self::YUp => return UnitQuaternion::identity(),
            Self::Enu => Matrix3::new(
                -1.0, 0.0, 0.0,
                0.0, 0.0, 1.0,
                0.0, 1.0, 0.0,
            ),
            Self::Ned => Matrix3::new(
                0.0, 0.0, 1.0,
                -1.0, 0.0, 0.0,
                0.0, -1.0, 0.0,
            ),
        };
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
    }

    /// A world vector's coordinates in this frame.
    pub fn vector_from_world(self, v_world: &Vector3<f64>) -> Vector3<f64> {
        self.from_world() * v_world
    }

    /// A vector given in this frame, in world coordinates.
    pub fn vector_to_world(self, v: &Vector3<f64>) -> Vector3<f64> {
        self.from_world().inverse() * v
    }

    /// A body-to-world orientation as body-to-this-frame.
    pub fn orientation_from_world(self, q_world: &Orientation) -> Orientation {
        self.from_world() * q_world
    }

    /// A body-to-this-frame orientation as body-to-world.
    pub fn orientation_to_world(self, q: &Orientation) -> Orientation {
        self.from_world().inverse() * q
    }

    /// The name [`FromStr`] accepts and [`fmt::Display`] prints.
    pub fn name(self) -> &'static str {
        match self {
            Self::YUp => "y-up",
            Self::Enu => "enu",
            Self::Ned => "ned",
        }
    }
}

impl fmt::Display for EarthFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for EarthFrame {
    type Err = FrameError;

    /// Accepts `y-up` (also `yup`, `world`), `enu` and `ned`, in any case.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "y-up" | "yup" | "world" => Ok(Self::YUp),
            "enu" => Ok(Self::Enu),
            "ned" => Ok(Self::Ned),
            _ => Err(FrameError::UnknownEarthFrame(s.to_owned())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quat::tests::any_orientation;
    use crate::{angle_between, world};
    use proptest::prelude::*;

    #[test]
    fn axes_land_where_named() {
        let north = world::forward();
        let west = world::left();
        let up = world::up();
        let enu = EarthFrame::Enu;
        assert!((enu.vector_from_world(&-west) - Vector3::x()).norm() < 1e-15);
        assert!((enu.vector_from_world(&north) - Vector3::y()).norm() < 1e-15);
        assert!((enu.vector_from_world(&up) - Vector3::z()).norm() < 1e-15);
        let ned = EarthFrame::Ned;
        assert!((ned.vector_from_world(&north) - Vector3::x()).norm() < 1e-15);
        assert!((ned.vector_from_world(&-west) - Vector3::y()).norm() < 1e-15);
        assert!((ned.vector_from_world(&-up) - Vector3::z()).norm() < 1e-15);
    }

    #[test]
    fn names_round_trip() {
        for f in EarthFrame::ALL {
            assert_eq!(f.to_string().parse::<EarthFrame>(), Ok(f));
        }
        assert_eq!("ENU".parse::<EarthFrame>(), Ok(EarthFrame::Enu));
        assert!(matches!(
            "nwu".parse::<EarthFrame>(),
            Err(FrameError::UnknownEarthFrame(_))
        ));
    }

    proptest! {
        #[test]
        fn orientation_round_trip_and_consistency(
            q in any_orientation(),
            v in prop::array::uniform3(-5.0f64..5.0),
        ) {
            let v_body = Vector3::from(v);
            for f in EarthFrame::ALL {
                let qe = f.orientation_from_world(&q);
                prop_assert!(angle_between(&f.orientation_to_world(&qe), &q) < 1e-9);
                // Rotating a body vector into the frame equals rotating into the world
                // and then converting the world vector.
                let direct = qe * v_body;
                let via_world = f.vector_from_world(&(q * v_body));
                prop_assert!((direct - via_world).norm() < 1e-12);
                prop_assert!((f.vector_to_world(&via_world) - q * v_body).norm() < 1e-12);
            }
        }
    }
}
