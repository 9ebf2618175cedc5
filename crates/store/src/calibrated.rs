//! Calibrated samples (`CALIB_GESTURE_DATA`, `CALIB_LOW_GESTURE_DATA`): a
//! gesture's raw samples after the node's calibration, in SI units.

use crate::Store;
use crate::bulk::{Cell, SAMPLE_INDEX, insert_numbered_rows, with_parents_checked};
use crate::error::{Result, StoreError};
use crate::model::*;
use rusqlite::params;
use serde::{Deserialize, Serialize};

/// One calibrated sample, node frame, SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CalibSample {
    /// Base-station time, s.
    pub base_time_s: f64,
    /// Specific force, node frame, m/s².
    pub acc_m_s2: [f64; 3],
    /// Angular rate, node frame, rad/s.
    pub gyro_rad_s: [f64; 3],
    /// Per-axis provenance bits (calibrated high table only; 0 in the low one).
    pub flags: u32,
}

/// Which calibrated table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibTable {
    /// `CALIB_GESTURE_DATA`: the merged 1 kHz stream.
    Stream,
    /// `CALIB_LOW_GESTURE_DATA`: the low-range records alone.
    Low,
}

impl CalibTable {
    fn name(self) -> &'static str {
        match self {
            Self::Stream => "CALIB_GESTURE_DATA",
            Self::Low => "CALIB_LOW_GESTURE_DATA",
        }
    }
}

/// The columns both calibrated tables share, after the sample index that
/// numbers a gesture-node's rows.
const COLUMNS: &str = "BASE_TIME_S, ACC_X_M_S2, ACC_Y_M_S2, ACC_Z_M_S2, \
    GYRO_X_RAD_S, GYRO_Y_RAD_S, GYRO_Z_RAD_S";

/// The columns every row of a gesture-node shares.
const OWNER_COLUMNS: &str = "PLAYER_GESTURES_SEQ_ID, NODE_ID";

impl Store {
    /// Replaces a node's calibrated samples of a gesture (both tables), in
    /// one transaction.
    pub fn replace_calibrated(
        &mut self,
        gesture: GestureId,
        node: u8,
        stream: &[CalibSample],
        low: &[CalibSample],
    ) -> Result<()> {
        for s in stream.iter().chain(low) {
            if !(s.base_time_s.is_finite()
                && s.acc_m_s2
                    .iter()
                    .chain(&s.gyro_rad_s)
                    .all(|v| v.is_finite()))
            {
                return Err(StoreError::Invalid {
                    field: "calibrated sample",
                    value: format!("{s:?}"),
                    why: "finite values",
                });
            }
        }
        // the parents of every row, checked once rather than per row
        self.gesture(gesture)?;
        crate::nodes::require_node(&self.conn, node)?;
        with_parents_checked(self, |store| {
            store.write_calibrated(gesture, node, stream, low)
        })
    }

    /// [`Store::replace_calibrated`]'s transaction, its parents checked.
    fn write_calibrated(
        &mut self,
        gesture: GestureId,
        node: u8,
        stream: &[CalibSample],
        low: &[CalibSample],
    ) -> Result<()> {
        // a savepoint: its own transaction, or part of a `Store::batch`
        let tx = self.savepoint()?;
        for (table, rows) in [(CalibTable::Stream, stream), (CalibTable::Low, low)] {
            let name = table.name();
            tx.execute(
                &format!("DELETE FROM {name} WHERE PLAYER_GESTURES_SEQ_ID = ?1 AND NODE_ID = ?2"),
                params![gesture.0, node],
            )?;
            let owner = [Cell::Int(gesture.0), Cell::Int(i64::from(node))];
            let owner = (OWNER_COLUMNS, &owner[..]);
            let row = |s: &CalibSample| {
                [
                    Cell::Real(s.base_time_s),
                    Cell::Real(s.acc_m_s2[0]),
                    Cell::Real(s.acc_m_s2[1]),
                    Cell::Real(s.acc_m_s2[2]),
                    Cell::Real(s.gyro_rad_s[0]),
                    Cell::Real(s.gyro_rad_s[1]),
                    Cell::Real(s.gyro_rad_s[2]),
                ]
            };
            if table == CalibTable::Stream {
                insert_numbered_rows(
                    &tx,
                    name,
                    owner,
                    SAMPLE_INDEX,
                    &format!("{COLUMNS}, FLAGS"),
                    rows.iter().map(|s| {
                        let mut all = [Cell::Int(i64::from(s.flags)); 8];
                        all[..7].copy_from_slice(&row(s));
                        all
                    }),
                )?;
            } else {
                insert_numbered_rows(
                    &tx,
                    name,
                    owner,
                    SAMPLE_INDEX,
                    COLUMNS,
                    rows.iter().map(row),
                )?;
            }
        }
        tx.commit()?;
        Ok(())
    }

