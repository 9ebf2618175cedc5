//! Body-segment parameter tables: mass fraction, centre of mass and radii of gyration
//! per segment, as published. Fusion keeps its own copy on purpose (the simulator that
//! judges it keeps another).
//!
//! Sources: Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed. 2009,
//! Table 4.1 (Dempster's data), as transcribed in BMClab/BMC `BSP_DempsterWinter.txt`;
//! de Leva, J. Biomech. 29:1223 (1996), Table 4 (adjusted Zatsiorsky–Seluyanov), as in
//! BMClab/BMC `BSP_ZdeLeva.txt`. Winter gives one radius of gyration per arm segment
//! (used here for both transverse axes), none for the long axis (taken as Winter's value
//! times de Leva's long/transverse ratio) and none for the trunk (de Leva's used).

use super::{SegmentKind, Sex};

/// Which published table the mass properties come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BodyTable {
    /// Winter 2009, Table 4.1.
    Winter,
    /// de Leva 1996, Table 4.
    #[default]
    DeLeva,
}

/// One segment's parameters as fractions of body mass and of segment length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableRow {
    /// Segment mass / body mass.
    pub mass_fraction: f64,
    /// CoM distance from the segment origin (proximal joint; lower end for the trunk
    /// parts) / length.
    pub com_fraction: f64,
    /// Radius of gyration about the mediolateral (flexion) axis, segment x / length
    /// (de Leva "sagittal").
    pub r_x: f64,
    /// Radius of gyration about the long axis, segment y / length.
    pub r_y: f64,
    /// Radius of gyration about the antero-posterior axis, segment z / length
    /// (de Leva "transverse").
    pub r_z: f64,
}

const fn row(mass_fraction: f64, com_fraction: f64, r_x: f64, r_y: f64, r_z: f64) -> TableRow {
    TableRow {
        mass_fraction,
        com_fraction,
        r_x,
        r_y,
        r_z,
    }
}

/// de Leva's trunk parts (upper SUPR–XYPH, middle XYPH–OMPH, lower OMPH–MIDH), CoM
/// fractions from the *upper* end as published.
pub(crate) fn de_leva_trunk(sex: Sex) -> [TableRow; 3] {
    match sex {
        Sex::Male => [
            row(0.1596, 0.2999, 0.716, 0.659, 0.454),
            row(0.1633, 0.4502, 0.482, 0.468, 0.383),
            row(0.1117, 0.6115, 0.615, 0.587, 0.551),
        ],
        Sex::Female => [
            row(0.1545, 0.2077, 0.746, 0.718, 0.502),
            row(0.1465, 0.4512, 0.433, 0.415, 0.354),
            row(0.1247, 0.4920, 0.433, 0.444, 0.402),
        ],
    }
}

/// The row of an arm segment (upper arm, forearm, hand); `None` for the trunk segments
/// (built from de Leva's trunk parts) and the bat (not a body segment).
pub fn table_row(table: BodyTable, sex: Sex, segment: SegmentKind) -> Option<TableRow> {
    use SegmentKind::*;
    Some(match (table, sex, segment) {
        (BodyTable::Winter, _, UpperArm) => row(0.028, 0.436, 0.322, 0.322 * 15.8 / 26.9, 0.322),
        (BodyTable::Winter, _, Forearm) => row(0.016, 0.430, 0.303, 0.303 * 12.1 / 26.5, 0.303),
        (BodyTable::Winter, _, Hand) => row(0.006, 0.506, 0.297, 0.297 * 40.1 / 51.3, 0.297),
        (BodyTable::DeLeva, Sex::Male, UpperArm) => row(0.0271, 0.5772, 0.285, 0.158, 0.269),
        (BodyTable::DeLeva, Sex::Male, Forearm) => row(0.0162, 0.4574, 0.276, 0.121, 0.265),
        (BodyTable::DeLeva, Sex::Male, Hand) => row(0.0061, 0.7900, 0.628, 0.401, 0.513),
        (BodyTable::DeLeva, Sex::Female, UpperArm) => row(0.0255, 0.5754, 0.278, 0.148, 0.260),
        (BodyTable::DeLeva, Sex::Female, Forearm) => row(0.0138, 0.4559, 0.261, 0.094, 0.257),
        (BodyTable::DeLeva, Sex::Female, Hand) => row(0.0056, 0.7474, 0.531, 0.335, 0.454),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn winter_arm_fractions_are_the_published_ones() {
        let m = |s| table_row(BodyTable::Winter, Sex::Male, s).map(|r| r.mass_fraction);
        assert_eq!(m(SegmentKind::Hand), Some(0.006));
        assert_eq!(m(SegmentKind::Forearm), Some(0.016));
        assert_eq!(m(SegmentKind::UpperArm), Some(0.028));
        assert_eq!(m(SegmentKind::Chest), None);
    }

    #[test]
    fn de_leva_fractions_sum_to_a_plausible_upper_body() {
        let trunk: f64 = de_leva_trunk(Sex::Male)
            .iter()
            .map(|r| r.mass_fraction)
            .sum();
        assert!(
            (trunk - 0.4346).abs() < 1e-3,
            "de Leva's whole trunk is 43.46 %"
        );
    }
}
