//! The typed rows of the query API, in SI units. Every type serializes with
//! serde, so the command line prints them as JSON unchanged.

use crate::error::{Result, StoreError};
use serde::{Deserialize, Serialize};

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        #[serde(transparent)]
        pub struct $name(pub i64);

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                self.0.fmt(f)
            }
        }
    };
}

pub(crate) use id_type;

id_type!(
    /// `PLAYER_INFO.PLAYER_SEQ_ID`.
    PlayerId
);
id_type!(
    /// `PLAYER_SESSIONS.PLAYER_SESSIONS_SEQ_ID`.
    SessionId
);
id_type!(
    /// `PLAYER_GESTURES.PLAYER_GESTURES_SEQ_ID`.
    GestureId
);
id_type!(
    /// `IMPORTED_FILE.IMPORT_ID`.
    ImportId
);

macro_rules! text_enum {
    ($(#[$doc:meta])* $name:ident { $($(#[$vdoc:meta])* $variant:ident = $text:literal),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum $name {
            $($(#[$vdoc])* $variant),+
        }

        impl $name {
            /// The text stored in the database and accepted on the command line.
            pub const fn as_str(self) -> &'static str {
                match self { $(Self::$variant => $text),+ }
            }

            /// Every value.
            pub const ALL: &'static [Self] = &[$(Self::$variant),+];
        }

        impl std::str::FromStr for $name {
            type Err = StoreError;
            fn from_str(s: &str) -> Result<Self> {
                match s.to_ascii_lowercase().as_str() {
                    $($text => Ok(Self::$variant),)+
                    _ => Err(StoreError::Invalid {
                        field: stringify!($name),
                        value: s.to_string(),
                        why: concat!("one of:", $(" ", $text),+),
                    }),
                }
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

text_enum!(
    /// Pitcher or batter (`PLAYER_INFO.PLAYER_TYPE`).
    PlayerType { /** Throws. */ Pitcher = "pitcher", /** Hits. */ Batter = "batter" }
);
text_enum!(
    /// A side of the body.
    Hand { /** Left. */ Left = "left", /** Right. */ Right = "right" }
);
text_enum!(
    /// What a gesture is (`PLAYER_GESTURES.GESTURE_TYPE`).
    GestureType { /** A pitch. */ Pitch = "pitch", /** A bat swing. */ Swing = "swing", /** Anything else. */ Other = "other" }
);
text_enum!(
    /// The face of a segment a node is strapped to (`SESSION_DATA.FACE_*_NODE`), named
    /// in the anatomical position (palms forward: the back of the hand and the dorsal
    /// forearm are posterior); on the trunk, lateral is the throwing side.
    NodeFace { /** Front. */ Anterior = "anterior", /** Back. */ Posterior = "posterior", /** Away from the midline. */ Lateral = "lateral", /** Toward the midline. */ Medial = "medial" }
);
text_enum!(
    /// How a gesture's window was found.
    Framing { /** By the base station's new-gesture marker. */ Marker = "marker", /** From the motion itself. */ Auto = "auto" }
);
text_enum!(
    /// One of a node's four inertial sensors (`NODE_OFFSET_DATA.SENSOR`).
    Sensor {
        /** High-range accelerometer (±120 g). */ AccHigh = "acc_high",
        /** Low-range accelerometer (±6 g). */ AccLow = "acc_low",
        /** High-range gyroscope (±10000 °/s). */ GyroHigh = "gyro_high",
        /** Low-range gyroscope (±300 °/s). */ GyroLow = "gyro_low"
    }
);
text_enum!(
    /// A body segment a node sits on (`SESSION_SEGMENT_METADATA.SEGMENT`).
    Segment {
        /** Hand (node 1). */ Hand = "hand",
        /** Forearm (node 2). */ Forearm = "forearm",
        /** Upper arm (node 3). */ UpperArm = "upper_arm",
        /** Chest (node 4). */ Chest = "chest",
        /** Hip / waist (node 5). */ Hip = "hip"
    }
);

/// `PLAYER_ANTHRO_DATA`: the lengths that rebuild the player's arm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Anthropometrics {
    /// Elbow to wrist, m.
    pub forearm_length_m: f64,
    /// Shoulder to elbow, m.
    pub upper_arm_length_m: f64,
    /// Sternum to shoulder joint centre, m.
    pub sternum_to_shoulder_m: f64,
}

/// A player as entered (`PLAYER_INFO` plus its anthropometrics).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NewPlayer {
    /// First name.
    pub first_name: String,
    /// Last name.
    pub last_name: String,
    /// Jersey number.
    pub number: Option<u32>,
    /// Pitcher or batter.
    pub player_type: PlayerType,
    /// ISO date `YYYY-MM-DD`.
    pub date_of_birth: Option<String>,
    /// Age in years when entered.
    pub age_years: Option<f64>,
    /// Standing height, m.
    pub height_m: f64,
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Previous shoulder pain.
    pub prev_shoulder_pain: bool,
    /// Previous shoulder surgery.
    pub prev_shoulder_surgery: bool,
    /// Batting hand.
    pub batting_hand: Hand,
    /// Pitching (throwing) hand.
    pub pitching_hand: Hand,
    /// Segment lengths, if measured.
    pub anthropometrics: Option<Anthropometrics>,
}

/// A stored player.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Player {
    /// Its id.
    pub id: PlayerId,
    /// What was entered.
    #[serde(flatten)]
    pub info: NewPlayer,
}

fn check_range(field: &'static str, v: f64, lo: f64, hi: f64, why: &'static str) -> Result<()> {
    if v.is_finite() && v > lo && v < hi {
        Ok(())
    } else {
        Err(StoreError::Invalid {
            field,
            value: v.to_string(),
            why,
        })
    }
}

/// What [`check_iso_date`] says a date must be.
const ISO_DATE_FORM: &str = "an ISO 8601 calendar date YYYY-MM-DD, e.g. 2026-12-14";
/// What [`check_iso_date`] says of a date in the form that no calendar has.
const ISO_DATE_REAL: &str =
    "not a calendar date: YYYY-MM-DD needs a month 01-12 and a day that month has";

/// Year, month and day of an ISO 8601 calendar date in its extended form
/// (`YYYY-MM-DD`, proleptic Gregorian, years 0000–9999), or `None` for anything
/// else: another order or separator, a missing zero, a word, a 30 February.
pub fn parse_iso_date(text: &str) -> Option<(u16, u8, u8)> {
    let b = text.as_bytes();
    let form = b.len() == 10
        && b.iter().enumerate().all(|(i, &c)| match i {
            4 | 7 => c == b'-',
            _ => c.is_ascii_digit(),
        });
    if !form {
        return None;
    }
    // ASCII digits only, so the slices are on char boundaries and parse.
    let year: u16 = text[0..4].parse().ok()?;
    let month: u8 = text[5..7].parse().ok()?;
    let day: u8 = text[8..10].parse().ok()?;
    let leap = year.is_multiple_of(4) && (!year.is_multiple_of(100) || year.is_multiple_of(400));
    let days = match month {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        2 if leap => 29,
        2 => 28,
        _ => return None,
    };
    (1..=days).contains(&day).then_some((year, month, day))
}

/// Checks that `value` of `field` is an ISO 8601 calendar date ([`parse_iso_date`]);
/// the error names the value and the form expected. Every date the store writes goes
/// through it, so that dates sort and compare as text.
pub fn check_iso_date(field: &'static str, value: &str) -> Result<()> {
    if parse_iso_date(value).is_some() {
        return Ok(());
    }
    let form = value.len() == 10
        && value.bytes().enumerate().all(|(i, c)| match i {
            4 | 7 => c == b'-',
            _ => c.is_ascii_digit(),
        });
    Err(StoreError::Invalid {
        field,
        value: value.to_string(),
        why: if form { ISO_DATE_REAL } else { ISO_DATE_FORM },
    })
}

/// The earliest birth year accepted: no athlete measured was born before.
const MIN_BIRTH_YEAR: u16 = 1900;

/// Today's date (UTC) as (year, month, day), from the system clock: the
/// civil-from-days conversion of the days since 1970-01-01 (H. Hinnant's).
fn today_utc() -> (u16, u8, u8) {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let z = (secs / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = (doy - (153 * mp + 2) / 5 + 1) as u8;
    let month = if mp < 10 { mp + 3 } else { mp - 9 } as u8;
    let year = (yoe + era * 400 + i64::from(month <= 2)) as u16;
    (year, month, day)
}

/// Checks a birth date (already a calendar date) lies between 1900-01-01
/// and today: a date in the future or a century and more ago is a typo,
/// and would give an age the body model does not hold.
fn check_birth_date(dob: &str) -> Result<()> {
    let Some(date) = parse_iso_date(dob) else {
        return check_iso_date("date_of_birth", dob);
    };
    if date.0 < MIN_BIRTH_YEAR || date > today_utc() {
        return Err(StoreError::Invalid {
            field: "date_of_birth",
            value: dob.to_string(),
            why: "a birth date between 1900-01-01 and today",
        });
    }
    Ok(())
}

impl NewPlayer {
    /// Checks that the values can belong to a human body: what the database
    /// would refuse, said before it is asked, and the proportions between
    /// lengths that a CHECK cannot see.
    pub fn validate(&self) -> Result<()> {
        // a blank name cannot be told apart in a list of players
        for (field, name) in [
            ("first_name", &self.first_name),
            ("last_name", &self.last_name),
        ] {
            if name.trim().is_empty() {
                return Err(StoreError::Invalid {
                    field,
                    value: name.clone(),
                    why: "a player needs a first and a last name, not blank",
                });
            }
        }
        check_range("height_m", self.height_m, 0.5, 2.6, "between 0.5 and 2.6 m")?;
        check_range(
            "mass_kg",
            self.mass_kg,
            20.0,
            250.0,
            "between 20 and 250 kg",
        )?;
        if let Some(age) = self.age_years {
            check_range("age_years", age, 0.0, 120.0, "between 0 and 120 years")?;
        }
        if let Some(dob) = &self.date_of_birth {
            check_iso_date("date_of_birth", dob)?;
            check_birth_date(dob)?;
        }
        if let Some(a) = &self.anthropometrics {
            let h = self.height_m;
            // Winter's proportions: forearm ≈ 0.146 h, upper arm ≈ 0.186 h.
            check_range(
                "forearm_length_m",
                a.forearm_length_m,
                0.08 * h,
                0.25 * h,
                "between 8 % and 25 % of the height",
            )?;
            check_range(
                "upper_arm_length_m",
                a.upper_arm_length_m,
                0.10 * h,
                0.30 * h,
                "between 10 % and 30 % of the height",
            )?;
            check_range(
                "sternum_to_shoulder_m",
                a.sternum_to_shoulder_m,
                0.04 * h,
                0.20 * h,
                "between 4 % and 20 % of the height",
            )?;
        }
        Ok(())
    }
}

/// `SESSION_DATA`: where the nodes sat on the player in one session.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NodePlacement {
    /// Session comment.
    pub comment: String,
    /// Hand node (node 1).
    pub hand_node: Option<u8>,
    /// Forearm node (node 2).
    pub forearm_node: Option<u8>,
    /// Upper-arm node (node 3).
    pub upper_arm_node: Option<u8>,
    /// Chest node (node 4).
    pub chest_node: Option<u8>,
    /// Waist node (node 5).
    pub waist_node: Option<u8>,
    /// Distance from the shoulder end of the upper arm to its node, m.
    pub dist_upper_arm_to_node_m: Option<f64>,
    /// Distance from the elbow end of the forearm to its node, m.
    pub dist_forearm_to_node_m: Option<f64>,
    /// Distance from the wrist to the hand node, m.
    pub dist_wrist_to_node_m: Option<f64>,
    /// Distance from the chest node to the waist node, m.
    pub dist_chest_node_to_waist_node_m: Option<f64>,
    /// Bat length, m (batters).
    pub bat_length_m: Option<f64>,
    /// Distance from the sternum to the chest node, m.
    pub dist_sternum_to_node_m: Option<f64>,
    /// Distance from the bat tip to a bat node, m.
    pub dist_bat_tip_to_node_m: Option<f64>,
    /// How far the hand node's accelerometer sits off the hand's long axis, m (not in
    /// the thesis' table, which stores only distances along the segments).
    pub standoff_hand_node_m: Option<f64>,
    /// The forearm node's stand-off from the forearm's axis, m.
    pub standoff_forearm_node_m: Option<f64>,
    /// The upper-arm node's stand-off from the humerus' axis, m.
    pub standoff_upper_arm_node_m: Option<f64>,
    /// The chest node's stand-off from the trunk's axis, m.
    pub standoff_chest_node_m: Option<f64>,
    /// The waist node's stand-off from the trunk's axis, m.
    pub standoff_waist_node_m: Option<f64>,
    /// The face of the hand the hand node is on.
    pub face_hand_node: Option<NodeFace>,
    /// The face of the forearm its node is on.
    pub face_forearm_node: Option<NodeFace>,
    /// The face of the upper arm its node is on.
    pub face_upper_arm_node: Option<NodeFace>,
    /// The face of the chest its node is on.
    pub face_chest_node: Option<NodeFace>,
    /// The face of the waist its node is on (front or, usually, the lower back).
    pub face_waist_node: Option<NodeFace>,
}

impl NodePlacement {
    /// The nodes placed, by segment.
    pub fn nodes(&self) -> Vec<(Segment, u8)> {
        [
            (Segment::Hand, self.hand_node),
            (Segment::Forearm, self.forearm_node),
            (Segment::UpperArm, self.upper_arm_node),
            (Segment::Chest, self.chest_node),
            (Segment::Hip, self.waist_node),
        ]
        .into_iter()
        .filter_map(|(s, n)| n.map(|n| (s, n)))
        .collect()
    }

    /// Checks distances (finite, 0..3 m) and that no node sits on two segments.
    pub fn validate(&self) -> Result<()> {
        for (field, d) in [
            ("dist_upper_arm_to_node_m", self.dist_upper_arm_to_node_m),
            ("dist_forearm_to_node_m", self.dist_forearm_to_node_m),
            ("dist_wrist_to_node_m", self.dist_wrist_to_node_m),
            (
                "dist_chest_node_to_waist_node_m",
                self.dist_chest_node_to_waist_node_m,
            ),
            ("bat_length_m", self.bat_length_m),
            ("dist_sternum_to_node_m", self.dist_sternum_to_node_m),
            ("dist_bat_tip_to_node_m", self.dist_bat_tip_to_node_m),
            ("standoff_hand_node_m", self.standoff_hand_node_m),
            ("standoff_forearm_node_m", self.standoff_forearm_node_m),
            ("standoff_upper_arm_node_m", self.standoff_upper_arm_node_m),
            ("standoff_chest_node_m", self.standoff_chest_node_m),
            ("standoff_waist_node_m", self.standoff_waist_node_m),
        ] {
            if let Some(d) = d
                && !(d.is_finite() && (0.0..3.0).contains(&d))
            {
                return Err(StoreError::Invalid {
                    field,
                    value: d.to_string(),
                    why: "a distance between 0 and 3 m",
                });
            }
        }
        let nodes = self.nodes();
        for (i, (_, a)) in nodes.iter().enumerate() {
            if nodes[i + 1..].iter().any(|(_, b)| b == a) {
                return Err(StoreError::Invalid {
                    field: "node placement",
                    value: a.to_string(),
                    why: "a node can sit on one segment only",
                });
            }
        }
        Ok(())
    }
}

/// A session as entered (`PLAYER_SESSIONS` plus `SESSION_DATA`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NewSession {
    /// The player.
    pub player: PlayerId,
    /// ISO 8601 calendar date, YYYY-MM-DD ([`check_iso_date`]).
    pub date: String,
    /// A name to find it by.
    pub name: String,
    /// Pitcher or batter in this session.
    pub player_type: PlayerType,
    /// Node placement.
    pub placement: NodePlacement,
}

impl NewSession {
    /// Checks the date ([`check_iso_date`]), the name (not blank) and the placement
    /// ([`NodePlacement::validate`]).
    pub fn validate(&self) -> Result<()> {
        check_iso_date("date", &self.date)?;
        // the name is how a session is found again
        if self.name.trim().is_empty() {
            return Err(StoreError::Invalid {
                field: "name",
                value: self.name.clone(),
                why: "a session needs a name, not blank",
            });
        }
        self.placement.validate()
    }
}

/// A stored session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Session {
    /// Its id.
    pub id: SessionId,
    /// What was entered.
    #[serde(flatten)]
    pub info: NewSession,
}

