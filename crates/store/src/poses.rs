//! Segment poses of a fused gesture (`SEGMENT_POSE`): each segment's
//! orientation and the world positions of its two joint centres at every
//! fused sample, written by `inkine fuse` beside `GESTURE_PHYSICS` and read
//! by the exports that draw the skeleton (MCAP for Foxglove, OpenSim). A
//! segment's series is one row, packed as [`crate::schema::POSE_RECORD_BYTES`]
//! describes.
//!
//! Frames are the project's: world right-handed, y up, x to the athlete's
//! left, z forward; orientations are unit Hamilton quaternions, segment to
//! world, stored w, x, y, z.

use crate::Store;
use crate::bulk::with_parents_checked;
use crate::error::{Result, StoreError};
use crate::model::GestureId;
use crate::schema::POSE_RECORD_BYTES;
use rusqlite::params;
use serde::{Deserialize, Serialize};

/// One segment at one fused sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentPose {
    /// Sample index in the fused window (the same as `GESTURE_PHYSICS`).
    pub sample_index: u32,
    /// Base-station time, s.
    pub base_time_s: f64,
    /// Segment-to-world orientation, unit quaternion w, x, y, z.
    pub orientation_wxyz: [f64; 4],
    /// The proximal joint centre (the segment frame's origin), world, m.
    pub proximal_world_m: [f64; 3],
    /// The distal joint centre, world, m.
    pub distal_world_m: [f64; 3],
}

/// One segment's poses over a fused gesture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentPoseSeries {
    /// The segment's name (`waist`, `chest`, `upper_arm`, `forearm`, `hand`).
    pub segment: String,
    /// Its poses, by sample.
    pub samples: Vec<SegmentPose>,
}

impl Store {
    /// Replaces the segment poses of `gesture` (segments in chain order,
    /// proximal first) in one transaction.
    pub fn replace_poses(
        &mut self,
        gesture: GestureId,
        segments: &[SegmentPoseSeries],
    ) -> Result<()> {
        self.gesture(gesture)?;
        for s in segments {
            if let Some(p) = s.samples.iter().find(|p| !pose_is_finite(p)) {
                return Err(StoreError::Invalid {
                    field: "segment pose",
                    value: format!("{} sample {}", s.segment, p.sample_index),
                    why: "finite numbers",
                });
            }
        }
        // the rows' one parent, the gesture, was checked above
        with_parents_checked(self, |store| store.write_poses(gesture, segments))
    }

    /// [`Store::replace_poses`]'s transaction, its parent checked.
    fn write_poses(&mut self, gesture: GestureId, segments: &[SegmentPoseSeries]) -> Result<()> {
        // a savepoint: its own transaction, or part of a `Store::batch`
        let tx = self.savepoint()?;
        tx.execute(
            "DELETE FROM SEGMENT_POSE WHERE PLAYER_GESTURES_SEQ_ID = ?1",
            [gesture.0],
        )?;
        let mut insert = tx.prepare(
            "INSERT INTO SEGMENT_POSE (PLAYER_GESTURES_SEQ_ID, SEGMENT_INDEX, SEGMENT, SAMPLES, POSES)
             VALUES (?1, ?2, ?3, ?4, ?5)",
        )?;
        for (i, s) in segments.iter().enumerate() {
            insert.execute(params![
                gesture.0,
                i as i64,
                s.segment,
                s.samples.len() as i64,
                pack(&s.samples),
            ])?;
        }
        drop(insert);
        tx.commit()?;
        Ok(())
    }

    /// A fused gesture's segment poses, segments in chain order, samples in
    /// order; empty if the gesture was not fused (or fused before poses
    /// were stored: fuse it again).
    pub fn poses(&self, gesture: GestureId) -> Result<Vec<SegmentPoseSeries>> {
        self.gesture(gesture)?;
        let mut stmt = self.conn.prepare(
            "SELECT SEGMENT, POSES FROM SEGMENT_POSE WHERE PLAYER_GESTURES_SEQ_ID = ?1
             ORDER BY SEGMENT_INDEX",
        )?;
        let mut out = Vec::new();
        let mut rows = stmt.query([gesture.0])?;
        while let Some(r) = rows.next()? {
            let segment: String = r.get(0)?;
            let packed: Vec<u8> = r.get(1)?;
            let samples = unpack(&packed).ok_or_else(|| StoreError::Invalid {
                field: "SEGMENT_POSE.POSES",
                value: format!("gesture {} {segment}", gesture.0),
                why: "whole pose records",
            })?;
            out.push(SegmentPoseSeries { segment, samples });
        }
        Ok(out)
    }
}

