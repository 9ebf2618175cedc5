//! Gestures and their raw samples (`PLAYER_GESTURES`, `RAW_*_GESTURE_DATA`).

use crate::error::{Result, StoreError};
use crate::model::*;
use crate::{Store, sessions};
use rusqlite::{OptionalExtension, Row, params};

const SELECT: &str = "SELECT g.PLAYER_GESTURES_SEQ_ID, g.PLAYER_SESSIONS_SEQ_ID, g.GESTURE_NUMBER,
    g.GESTURE_TYPE, g.GESTURE_NAME, g.SOURCE_FILE_NAME, g.FRAMING, g.START_BASE_S, g.END_BASE_S,
    (SELECT group_concat(NODE_ID) FROM (SELECT NODE_ID FROM GESTURE_NODE n
        WHERE n.PLAYER_GESTURES_SEQ_ID = g.PLAYER_GESTURES_SEQ_ID ORDER BY NODE_ID))
    FROM PLAYER_GESTURES g";

fn text<T: std::str::FromStr>(r: &Row<'_>, i: usize) -> rusqlite::Result<T> {
    let s: String = r.get(i)?;
    s.parse().map_err(|_| {
        rusqlite::Error::FromSqlConversionFailure(i, rusqlite::types::Type::Text, s.into())
    })
}

fn gesture_from_row(r: &Row<'_>) -> rusqlite::Result<Gesture> {
    let nodes: Option<String> = r.get(9)?;
    Ok(Gesture {
        id: GestureId(r.get(0)?),
        session: SessionId(r.get(1)?),
        number: r.get(2)?,
        gesture_type: text(r, 3)?,
        name: r.get(4)?,
        source_file_name: r.get(5)?,
        framing: text(r, 6)?,
        start_base_s: r.get(7)?,
        end_base_s: r.get(8)?,
        nodes: nodes
            .unwrap_or_default()
            .split(',')
            .filter_map(|n| n.parse().ok())
            .collect(),
    })
}

/// The rows of gesture `?1`'s node `?2` in a raw sample table, in order.
/// The tables are keyed by import first (schema v8), so the import that
/// wrote them is looked up to seek to them.
pub(crate) const OF_GESTURE_NODE: &str = "WHERE IMPORT_ID = (SELECT IMPORT_ID FROM GESTURE_NODE
        WHERE PLAYER_GESTURES_SEQ_ID = ?1 AND NODE_ID = ?2)
    AND PLAYER_GESTURES_SEQ_ID = ?1 AND NODE_ID = ?2 ORDER BY SAMPLE_INDEX";

/// Which raw IMU table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImuRange {
    /// `RAW_GESTURE_DATA`.
    High,
    /// `RAW_LOW_GESTURE_DATA`.
    Low,
}

impl Store {
    /// The gestures of a session, by number.
    pub fn gestures(&self, session: SessionId) -> Result<Vec<Gesture>> {
        sessions::require_session(&self.conn, session)?;
        let mut stmt = self.conn.prepare(&format!(
            "{SELECT} WHERE g.PLAYER_SESSIONS_SEQ_ID = ?1 ORDER BY g.GESTURE_NUMBER"
        ))?;
        let rows = stmt.query_map([session.0], gesture_from_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// One gesture.
    pub fn gesture(&self, id: GestureId) -> Result<Gesture> {
        self.conn
            .query_row(
                &format!("{SELECT} WHERE g.PLAYER_GESTURES_SEQ_ID = ?1"),
                [id.0],
                gesture_from_row,
            )
            .optional()?
            .ok_or(StoreError::NotFound {
                what: "gesture",
                id: id.0,
            })
    }

    /// A node's raw IMU samples in a gesture, in order.
    pub fn raw_imu(
        &self,
        gesture: GestureId,
        node: u8,
        range: ImuRange,
    ) -> Result<Vec<Stored<RawImuSample>>> {
        let table = match range {
            ImuRange::High => "RAW_GESTURE_DATA",
            ImuRange::Low => "RAW_LOW_GESTURE_DATA",
        };
        let mut stmt = self.conn.prepare_cached(&format!(
            "SELECT SAMPLE_INDEX, BASE_TIME_S, NODE_TIME_MS, GYRO_PITCH_COUNTS, GYRO_ROLL_COUNTS,
                GYRO_YAW_COUNTS, ACC_X_COUNTS, ACC_Y_COUNTS, ACC_Z_COUNTS FROM {table}
             {OF_GESTURE_NODE}"
        ))?;
        let rows = stmt.query_map(params![gesture.0, node], |r| {
            Ok(Stored {
                sample_index: r.get(0)?,
                base_time_s: r.get(1)?,
                sample: RawImuSample {
                    node_time_ms: r.get::<_, i64>(2)? as u64,
                    gyro_counts: [r.get(3)?, r.get(4)?, r.get(5)?],
                    acc_counts: [r.get(6)?, r.get(7)?, r.get(8)?],
                },
            })
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// A node's raw compass samples in a gesture, in order, each with the
    /// thesis' sample number (the high-range sample it sits at).
    pub fn raw_compass(
        &self,
        gesture: GestureId,
        node: u8,
    ) -> Result<Vec<(u32, Stored<RawCompassSample>)>> {
        let mut stmt = self.conn.prepare_cached(&format!(
            "SELECT SAMPLE_INDEX, BASE_TIME_S, NODE_TIME_MS, HEADING_DECIDEG, PITCH_DECIDEG,
                ROLL_DECIDEG, SAMPLE_NUMBER FROM RAW_COMPASS_GESTURE_DATA {OF_GESTURE_NODE}"
        ))?;
        let rows = stmt.query_map(params![gesture.0, node], |r| {
            Ok((
                r.get(6)?,
                Stored {
                    sample_index: r.get(0)?,
                    base_time_s: r.get(1)?,
                    sample: RawCompassSample {
                        node_time_ms: r.get::<_, i64>(2)? as u64,
                        heading_decideg: r.get(3)?,
                        pitch_decideg: r.get(4)?,
                        roll_decideg: r.get(5)?,
                    },
                },
            ))
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// A node's raw magnetometer samples in a gesture, in order.
    pub fn raw_mag(&self, gesture: GestureId, node: u8) -> Result<Vec<Stored<RawMagSample>>> {
        let mut stmt = self.conn.prepare_cached(&format!(
            "SELECT SAMPLE_INDEX, BASE_TIME_S, NODE_TIME_MS, MAG_X_COUNTS, MAG_Y_COUNTS,
                MAG_Z_COUNTS FROM RAW_MAG_GESTURE_DATA {OF_GESTURE_NODE}"
        ))?;
        let rows = stmt.query_map(params![gesture.0, node], |r| {
            Ok(Stored {
                sample_index: r.get(0)?,
                base_time_s: r.get(1)?,
                sample: RawMagSample {
                    node_time_ms: r.get::<_, i64>(2)? as u64,
                    mag_counts: [r.get(3)?, r.get(4)?, r.get(5)?],
                },
            })
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }
}