/// `NODE_DATA`: one sensor node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Node {
    /// The id in its log blocks' headers.
    pub id: u8,
    /// Hardware revision.
    pub hw_rev: u32,
    /// Notes.
    pub notes: String,
    /// When it was last calibrated (ISO time), if ever.
    pub calibrated_at: Option<String>,
}

/// One row of `NODE_OFFSET_DATA`: counts = offset + slope × value_si.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChannelCalibration {
    /// Which sensor.
    pub sensor: Sensor,
    /// Axis 0, 1, 2 (x, y, z; for gyroscopes pitch, roll, yaw).
    pub axis: u8,
    /// ADC counts per m/s² or per rad/s (negative for a reversed axis).
    pub slope_counts_per_si: f64,
    /// ADC counts at zero.
    pub offset_counts: f64,
    /// Standard deviation of the offset between recalibrations, counts.
    pub offset_sigma_counts: Option<f64>,
}

/// `PLAYER_GESTURES`: one framed gesture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gesture {
    /// Its id.
    pub id: GestureId,
    /// Its session.
    pub session: SessionId,
    /// The marker's number (the base station's gesture counter).
    pub number: u32,
    /// Pitch, swing, ...
    pub gesture_type: GestureType,
    /// Name.
    pub name: String,
    /// The log file that framed it first.
    pub source_file_name: String,
    /// How it was framed.
    pub framing: Framing,
    /// Window start, base-station time, s.
    pub start_base_s: f64,
    /// Window end, base-station time, s.
    pub end_base_s: f64,
    /// The nodes with samples in it.
    pub nodes: Vec<u8>,
}

