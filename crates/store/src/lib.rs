//! The inkine database: everything from players and node calibrations to
//! framed raw samples and joint loads, in one SQLite file.
//!
//! - [`schema`]: the thesis' tables (chapter 3.2, Fig. A.5) in SI units and
//!   the migrations between schema versions;
//! - [`import`]: turning one SD log image into framed gestures, in one
//!   transaction per file, idempotent by the file's SHA-256;
//! - the typed query API ([`Store`]'s methods and the row types in
//!   [`model`]): callers never write SQL.
//!
//! A [`Store`] opens its file in WAL mode with foreign keys on, so readers
//! never block the importer and a killed import leaves the database as it
//! was before that file.

mod bulk;
pub mod calibrated;
pub mod error;
pub mod framing;
pub mod import;
pub mod model;
mod nodes;
pub mod physics;
mod players;
pub mod poses;
pub mod samples;
pub mod schema;
mod sessions;
#[cfg(test)]
mod test_support;

pub use calibrated::{CalibSample, CalibTable};
pub use error::{Result, StoreError};
pub use framing::FramingParams;
pub use import::{ImportOutcome, ImportSummary, PreparedLog, prepare_log, prepare_log_bytes};
pub use model::*;
pub use physics::{
    GestureStats, JointSample, JointSeries, Peak, PitchStats, SegmentPeakRow, SessionPitchSummary,
    Spread,
};
pub use poses::{SegmentPose, SegmentPoseSeries};
pub use samples::ImuRange;

use rusqlite::Connection;
use std::path::Path;

/// An open inkine database.
pub struct Store {
    conn: Connection,
}

impl Store {
    /// Opens (creating if needed) the database at `path` and migrates it to
    /// [`schema::SCHEMA_VERSION`].
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let conn = Connection::open(path.as_ref())?;
        // WAL: readers do not block the writer and a crash mid-transaction
        // leaves the main file untouched.
        conn.pragma_update(None, "journal_mode", "WAL")?;
        conn.pragma_update(None, "synchronous", "NORMAL")?;
        // a file's import is one transaction of up to millions of rows: a
        // 64 MiB page cache keeps it from spilling pages to the WAL early
        conn.pragma_update(None, "cache_size", -65536)?;
        // the statement journals of multi-row inserts stay in memory, and
        // reading a day's samples back maps the file instead of copying it
        conn.pragma_update(None, "temp_store", "MEMORY")?;
        conn.pragma_update(None, "mmap_size", 1_i64 << 30)?;
        Self::setup(conn, schema::SCHEMA_VERSION)
    }

    /// A private database in memory (tests, benches, one-shot tools).
    pub fn open_in_memory() -> Result<Self> {
        Self::setup(Connection::open_in_memory()?, schema::SCHEMA_VERSION)
    }

    fn setup(conn: Connection, target: u32) -> Result<Self> {
        conn.pragma_update(None, "foreign_keys", "ON")?;
        conn.busy_timeout(std::time::Duration::from_secs(10))?;
        let mut store = Self { conn };
        store.migrate(target)?;
        Ok(store)
    }

    /// The schema version of the open database.
    pub fn schema_version(&self) -> Result<u32> {
        Ok(self
            .conn
            .pragma_query_value(None, "user_version", |r| r.get(0))?)
    }

    /// Runs every migration between the current version and `target`, each
    /// in its own transaction.
    fn migrate(&mut self, target: u32) -> Result<()> {
        let found = self.schema_version()?;
        if found > schema::SCHEMA_VERSION {
            return Err(StoreError::SchemaTooNew {
                found,
                supported: schema::SCHEMA_VERSION,
            });
        }
        for version in found..target {
            let tx = self.conn.transaction()?;
            tx.execute_batch(schema::MIGRATIONS[version as usize])?;
            tx.pragma_update(None, "user_version", version + 1)?;
            tx.commit()?;
        }
        Ok(())
    }

    /// Rows in each table, by table name: what `inkine stats` and the tests
    /// use to see that nothing was lost or added.
    pub fn table_counts(&self) -> Result<Vec<(String, u64)>> {
        let mut names: Vec<String> = self
            .conn
            .prepare("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")?
            .query_map([], |r| r.get(0))?
            .collect::<rusqlite::Result<_>>()?;
        names.retain(|n| !n.starts_with("sqlite_"));
        let mut out = Vec::with_capacity(names.len());
        for name in names {
            // table names come from sqlite_master, never from a caller
            let n: i64 =
                self.conn
                    .query_row(&format!("SELECT count(*) FROM \"{name}\""), [], |r| {
                        r.get(0)
                    })?;
            out.push((name, n as u64));
        }
        Ok(out)
    }
}