/// A series as `SEGMENT_POSE.POSES` packs it.
fn pack(samples: &[SegmentPose]) -> Vec<u8> {
    let mut out = Vec::with_capacity(samples.len() * POSE_RECORD_BYTES);
    for p in samples {
        out.extend_from_slice(&p.sample_index.to_le_bytes());
        let values = std::iter::once(&p.base_time_s)
            .chain(&p.orientation_wxyz)
            .chain(&p.proximal_world_m)
            .chain(&p.distal_world_m);
        for v in values {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// [`pack`]'s inverse; `None` unless `bytes` is whole records.
fn unpack(bytes: &[u8]) -> Option<Vec<SegmentPose>> {
    if !bytes.len().is_multiple_of(POSE_RECORD_BYTES) {
        return None;
    }
    let records = bytes.chunks_exact(POSE_RECORD_BYTES).map(|r| {
        let (index, values) = r.split_at(4);
        let mut v = [0.0; 11];
        for (x, b) in v.iter_mut().zip(values.chunks_exact(8)) {
            *x = f64::from_le_bytes(b.try_into().unwrap_or_default());
        }
        SegmentPose {
            sample_index: u32::from_le_bytes(index.try_into().unwrap_or_default()),
            base_time_s: v[0],
            orientation_wxyz: [v[1], v[2], v[3], v[4]],
            proximal_world_m: [v[5], v[6], v[7]],
            distal_world_m: [v[8], v[9], v[10]],
        }
    });
    Some(records.collect())
}

fn pose_is_finite(p: &SegmentPose) -> bool {
    p.base_time_s.is_finite()
        && p.orientation_wxyz.iter().all(|x| x.is_finite())
        && p.proximal_world_m.iter().all(|x| x.is_finite())
        && p.distal_world_m.iter().all(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FramingParams, GestureType, NewSession, NodePlacement, PlayerType};

    fn one_gesture() -> (Store, GestureId) {
        let sector = crate::test_support::marked_gesture_sector(20);
        let log = crate::prepare_log_bytes("one.img", &sector, &FramingParams::default()).unwrap();
        let mut s = Store::open_in_memory().unwrap();
        let player = s.add_player(&crate::players::tests::pitcher()).unwrap();
        let session = s
            .add_session(&NewSession {
                player,
                date: "2026-12-14".into(),
                name: "t".into(),
                player_type: PlayerType::Pitcher,
                placement: NodePlacement::default(),
            })
            .unwrap();
        s.commit_log(session, &log, GestureType::Pitch, &mut |_| {})
            .unwrap();
        let g = s.gestures(session).unwrap()[0].id;
        (s, g)
    }

    fn series(name: &str, n: u32, lift_m: f64) -> SegmentPoseSeries {
        let half = std::f64::consts::FRAC_1_SQRT_2;
        SegmentPoseSeries {
            segment: name.into(),
            samples: (0..n)
                .map(|k| SegmentPose {
                    sample_index: k,
                    base_time_s: 10.0 + 0.001 * f64::from(k),
                    orientation_wxyz: [half, 0.0, half, 0.0],
                    proximal_world_m: [0.0, lift_m, 0.001 * f64::from(k)],
                    distal_world_m: [0.0, lift_m + 0.3, 0.001 * f64::from(k)],
                })
                .collect(),
        }
    }

    #[test]
    fn poses_replace_and_read_back_in_chain_order() {
        let (mut s, g) = one_gesture();
        assert!(s.poses(g).unwrap().is_empty());
        // "waist" sorts after "hand" by name: the chain order must survive
        let first = vec![series("waist", 5, 1.0), series("hand", 5, 1.4)];
        s.replace_poses(g, &first).unwrap();
        let second = vec![series("waist", 7, 0.9), series("hand", 7, 1.5)];
        s.replace_poses(g, &second).unwrap();
        assert_eq!(s.poses(g).unwrap(), second);
        let rows = s
            .table_counts()
            .unwrap()
            .into_iter()
            .find(|(n, _)| n == "SEGMENT_POSE")
            .unwrap()
            .1;
        // one row per segment
        assert_eq!(rows, 2);
    }

    proptest::proptest! {
        #[test]
        fn packed_poses_round_trip_exactly(
            raw in proptest::collection::vec((proptest::num::u32::ANY, proptest::array::uniform11(proptest::num::f64::ANY)), 0..40),
        ) {
            let samples: Vec<SegmentPose> = raw
                .iter()
                .map(|(i, v)| SegmentPose {
                    sample_index: *i,
                    base_time_s: v[0],
                    orientation_wxyz: [v[1], v[2], v[3], v[4]],
                    proximal_world_m: [v[5], v[6], v[7]],
                    distal_world_m: [v[8], v[9], v[10]],
                })
                .collect();
            let packed = pack(&samples);
            proptest::prop_assert_eq!(packed.len(), samples.len() * POSE_RECORD_BYTES);
            let back = unpack(&packed).unwrap();
            // bit for bit, NaN payloads included
            let bits = |s: &[SegmentPose]| -> Vec<u64> {
                s.iter()
                    .flat_map(|p| {
                        std::iter::once(u64::from(p.sample_index))
                            .chain(std::iter::once(p.base_time_s.to_bits()))
                            .chain(p.orientation_wxyz.iter().map(|x| x.to_bits()))
                            .chain(p.proximal_world_m.iter().map(|x| x.to_bits()))
                            .chain(p.distal_world_m.iter().map(|x| x.to_bits()))
                    })
                    .collect()
            };
            proptest::prop_assert_eq!(bits(&back), bits(&samples));
            if !packed.is_empty() {
                proptest::prop_assert!(unpack(&packed[1..]).is_none());
            }
        }
    }

    #[test]
    fn bad_poses_and_unknown_gestures_are_refused() {
        let (mut s, g) = one_gesture();
        let mut bad = series("hand", 3, 1.0);
        bad.samples[1].orientation_wxyz[2] = f64::NAN;
        assert!(matches!(
            s.replace_poses(g, &[bad]),
            Err(StoreError::Invalid { .. })
        ));
        assert!(s.poses(g).unwrap().is_empty());
        assert!(s.replace_poses(GestureId(999), &[]).is_err());
        assert!(s.poses(GestureId(999)).is_err());
    }
}
