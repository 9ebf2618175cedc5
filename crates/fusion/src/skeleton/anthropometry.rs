//! The athlete as the database stores them (thesis PLAYER_ANTHRO_DATA) and the skeleton
//! built from it with a body-segment table and the session's node placement.

use nalgebra::{Matrix3, Vector3};

use super::table::de_leva_trunk;
use super::{
    BatModel, BodyTable, HeldMass, JointDofs, JointKind, JointLimits, JointModel, SegmentKind,
    SegmentModel, SessionPlacement, Skeleton, SkeletonError, parallel_axis, table_row,
};

/// Sex, which selects the de Leva columns (Winter has one set).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Sex {
    /// Male parameters.
    #[default]
    Male,
    /// Female parameters.
    Female,
}

/// The throwing (or batting lead) arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Handedness {
    /// Right arm, on the athlete's right (world −x in the neutral pose).
    #[default]
    Right,
    /// Left arm (world +x).
    Left,
}

/// A player's anthropometrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anthropometrics {
    /// Standing height, m.
    pub height_m: f64,
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Shoulder to elbow joint centre, m.
    pub upper_arm_m: f64,
    /// Elbow to wrist joint centre, m.
    pub forearm_m: f64,
    /// Suprasternal notch to shoulder joint centre, lateral, m.
    pub sternum_to_shoulder_m: f64,
    /// Sex (de Leva columns).
    pub sex: Sex,
    /// Throwing arm.
    pub handedness: Handedness,
}

impl Default for Anthropometrics {
    /// A 90 kg, 1.85 m right-handed male pitcher.
    fn default() -> Self {
        Self {
            height_m: 1.85,
            mass_kg: 90.0,
            upper_arm_m: 0.300,
            forearm_m: 0.286,
            sternum_to_shoulder_m: 0.185,
            sex: Sex::Male,
            handedness: Handedness::Right,
        }
    }
}

/// de Leva's reference man (Table 1): height and the segment lengths the database does
/// not store, m; scaled by height.
const REF_HEIGHT_M: f64 = 1.741;
const REF_UPPER_TRUNK_M: f64 = 0.1707;
const REF_MIDDLE_TRUNK_M: f64 = 0.2155;
const REF_LOWER_TRUNK_M: f64 = 0.1457;
const REF_HAND_M: f64 = 0.0862;

/// The segment lengths the database does not store, de Leva's reference man scaled by
/// height, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ScaledLengths {
    /// Hand, wrist joint centre to the third knuckle.
    pub hand_m: f64,
    /// Waist (lower trunk, hip-joint midpoint to the navel level).
    pub waist_m: f64,
    /// Chest (upper + middle trunk, navel level to the suprasternal notch).
    pub chest_m: f64,
    /// Upper trunk (notch to xiphoid).
    pub upper_trunk_m: f64,
    /// Middle trunk (xiphoid to navel level).
    pub middle_trunk_m: f64,
}

/// [`ScaledLengths`] for a standing height.
pub(crate) fn trunk_and_hand_lengths(height_m: f64) -> ScaledLengths {
    let scale = height_m / REF_HEIGHT_M;
    let (upper, middle) = (REF_UPPER_TRUNK_M * scale, REF_MIDDLE_TRUNK_M * scale);
    ScaledLengths {
        hand_m: REF_HAND_M * scale,
        waist_m: REF_LOWER_TRUNK_M * scale,
        chest_m: upper + middle,
        upper_trunk_m: upper,
        middle_trunk_m: middle,
    }
}

fn check(name: &'static str, value: f64, min: f64, max: f64) -> Result<f64, SkeletonError> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(SkeletonError::Anthropometric {
            name,
            value,
            min,
            max,
        })
    }
}

fn diagonal_inertia(mass_kg: f64, length_m: f64, r: (f64, f64, f64)) -> Matrix3<f64> {
    let k = |f: f64| mass_kg * (f * length_m).powi(2);
    Matrix3::from_diagonal(&Vector3::new(k(r.0), k(r.1), k(r.2)))
}

