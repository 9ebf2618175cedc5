//! What a decoded card holds, said before it is imported: a session's recording
//! (gestures framed on the base station's markers) or a card that is not one, so
//! that `import` can refuse the bench-rig and alignment-pose images that sit beside
//! a session's cards (`inkine sim` writes them into the same folder).
//!
//! What tells them apart in their content is only that no gesture frames: the rig
//! recordings (static poses, turntable, drill, for `node calibrate --rig`) and the
//! alignment pose (for `session align`) are logged by the same firmware in the same
//! format with the same beacons, but the base station marks no gesture in them. How
//! long and how still the node was cannot tell them from a session's card: an
//! unmarked bullpen card is just as long and moves as much as a rig's drill run,
//! and an alignment pose is as still as the rest between two pitches. Which of the
//! two a gestureless card is comes from its file name alone (`nodeN-rig-*.img`,
//! `nodeN-align.img`, as `inkine sim` and the rig's step sheets name them): a hint
//! for the message, never the reason to refuse, which is the missing gesture.

use crate::import::PreparedLog;
use std::fmt;
use std::path::Path;

/// What kind of recording a card is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CardKind {
    /// At least one gesture frames: a session's recording.
    Session,
    /// No gesture, and named as a bench-rig recording (`*-rig-*`, `*-rig`).
    BenchRig,
    /// No gesture, and named as an alignment pose (`*-align*`).
    AlignmentPose,
    /// No gesture, and nothing in its name says what it is.
    NoGesture,
}

/// A card's [`CardKind`] with how long it recorded, for the message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CardClass {
    /// What it is.
    pub kind: CardKind,
    /// The longest node-time span of one node's records in it, s (0 without
    /// records).
    pub recorded_s: f64,
}

impl CardClass {
    /// Whether the card is a session's recording.
    pub fn is_session(&self) -> bool {
        self.kind == CardKind::Session
    }
}

impl fmt::Display for CardClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.kind {
            CardKind::Session => return write!(f, "a session recording"),
            CardKind::BenchRig => "a bench-rig recording by its name",
            CardKind::AlignmentPose => "an alignment-pose recording by its name",
            CardKind::NoGesture => "not a session recording",
        };
        write!(
            f,
            "{what}: no gesture marked in {:.1} s of recording",
            self.recorded_s
        )
    }
}

/// Classifies a decoded and framed card (see the module's notes for why the name
/// only names what the missing gestures already refuse).
pub fn classify(log: &PreparedLog) -> CardClass {
    let recorded_ms = log
        .account
        .nodes
        .values()
        .filter_map(|n| Some(n.last_time_ms?.saturating_sub(n.first_time_ms?)))
        .max()
        .unwrap_or(0);
    let kind = if !log.gestures.is_empty() {
        CardKind::Session
    } else {
        kind_by_name(&log.file_name)
    };
    CardClass {
        kind,
        recorded_s: recorded_ms as f64 * 1e-3,
    }
}

/// The cards of `logs` that are not a session's recording, with why, in order.
pub fn not_session_recordings(logs: &[PreparedLog]) -> Vec<(&str, CardClass)> {
    logs.iter()
        .map(|l| (l.file_name.as_str(), classify(l)))
        .filter(|(_, c)| !c.is_session())
        .collect()
}

/// What a gestureless card's file name says it is.
fn kind_by_name(file_name: &str) -> CardKind {
    let stem = Path::new(file_name)
        .file_stem()
        .map(|s| s.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let parts: Vec<&str> = stem.split(['-', '_', '.']).collect();
    if parts.contains(&"rig") {
        CardKind::BenchRig
    } else if parts.iter().any(|p| p.starts_with("align")) {
        CardKind::AlignmentPose
    } else {
        CardKind::NoGesture
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FramingParams;
    use crate::import::prepare_log_bytes;
    use crate::test_support::{marked_gesture_sector, unmarked_sector};

    fn class(name: &str, sector: &[u8]) -> CardClass {
        classify(&prepare_log_bytes(name, sector, &FramingParams::default()).unwrap())
    }

    #[test]
    fn a_card_with_a_gesture_is_a_session_whatever_its_name() {
        for name in ["node1-hand.img", "node1-rig-static.img", "node1-align.img"] {
            let c = class(name, &marked_gesture_sector(20));
            assert_eq!(c.kind, CardKind::Session, "{name}");
            assert!(c.is_session());
        }
    }

    #[test]
    fn a_card_without_a_gesture_is_refused_and_named_by_its_file() {
        let sector = unmarked_sector(41);
        for (name, kind) in [
            ("node1-rig-static.img", CardKind::BenchRig),
            ("cards/node3-rig-drill.img", CardKind::BenchRig),
            ("NODE2_RIG.IMG", CardKind::BenchRig),
            ("node1-align.img", CardKind::AlignmentPose),
            ("node4-alignment.img", CardKind::AlignmentPose),
            ("node1-hand.img", CardKind::NoGesture),
            ("bullpen-trigger.img", CardKind::NoGesture),
        ] {
            let c = class(name, &sector);
            assert_eq!(c.kind, kind, "{name}");
            assert!(!c.is_session());
            assert!(
                (c.recorded_s - 0.040).abs() < 1e-9,
                "{name}: {}",
                c.recorded_s
            );
        }
        let said = class("node1-rig-static.img", &sector).to_string();
        assert_eq!(
            said,
            "a bench-rig recording by its name: no gesture marked in 0.0 s of recording"
        );
    }

    #[test]
    fn only_the_cards_that_are_not_sessions_are_listed() {
        let p = FramingParams::default();
        let logs = vec![
            prepare_log_bytes("node1-hand.img", &marked_gesture_sector(20), &p).unwrap(),
            prepare_log_bytes("node1-align.img", &unmarked_sector(41), &p).unwrap(),
        ];
        let listed = not_session_recordings(&logs);
        assert_eq!(listed.len(), 1);
        assert_eq!(listed[0].0, "node1-align.img");
        assert_eq!(listed[0].1.kind, CardKind::AlignmentPose);
    }
}
