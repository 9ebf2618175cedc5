//! Sensor nodes and their calibration (`NODE_DATA`, `NODE_OFFSET_DATA`).

use crate::Store;
use crate::error::{Result, StoreError};
use crate::model::*;
use rusqlite::{Connection, OptionalExtension, params};

/// Registers a node if it is not there yet (imports register the nodes they
/// meet, with the hardware revision the node logged).
pub(crate) fn ensure_node(conn: &Connection, id: u8, hw_rev: u32, notes: &str) -> Result<()> {
    conn.execute(
        "INSERT OR IGNORE INTO NODE_DATA (NODE_ID, HW_REV, NODE_NOTES) VALUES (?1, ?2, ?3)",
        params![id, hw_rev, notes],
    )?;
    Ok(())
}

pub(crate) fn require_node(conn: &Connection, id: u8) -> Result<()> {
    let found: Option<i64> = conn
        .query_row("SELECT 1 FROM NODE_DATA WHERE NODE_ID = ?1", [id], |r| {
            r.get(0)
        })
        .optional()?;
    found.map(|_| ()).ok_or(StoreError::NotFound {
        what: "node",
        id: i64::from(id),
    })
}

impl Store {
    /// Adds a node, or updates its hardware revision and notes.
    pub fn upsert_node(&mut self, id: u8, hw_rev: u32, notes: &str) -> Result<()> {
        self.conn.execute(
            "INSERT INTO NODE_DATA (NODE_ID, HW_REV, NODE_NOTES) VALUES (?1, ?2, ?3)
             ON CONFLICT (NODE_ID) DO UPDATE SET HW_REV = excluded.HW_REV,
                NODE_NOTES = excluded.NODE_NOTES",
            params![id, hw_rev, notes],
        )?;
        Ok(())
    }

    /// Every node, by id.
    pub fn nodes(&self) -> Result<Vec<Node>> {
        let mut stmt = self.conn.prepare(
            "SELECT NODE_ID, HW_REV, NODE_NOTES, CALIBRATED_AT FROM NODE_DATA ORDER BY NODE_ID",
        )?;
        let rows = stmt.query_map([], |r| {
            Ok(Node {
                id: r.get(0)?,
                hw_rev: r.get(1)?,
                notes: r.get(2)?,
                calibrated_at: r.get(3)?,
            })
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// Stores a node's calibration: a new immutable version
    /// (`CALIBRATION_VERSION`, with where it came from), and as the node's
    /// current one the per-channel slopes, offsets and sigmas and the whole
    /// model (any serde type; the calibration crate's) as JSON, in one
    /// transaction. Sessions that recorded an earlier version keep it.
    pub fn set_node_calibration<M: serde::Serialize>(
        &mut self,
        node: u8,
        channels: &[ChannelCalibration],
        model: &M,
        source: &crate::provenance::Source,
    ) -> Result<crate::provenance::CalibrationId> {
        let json =
            serde_json::to_string(model).map_err(|source| StoreError::Model { node, source })?;
        let tx = self.conn.transaction()?;
        require_node(&tx, node)?;
        tx.execute("DELETE FROM NODE_OFFSET_DATA WHERE NODE_ID = ?1", [node])?;
        {
            let mut stmt = tx.prepare(
                "INSERT INTO NODE_OFFSET_DATA (NODE_ID, SENSOR, AXIS, SLOPE_COUNTS_PER_SI,
                    OFFSET_COUNTS, OFFSET_SIGMA_COUNTS) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
            )?;
            for c in channels {
                if c.axis > 2 || !c.slope_counts_per_si.is_finite() || c.slope_counts_per_si == 0.0
                {
                    return Err(StoreError::Invalid {
                        field: "channel calibration",
                        value: format!(
                            "{} axis {} slope {}",
                            c.sensor, c.axis, c.slope_counts_per_si
                        ),
                        why: "axis 0..=2 and a finite non-zero slope",
                    });
                }
                stmt.execute(params![
                    node,
                    c.sensor.as_str(),
                    c.axis,
                    c.slope_counts_per_si,
                    c.offset_counts,
                    c.offset_sigma_counts
                ])?;
            }
        }
        tx.execute(
            "UPDATE NODE_DATA SET CALIB_MODEL_JSON = ?2,
                CALIBRATED_AT = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') WHERE NODE_ID = ?1",
            params![node, json],
        )?;
        let id = Store::add_calibration_version(&tx, node, &json, source)?;
        tx.commit()?;
        Ok(id)
    }

    /// A node's per-channel calibration (empty if never calibrated).
    pub fn node_channels(&self, node: u8) -> Result<Vec<ChannelCalibration>> {
        require_node(&self.conn, node)?;
        let mut stmt = self.conn.prepare(
            "SELECT SENSOR, AXIS, SLOPE_COUNTS_PER_SI, OFFSET_COUNTS, OFFSET_SIGMA_COUNTS
             FROM NODE_OFFSET_DATA WHERE NODE_ID = ?1 ORDER BY SENSOR, AXIS",
        )?;
        let rows = stmt.query_map([node], |r| {
            let sensor: String = r.get(0)?;
            Ok((sensor, r.get(1)?, r.get(2)?, r.get(3)?, r.get(4)?))
        })?;
        let mut out = Vec::new();
        for row in rows {
            let (sensor, axis, slope_counts_per_si, offset_counts, offset_sigma_counts) = row?;
            out.push(ChannelCalibration {
                sensor: sensor.parse()?,
                axis,
                slope_counts_per_si,
                offset_counts,
                offset_sigma_counts,
            });
        }
        Ok(out)
    }

    /// A node's stored calibration model, if it has one.
    pub fn node_model<M: serde::de::DeserializeOwned>(&self, node: u8) -> Result<Option<M>> {
        require_node(&self.conn, node)?;
        let json: Option<String> = self.conn.query_row(
            "SELECT CALIB_MODEL_JSON FROM NODE_DATA WHERE NODE_ID = ?1",
            [node],
            |r| r.get(0),
        )?;
        json.map(|j| serde_json::from_str(&j).map_err(|source| StoreError::Model { node, source }))
            .transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn src() -> crate::provenance::Source {
        crate::provenance::Source {
            how: "test".into(),
            files: Vec::new(),
        }
    }

    #[test]
    fn calibration_round_trips_and_replaces() {
        let mut s = Store::open_in_memory().unwrap();
        s.upsert_node(3, 2, "forearm spare").unwrap();
        let ch = ChannelCalibration {
            sensor: Sensor::GyroHigh,
            axis: 1,
            slope_counts_per_si: -2.9,
            offset_counts: 511.5,
            offset_sigma_counts: Some(0.4),
        };
        s.set_node_calibration(3, &[ch], &vec![1.0, 2.0], &src())
            .unwrap();
        s.set_node_calibration(
            3,
            &[ch, ChannelCalibration { axis: 2, ..ch }],
            &vec![3.0],
            &src(),
        )
        .unwrap();
        assert_eq!(s.node_channels(3).unwrap().len(), 2);
        assert_eq!(s.node_model::<Vec<f64>>(3).unwrap(), Some(vec![3.0]));
        assert!(s.nodes().unwrap()[0].calibrated_at.is_some());
        assert!(s.set_node_calibration(4, &[ch], &0, &src()).is_err());
        let bad = ChannelCalibration {
            slope_counts_per_si: 0.0,
            ..ch
        };
        assert!(
            s.set_node_calibration(3, &[bad], &vec![9.0], &src())
                .is_err()
        );
        // the failed update left the earlier calibration whole
        assert_eq!(s.node_model::<Vec<f64>>(3).unwrap(), Some(vec![3.0]));
    }
}