impl Skeleton {
    /// The five-segment pitching skeleton (waist, chest, upper arm, forearm, hand) of a
    /// player, from a body table and the session's node placement, with the thesis'
    /// joints and default limits (see [`JointLimits::defaults`], mirrored for a left arm), standing with its waist pivot at
    /// the hip-joint midpoint (0.53 of height above the ground origin).
    ///
    /// # Errors
    /// [`SkeletonError::Anthropometric`] for values outside a human range (height
    /// 1–2.5 m, mass 20–250 kg, arm lengths 0.1–0.6 m, sternum–shoulder 0.05–0.4 m),
    /// [`SkeletonError::Placement`] for a node site outside
    /// [`SessionPlacement::validate`]'s ranges.
    ///
    /// The skeleton holds nothing: the kinetics give a pitch's hand its ball
    /// ([`crate::kinetics::direct::KineticsSettings::pitch_ball`]).
    pub fn pitcher(
        anthro: &Anthropometrics,
        table: BodyTable,
        placement: &SessionPlacement,
    ) -> Result<Self, SkeletonError> {
        let height = check("height_m", anthro.height_m, 1.0, 2.5)?;
        let mass = check("mass_kg", anthro.mass_kg, 20.0, 250.0)?;
        let l_ua = check("upper_arm_m", anthro.upper_arm_m, 0.1, 0.6)?;
        let l_fa = check("forearm_m", anthro.forearm_m, 0.1, 0.6)?;
        let l_sh = check(
            "sternum_to_shoulder_m",
            anthro.sternum_to_shoulder_m,
            0.05,
            0.4,
        )?;
        placement.validate()?;
        let scale = height / REF_HEIGHT_M;
        let lengths = trunk_and_hand_lengths(height);
        let l_hand = lengths.hand_m;
        let l_waist = lengths.waist_m;
        let (l_upper, l_middle) = (lengths.upper_trunk_m, lengths.middle_trunk_m);
        let l_chest = lengths.chest_m;
        // Lateral sign of the throwing side: right is world −x.
        let side = match anthro.handedness {
            Handedness::Right => -1.0,
            Handedness::Left => 1.0,
        };
        let [upper, middle, lower] = de_leva_trunk(anthro.sex);

        // Waist = de Leva lower trunk, origin at its lower end (MIDH), CoM from the top.
        let waist_mass = lower.mass_fraction * mass;
        let waist = SegmentModel {
            kind: SegmentKind::Waist,
            length_m: l_waist,
            mass_kg: waist_mass,
            com_m: Vector3::new(0.0, (1.0 - lower.com_fraction) * l_waist, 0.0),
            inertia_com_kg_m2: diagonal_inertia(
                waist_mass,
                l_waist,
                (lower.r_x, lower.r_y, lower.r_z),
            ),
            distal_joint_m: Vector3::new(0.0, l_waist, 0.0),
            node: placement.waist_node(l_waist, l_chest, side),
        };
        // Chest = upper + middle trunk combined (parallel axes to the common CoM).
        let (m_u, m_m) = (upper.mass_fraction * mass, middle.mass_fraction * mass);
        let c_u = Vector3::new(0.0, l_chest - upper.com_fraction * l_upper, 0.0);
        let c_m = Vector3::new(0.0, l_middle * (1.0 - middle.com_fraction), 0.0);
        let chest_mass = m_u + m_m;
        let c_chest = (c_u * m_u + c_m * m_m) / chest_mass;
        let chest_inertia = parallel_axis(
            &diagonal_inertia(m_u, l_upper, (upper.r_x, upper.r_y, upper.r_z)),
            m_u,
            &(c_u - c_chest),
        ) + parallel_axis(
            &diagonal_inertia(m_m, l_middle, (middle.r_x, middle.r_y, middle.r_z)),
            m_m,
            &(c_m - c_chest),
        );
        // Shoulder: lateral by sternum–shoulder, 3 % of height below the notch, 1 cm back.
        let shoulder = Vector3::new(side * l_sh, l_chest - 0.03 * height, -0.01 * scale);
        let chest = SegmentModel {
            kind: SegmentKind::Chest,
            length_m: l_chest,
            mass_kg: chest_mass,
            com_m: c_chest,
            inertia_com_kg_m2: chest_inertia,
            distal_joint_m: shoulder,
            node: placement.chest_node(l_chest, side),
        };
        let arm = |kind: SegmentKind, length: f64, node| -> Result<SegmentModel, SkeletonError> {
            let r = table_row(table, anthro.sex, kind)
                .ok_or(SkeletonError::Chain("arm row missing"))?;
            let m = r.mass_fraction * mass;
            Ok(SegmentModel {
                kind,
                length_m: length,
                mass_kg: m,
                com_m: Vector3::new(0.0, -r.com_fraction * length, 0.0),
                inertia_com_kg_m2: diagonal_inertia(m, length, (r.r_x, r.r_y, r.r_z)),
                distal_joint_m: Vector3::new(0.0, -length, 0.0),
                node,
            })
        };
        let segments = vec![
            waist,
            chest,
            arm(SegmentKind::UpperArm, l_ua, placement.upper_arm_node(side))?,
            arm(SegmentKind::Forearm, l_fa, placement.forearm_node(side))?,
            arm(SegmentKind::Hand, l_hand, placement.hand_node(side))?,
        ];
        // Flexion axis: ISB Z points to the right (segment −x) for a right arm; mirror it
        // for a left arm so that flexion stays positive anteriorly.
        let flexion_axis = Vector3::new(side, 0.0, 0.0);
        let limits = |joint: JointKind| {
            let l = JointLimits::defaults(joint);
            match anthro.handedness {
                Handedness::Right => l,
                Handedness::Left => l.mirrored(),
            }
        };
        let joints = vec![
            JointModel {
                kind: JointKind::WaistGround,
                dofs: JointDofs::Hinge {
                    axis_segment: Vector3::y(),
                },
                limits: JointLimits::none(),
            },
            JointModel {
                kind: JointKind::Trunk,
                dofs: JointDofs::Ball,
                limits: JointLimits::none(),
            },
            JointModel {
                kind: JointKind::Shoulder,
                dofs: JointDofs::Ball,
                limits: limits(JointKind::Shoulder),
            },
            JointModel {
                kind: JointKind::Elbow,
                dofs: JointDofs::Ball,
                limits: limits(JointKind::Elbow),
            },
            JointModel {
                kind: JointKind::Wrist,
                dofs: JointDofs::Hinge {
                    axis_segment: flexion_axis,
                },
                limits: limits(JointKind::Wrist),
            },
        ];
        let skeleton = Skeleton {
            segments,
            joints,
            ground_pivot_world_m: Vector3::new(0.0, 0.53 * height, 0.0),
            gravity_world_m_s2: inkine_frames::world::gravity_world_m_s2(),
            held: None,
            root: super::RootMount::Pinned,
        };
        skeleton.validate()?;
        Ok(skeleton)
    }
}