    /// How many calibrated samples a node has in a gesture (what `fuse`
    /// checks before reading anything).
    pub fn calibrated_count(&self, gesture: GestureId, node: u8, table: CalibTable) -> Result<u64> {
        let name = table.name();
        let n: i64 = self
            .conn
            .prepare_cached(&format!(
                "SELECT count(*) FROM {name} WHERE PLAYER_GESTURES_SEQ_ID = ?1 AND NODE_ID = ?2"
            ))?
            .query_row(params![gesture.0, node], |r| r.get(0))?;
        Ok(n as u64)
    }

    /// A node's calibrated samples of a gesture, in order.
    pub fn calibrated(
        &self,
        gesture: GestureId,
        node: u8,
        table: CalibTable,
    ) -> Result<Vec<Stored<CalibSample>>> {
        let name = table.name();
        let flags = if table == CalibTable::Stream {
            "FLAGS"
        } else {
            "0"
        };
        let mut stmt = self.conn.prepare_cached(&format!(
            "SELECT SAMPLE_INDEX, BASE_TIME_S, ACC_X_M_S2, ACC_Y_M_S2, ACC_Z_M_S2, GYRO_X_RAD_S,
                GYRO_Y_RAD_S, GYRO_Z_RAD_S, {flags} FROM {name}
             WHERE PLAYER_GESTURES_SEQ_ID = ?1 AND NODE_ID = ?2 ORDER BY SAMPLE_INDEX"
        ))?;
        let rows = stmt.query_map(params![gesture.0, node], |r| {
            Ok(Stored {
                sample_index: r.get(0)?,
                base_time_s: r.get(1)?,
                sample: CalibSample {
                    base_time_s: r.get(1)?,
                    acc_m_s2: [r.get(2)?, r.get(3)?, r.get(4)?],
                    gyro_rad_s: [r.get(5)?, r.get(6)?, r.get(7)?],
                    flags: r.get(8)?,
                },
            })
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FramingParams, prepare_log_bytes};

    #[test]
    fn calibrated_rows_replace_and_read_back() {
        // a gesture needs an import: build the smallest marked log
        let sector = crate::test_support::marked_gesture_sector(40);
        let log = prepare_log_bytes("one.img", &sector, &FramingParams::default()).unwrap();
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
        let row = CalibSample {
            base_time_s: 0.1,
            acc_m_s2: [0.0, 9.81, 0.0],
            gyro_rad_s: [1.0, 2.0, 3.0],
            flags: 5,
        };
        s.replace_calibrated(g, 1, &[row, row], &[row]).unwrap();
        s.replace_calibrated(g, 1, &[row; 3], &[]).unwrap();
        let back = s.calibrated(g, 1, CalibTable::Stream).unwrap();
        assert_eq!(back.len(), 3);
        assert_eq!(back[2].sample, row);
        assert!(s.calibrated(g, 1, CalibTable::Low).unwrap().is_empty());
        let bad = CalibSample {
            acc_m_s2: [f64::NAN, 0.0, 0.0],
            ..row
        };
        assert!(s.replace_calibrated(g, 1, &[bad], &[]).is_err());
        assert_eq!(s.calibrated(g, 1, CalibTable::Stream).unwrap().len(), 3);
    }
}
