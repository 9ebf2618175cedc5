//! Segment poses of a fused gesture (`SEGMENT_POSE`): each segment's
//! orientation and the world positions of its two joint centres at every
//! fused sample, written by `inkine fuse` beside `GESTURE_PHYSICS` and read
//! by the exports that draw the skeleton (MCAP for Foxglove, OpenSim).
//!
//! Frames are the project's: world right-handed, y up, x to the athlete's
//! left, z forward; orientations are unit Hamilton quaternions, segment to
//! world, stored w, x, y, z.

use crate::Store;
use crate::bulk::{Cell, insert_rows, with_parents_checked};
use crate::error::{Result, StoreError};
use crate::model::GestureId;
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
        let tx = self.conn.transaction()?;
        tx.execute(
            "DELETE FROM SEGMENT_POSE WHERE PLAYER_GESTURES_SEQ_ID = ?1",
            [gesture.0],
        )?;
        for (i, s) in segments.iter().enumerate() {
            insert_rows(
                &tx,
                "SEGMENT_POSE",
                "PLAYER_GESTURES_SEQ_ID, SEGMENT_INDEX, SEGMENT, SAMPLE_INDEX, BASE_TIME_S, \
                 QUAT_W, QUAT_X, QUAT_Y, QUAT_Z, PROXIMAL_X_M, PROXIMAL_Y_M, PROXIMAL_Z_M, \
                 DISTAL_X_M, DISTAL_Y_M, DISTAL_Z_M",
                s.samples.iter().map(|p| {
                    let (q, a, b) = (p.orientation_wxyz, p.proximal_world_m, p.distal_world_m);
                    let r = Cell::Real;
                    [
                        Cell::Int(gesture.0),
                        Cell::Int(i as i64),
                        Cell::Text(&s.segment),
                        Cell::Int(i64::from(p.sample_index)),
                        r(p.base_time_s),
                        r(q[0]),
                        r(q[1]),
                        r(q[2]),
                        r(q[3]),
                        r(a[0]),
                        r(a[1]),
                        r(a[2]),
                        r(b[0]),
                        r(b[1]),
                        r(b[2]),
                    ]
                }),
            )?;
        }
        tx.commit()?;
        Ok(())
    }

    /// A fused gesture's segment poses, segments in chain order, samples in
    /// order; empty if the gesture was not fused (or fused before poses
    /// were stored: fuse it again).
    pub fn poses(&self, gesture: GestureId) -> Result<Vec<SegmentPoseSeries>> {
        self.gesture(gesture)?;
        let mut stmt = self.conn.prepare(
            "SELECT SEGMENT, SAMPLE_INDEX, BASE_TIME_S, QUAT_W, QUAT_X, QUAT_Y, QUAT_Z,
                PROXIMAL_X_M, PROXIMAL_Y_M, PROXIMAL_Z_M, DISTAL_X_M, DISTAL_Y_M, DISTAL_Z_M
             FROM SEGMENT_POSE WHERE PLAYER_GESTURES_SEQ_ID = ?1
             ORDER BY SEGMENT_INDEX, SAMPLE_INDEX",
        )?;
        let mut out: Vec<SegmentPoseSeries> = Vec::new();
        let mut rows = stmt.query([gesture.0])?;
        while let Some(r) = rows.next()? {
            let segment: String = r.get(0)?;
            let v = |i: usize| -> rusqlite::Result<[f64; 3]> {
                Ok([r.get(i)?, r.get(i + 1)?, r.get(i + 2)?])
            };
            let p = SegmentPose {
                sample_index: r.get(1)?,
                base_time_s: r.get(2)?,
                orientation_wxyz: [r.get(3)?, r.get(4)?, r.get(5)?, r.get(6)?],
                proximal_world_m: v(7)?,
                distal_world_m: v(10)?,
            };
            match out.last_mut() {
                Some(last) if last.segment == segment => last.samples.push(p),
                _ => out.push(SegmentPoseSeries {
                    segment,
                    samples: vec![p],
                }),
            }
        }
        Ok(out)
    }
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
        assert_eq!(rows, 14);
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