impl Skeleton {
    /// The batting skeleton: [`Skeleton::pitcher`] with `bat` held in the hand of the
    /// batting (top-hand) side for the whole gesture ([`HeldMass::bat`]).
    ///
    /// # Errors
    /// As [`Skeleton::pitcher`].
    pub fn batter(
        anthro: &Anthropometrics,
        table: BodyTable,
        placement: &SessionPlacement,
        bat: &BatModel,
    ) -> Result<Self, SkeletonError> {
        let mut s = Self::pitcher(anthro, table, placement)?;
        let hand = s
            .index_of(SegmentKind::Hand)
            .ok_or(SkeletonError::Chain("no hand"))?;
        s.held = Some(HeldMass::bat(
            bat,
            hand,
            s.segments[hand].length_m,
            anthro.handedness,
        ));
        s.validate()?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pitcher_is_a_valid_chain_with_table_masses() {
        let a = Anthropometrics::default();
        let s = Skeleton::pitcher(&a, BodyTable::Winter, &SessionPlacement::default()).unwrap();
        assert_eq!(s.len(), 5);
        let hand = &s.segments[4];
        assert!((hand.mass_kg - 0.006 * 90.0).abs() < 1e-12);
        // The right shoulder is on the athlete's right (−x).
        assert!(s.segments[1].distal_joint_m.x < 0.0);
    }

    #[test]
    fn impossible_anthropometrics_are_refused() {
        let a = Anthropometrics {
            height_m: f64::NAN,
            ..Anthropometrics::default()
        };
        assert!(matches!(
            Skeleton::pitcher(&a, BodyTable::DeLeva, &SessionPlacement::default()),
            Err(SkeletonError::Anthropometric {
                name: "height_m",
                ..
            })
        ));
    }

    #[test]
    fn chest_inertia_is_positive_definite() {
        let s = Skeleton::pitcher(
            &Anthropometrics::default(),
            BodyTable::DeLeva,
            &SessionPlacement::default(),
        )
        .unwrap();
        assert!(
            s.segments[1]
                .inertia_com_kg_m2
                .symmetric_eigenvalues()
                .iter()
                .all(|&e| e > 0.0)
        );
        assert!(s.segments[1].com_m.y > 0.0 && s.segments[1].com_m.y < s.segments[1].length_m);
    }
}