/// One raw high- or low-range sample (`RAW_GESTURE_DATA`,
/// `RAW_LOW_GESTURE_DATA`), channels as the ADC gave them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RawImuSample {
    /// Node time, ms, unwrapped.
    pub node_time_ms: u64,
    /// Gyroscope pitch, roll, yaw (node x, y, z), counts.
    pub gyro_counts: [u16; 3],
    /// Accelerometer x, y, z, counts.
    pub acc_counts: [u16; 3],
}

/// One raw compass sample (`RAW_COMPASS_GESTURE_DATA`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RawCompassSample {
    /// Node time, ms, unwrapped.
    pub node_time_ms: u64,
    /// Heading, 0.1°.
    pub heading_decideg: u16,
    /// Pitch, 0.1°.
    pub pitch_decideg: i16,
    /// Roll, 0.1°.
    pub roll_decideg: i16,
}

/// One raw magnetometer sample (`RAW_MAG_GESTURE_DATA`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RawMagSample {
    /// Node time, ms, unwrapped.
    pub node_time_ms: u64,
    /// Field in chip axes, counts.
    pub mag_counts: [i16; 3],
}

/// A stored sample with its place in the gesture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stored<T> {
    /// Index within the gesture, per node and table, from 0.
    pub sample_index: u32,
    /// Base-station time, s (node time if the node heard no beacon).
    pub base_time_s: f64,
    /// The sample.
    #[serde(flatten)]
    pub sample: T,
}