impl Store {
    /// Writes a whole table as CSV (header of column names, one line per
    /// row, NULL as an empty cell). The table must be one of the database's
    /// own (`sqlite_master`), so no caller text reaches the SQL.
    pub fn export_table_csv(&self, table: &str, out: &mut dyn std::io::Write) -> Result<u64> {
        let name = self
            .table_counts()?
            .into_iter()
            .map(|(n, _)| n)
            .find(|n| n.eq_ignore_ascii_case(table))
            .ok_or_else(|| StoreError::Invalid {
                field: "table",
                value: table.to_string(),
                why: "a table of the inkine schema",
            })?;
        let mut stmt = self.conn.prepare(&format!("SELECT * FROM \"{name}\""))?;
        let columns: Vec<String> = stmt.column_names().iter().map(|c| c.to_string()).collect();
        let io = |source| StoreError::Io {
            path: std::path::PathBuf::from(&name),
            source,
        };
        writeln!(out, "{}", columns.join(",")).map_err(io)?;
        let mut rows = stmt.query([])?;
        let mut n = 0;
        while let Some(row) = rows.next()? {
            let mut line = String::new();
            for i in 0..columns.len() {
                if i > 0 {
                    line.push(',');
                }
                use rusqlite::types::ValueRef;
                match row.get_ref(i)? {
                    ValueRef::Null => {}
                    ValueRef::Integer(v) => line.push_str(&v.to_string()),
                    ValueRef::Real(v) => line.push_str(&v.to_string()),
                    ValueRef::Text(t) => {
                        let t = String::from_utf8_lossy(t);
                        if t.contains([',', '"', '\n']) {
                            line.push('"');
                            line.push_str(&t.replace('"', "\"\""));
                            line.push('"');
                        } else {
                            line.push_str(&t);
                        }
                    }
                    ValueRef::Blob(b) => line.push_str(&format!("<{} bytes>", b.len())),
                }
            }
            writeln!(out, "{line}").map_err(io)?;
            n += 1;
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn migrations_are_stepwise_and_keep_data() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v1.db");
        {
            let conn = Connection::open(&path).unwrap();
            let store = Store::setup(conn, 1).unwrap();
            assert_eq!(store.schema_version().unwrap(), 1);
            store
                .conn
                .execute("INSERT INTO NODE_DATA (NODE_ID) VALUES (7)", [])
                .unwrap();
        }
        let store = Store::open(&path).unwrap();
        assert_eq!(store.schema_version().unwrap(), schema::SCHEMA_VERSION);
        let counts = store.table_counts().unwrap();
        assert!(counts.contains(&("NODE_DATA".to_string(), 1)));
        assert!(counts.iter().any(|(n, _)| n == "RAW_MAG_GESTURE_DATA"));
    }

    #[test]
    fn tables_export_as_csv_and_unknown_names_are_refused() {
        let store = Store::open_in_memory().unwrap();
        store
            .conn
            .execute(
                "INSERT INTO NODE_DATA (NODE_ID, NODE_NOTES) VALUES (3, 'left, \"spare\"')",
                [],
            )
            .unwrap();
        let mut out = Vec::new();
        assert_eq!(store.export_table_csv("node_data", &mut out).unwrap(), 1);
        let text = String::from_utf8(out).unwrap();
        assert_eq!(
            text,
            "NODE_ID,HW_REV,NODE_NOTES,CALIB_MODEL_JSON,CALIBRATED_AT\n3,1,\"left, \"\"spare\"\"\",,\n"
        );
        assert!(matches!(
            store.export_table_csv("NODE_DATA; DROP TABLE NODE_DATA", &mut Vec::new()),
            Err(StoreError::Invalid { .. })
        ));
    }

    #[test]
    fn a_newer_database_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("new.db");
        {
            let store = Store::open(&path).unwrap();
            store
                .conn
                .pragma_update(None, "user_version", schema::SCHEMA_VERSION + 1)
                .unwrap();
        }
        assert!(matches!(
            Store::open(&path),
            Err(StoreError::SchemaTooNew { .. })
        ));
    }

    #[test]
    fn every_thesis_table_exists() {
        let store = Store::open_in_memory().unwrap();
        let names: Vec<String> = store
            .table_counts()
            .unwrap()
            .into_iter()
            .map(|(n, _)| n)
            .collect();
        for t in [
            "PLAYER_INFO",
            "PLAYER_ANTHRO_DATA",
            "PLAYER_SESSIONS",
            "SESSION_DATA",
            "SESSION_METADATA",
            "SESSION_SEGMENT_METADATA",
            "PLAYER_GESTURES",
            "RAW_GESTURE_DATA",
            "RAW_LOW_GESTURE_DATA",
            "RAW_COMPASS_GESTURE_DATA",
            "CALIB_GESTURE_DATA",
            "CALIB_LOW_GESTURE_DATA",
            "SWING_METADATA",
            "SWING_SEGMENT_METADATA",
            "GESTURE_PHYSICS",
            "NODE_DATA",
            "NODE_OFFSET_DATA",
            "IMPORTED_FILE",
        ] {
            assert!(names.iter().any(|n| n == t), "{t} missing");
        }
    }
}