/// One `IMPORTED_FILE` row: a log file and what its import did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImportRecord {
    /// Its id.
    pub id: ImportId,
    /// The session it went into.
    pub session: SessionId,
    /// File name as given.
    pub file_name: String,
    /// SHA-256 of the file's bytes, hex.
    pub sha256: String,
    /// File size.
    pub bytes: u64,
    /// When (UTC, ISO).
    pub imported_at: String,
    /// Valid blocks.
    pub blocks_read: u64,
    /// Blocks whose records were lost.
    pub blocks_lost: u64,
    /// Records decoded.
    pub records_decoded: u64,
    /// Records the node reported lost.
    pub records_lost_on_node: u64,
    /// Whether every node's clock was aligned on beacons.
    pub clock_aligned: bool,
    /// Gestures framed in it.
    pub gestures_framed: u64,
    /// Sample rows stored.
    pub samples_stored: u64,
    /// Samples outside every gesture (not stored, as in the thesis).
    pub samples_outside_gestures: u64,
    /// The later import that replaced some of its samples (`import --replace`).
    pub replaced_by: Option<ImportId>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_dates_parse_to_their_fields() {
        assert_eq!(parse_iso_date("2026-12-14"), Some((2026, 12, 14)));
        assert_eq!(parse_iso_date("2026-01-01"), Some((2026, 1, 1)));
        assert_eq!(parse_iso_date("2026-12-31"), Some((2026, 12, 31)));
        assert_eq!(parse_iso_date("2026-04-30"), Some((2026, 4, 30)));
        // leap years: every 4th, not every 100th, every 400th
        assert_eq!(parse_iso_date("2024-02-29"), Some((2024, 2, 29)));
        assert_eq!(parse_iso_date("2000-02-29"), Some((2000, 2, 29)));
        assert_eq!(parse_iso_date("2026-02-28"), Some((2026, 2, 28)));
    }

    #[test]
    fn other_forms_and_impossible_dates_are_refused() {
        for text in [
            "14/12/2026",
            "12/14/2026",
            "yesterday",
            "",
            "2026-1-14",
            "2026-12-4",
            "26-12-14",
            "2026/12/14",
            "20261214",
            "2026-12-14T10:00",
            " 2026-12-14",
            "2026-12-14 ",
            "+2026-12-14",
            "2026-١٢-14",
        ] {
            assert_eq!(parse_iso_date(text), None, "{text:?}");
        }
        for text in [
            "2026-00-10",
            "2026-13-01",
            "2026-12-00",
            "2026-12-32",
            "2026-04-31",
            "2026-02-29",
            "1900-02-29",
            "2024-02-30",
        ] {
            assert_eq!(parse_iso_date(text), None, "{text:?}");
        }
    }

    #[test]
    fn the_error_names_the_value_and_the_form() {
        let e = check_iso_date("date", "14/12/2026")
            .unwrap_err()
            .to_string();
        assert!(e.contains("14/12/2026") && e.contains("YYYY-MM-DD"), "{e}");
        let e = check_iso_date("date", "2026-02-30")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("2026-02-30") && e.contains("not a calendar date"),
            "{e}"
        );
        assert!(check_iso_date("date", "2026-02-28").is_ok());
    }
}
