//! Provenance: the immutable versions of a node's calibration and mounting
//! (`CALIBRATION_VERSION`, `MOUNTING_VERSION`), which of them a session uses
//! (`SESSION_INPUT`), the runs that made each stored result (`RUN`), and the
//! plausibility flags of results and inputs (`QUALITY_FLAG`).
//!
//! A version is written once and never changed (the schema's triggers refuse
//! it), so a session that records its versions can be re-processed at any
//! later time, after its nodes were recalibrated or re-taped for another
//! session, and give back its own numbers.

use crate::Store;
use crate::error::{Result, StoreError};
use crate::model::{GestureId, SessionId};
use rusqlite::{OptionalExtension, params};
use serde::{Deserialize, Serialize};

crate::model::id_type!(
    /// `CALIBRATION_VERSION.CALIBRATION_ID`.
    CalibrationId
);
crate::model::id_type!(
    /// `MOUNTING_VERSION.MOUNTING_ID`.
    MountingId
);
crate::model::id_type!(
    /// `RUN.RUN_ID`.
    RunId
);

/// A file an input was made from, and its SHA-256.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SourceFile {
    /// The file as given.
    pub file: String,
    /// SHA-256 of its bytes, hex.
    pub sha256: String,
}

/// Where a calibration or mounting came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Source {
    /// How it was made (`rig`, `model file`, `alignment pose`, ...).
    pub how: String,
    /// The files it was made from.
    pub files: Vec<SourceFile>,
}

/// One stored calibration version, its model still serialized.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationVersion {
    /// Its id.
    pub id: CalibrationId,
    /// The node.
    pub node: u8,
    /// When it was stored, UTC, ISO 8601.
    pub created_at: String,
    /// Where it came from.
    pub source: Source,
}

/// One stored mounting version.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MountingVersion {
    /// Its id.
    pub id: MountingId,
    /// The node.
    pub node: u8,
    /// The session it was measured for, if any.
    pub session: Option<SessionId>,
    /// When it was stored, UTC, ISO 8601.
    pub created_at: String,
    /// Where it came from.
    pub source: Source,
}

/// The versions a session uses for one node (`None`: not recorded yet).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SessionInput {
    /// The node.
    pub node: u8,
    /// Its calibration.
    pub calibration: Option<CalibrationId>,
    /// Its mounting (`None`: the calibration's own).
    pub mounting: Option<MountingId>,
}

/// What a run was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NewRun {
    /// The session.
    pub session: SessionId,
    /// `calibrate`, `fuse` or `process`.
    pub kind: String,
    /// The fusion mode, for a run that fused.
    pub mode: Option<String>,
    /// The settings, as text.
    pub settings: String,
    /// The software that ran, name and version.
    pub software_version: String,
    /// The inputs used, per node.
    pub inputs: Vec<RunInput>,
}

/// One node's inputs of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunInput {
    /// The node.
    pub node: u8,
    /// Its calibration version.
    pub calibration: CalibrationId,
    /// Its mounting version (`None`: the calibration's own).
    pub mounting: Option<MountingId>,
}

/// A stored run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    /// Its id.
    pub id: RunId,
    /// When it started, UTC.
    pub started_at: String,
    /// Whether what made its results is known (`false`: results stored
    /// before schema v9).
    pub known: bool,
    /// What it was; `inputs` empty when unknown.
    pub run: NewRun,
}

/// How bad a flag is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlagSeverity {
    /// Unusual, possible: look at it.
    Notice,
    /// Beyond what a body or a correct setup can give: the inputs
    /// (calibration, mounting, node placement) must be wrong.
    InputsWrong,
}

impl FlagSeverity {
    /// The stored text.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Notice => "notice",
            Self::InputsWrong => "inputs_wrong",
        }
    }
}

/// What a session's flag is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlagScope {
    /// A fused gesture's numbers.
    Gesture,
    /// A node's measured mounting (`session align`).
    Mounting,
    /// A node's calibration: its fit and its age at the session.
    Calibration,
}

impl FlagScope {
    /// The stored text.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Gesture => "gesture",
            Self::Mounting => "mounting",
            Self::Calibration => "calibration",
        }
    }
}

/// A stored plausibility flag.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QualityFlag {
    /// The gesture it is about, if about one.
    pub gesture: Option<GestureId>,
    /// The node it is about, if about one.
    pub node: Option<u8>,
    /// The run that raised it, if a run did.
    pub run: Option<RunId>,
    /// Stable machine code.
    pub code: String,
    /// How bad.
    pub severity: FlagSeverity,
    /// The measured value, in the unit the message names.
    pub value: Option<f64>,
    /// The bound it crossed.
    pub bound: Option<f64>,
    /// What it means, for a person.
    pub message: String,
}

const NOW: &str = "strftime('%Y-%m-%dT%H:%M:%SZ', 'now')";

fn to_json<T: Serialize>(what: &'static str, v: &T) -> Result<String> {
    serde_json::to_string(v).map_err(|e| StoreError::Invalid {
        field: what,
        value: e.to_string(),
        why: "serializable",
    })
}

fn from_json<T: serde::de::DeserializeOwned>(what: &'static str, text: &str) -> Result<T> {
    serde_json::from_str(text).map_err(|e| StoreError::Invalid {
        field: what,
        value: e.to_string(),
        why: "the JSON this version of inkine stores",
    })
}

impl Store {
    /// Stores a new calibration version of `node` (any serde model: the
    /// calibration crate's). Its NODE_DATA row keeps the latest as well.
    pub(crate) fn add_calibration_version(
        tx: &rusqlite::Connection,
        node: u8,
        model_json: &str,
        source: &Source,
    ) -> Result<CalibrationId> {
        tx.execute(
            &format!(
                "INSERT INTO CALIBRATION_VERSION (NODE_ID, CREATED_AT, SOURCE, SOURCE_FILES, MODEL_JSON)
                 VALUES (?1, {NOW}, ?2, ?3, ?4)"
            ),
            params![
                node,
                source.how,
                to_json("calibration source files", &source.files)?,
                model_json
            ],
        )?;
        Ok(CalibrationId(tx.last_insert_rowid()))
    }

    /// The newest calibration version of `node`, if it has one.
    pub fn latest_calibration(&self, node: u8) -> Result<Option<CalibrationId>> {
        Ok(self
            .conn
            .query_row(
                "SELECT MAX(CALIBRATION_ID) FROM CALIBRATION_VERSION WHERE NODE_ID = ?1",
                [node],
                |r| r.get::<_, Option<i64>>(0),
            )?
            .map(CalibrationId))
    }

    /// A calibration version's record.
    pub fn calibration_version(&self, id: CalibrationId) -> Result<CalibrationVersion> {
        self.conn
            .query_row(
                "SELECT NODE_ID, CREATED_AT, SOURCE, SOURCE_FILES FROM CALIBRATION_VERSION
                 WHERE CALIBRATION_ID = ?1",
                [id.0],
                |r| {
                    Ok((
                        r.get::<_, u8>(0)?,
                        r.get::<_, String>(1)?,
                        r.get::<_, String>(2)?,
                        r.get::<_, String>(3)?,
                    ))
                },
            )
            .optional()?
            .ok_or(StoreError::NotFound {
                what: "calibration version",
                id: id.0,
            })
            .and_then(|(node, created_at, how, files)| {
                Ok(CalibrationVersion {
                    id,
                    node,
                    created_at,
                    source: Source {
                        how,
                        files: from_json("calibration source files", &files)?,
                    },
                })
            })
    }

    /// A calibration version's model.
    pub fn calibration_model<M: serde::de::DeserializeOwned>(
        &self,
        id: CalibrationId,
    ) -> Result<M> {
        let (node, json): (u8, String) = self
            .conn
            .query_row(
                "SELECT NODE_ID, MODEL_JSON FROM CALIBRATION_VERSION WHERE CALIBRATION_ID = ?1",
                [id.0],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .optional()?
            .ok_or(StoreError::NotFound {
                what: "calibration version",
                id: id.0,
            })?;
        serde_json::from_str(&json).map_err(|source| StoreError::Model { node, source })
    }

    /// Stores a mounting version of `node` (any serde value: the
    /// calibration crate's mounting), measured for `session` if given, with
    /// its quality as JSON.
    pub fn add_mounting<M: Serialize, Q: Serialize>(
        &mut self,
        node: u8,
        session: Option<SessionId>,
        mounting: &M,
        quality: Option<&Q>,
        source: &Source,
    ) -> Result<MountingId> {
        crate::nodes::require_node(&self.conn, node)?;
        let quality = quality
            .map(|q| to_json("mounting quality", q))
            .transpose()?;
        self.conn.execute(
            &format!(
                "INSERT INTO MOUNTING_VERSION (NODE_ID, SESSION_ID, CREATED_AT, SOURCE, SOURCE_FILES,
                    MOUNTING_JSON, QUALITY_JSON) VALUES (?1, ?2, {NOW}, ?3, ?4, ?5, ?6)"
            ),
            params![
                node,
                session.map(|s| s.0),
                source.how,
                to_json("mounting source files", &source.files)?,
                to_json("mounting", mounting)?,
                quality
            ],
        )?;
        Ok(MountingId(self.conn.last_insert_rowid()))
    }

    /// A mounting version's record.
    pub fn mounting_version(&self, id: MountingId) -> Result<MountingVersion> {
        self.conn
            .query_row(
                "SELECT NODE_ID, SESSION_ID, CREATED_AT, SOURCE, SOURCE_FILES FROM MOUNTING_VERSION
                 WHERE MOUNTING_ID = ?1",
                [id.0],
                |r| {
                    Ok((
                        r.get::<_, u8>(0)?,
                        r.get::<_, Option<i64>>(1)?,
                        r.get::<_, String>(2)?,
                        r.get::<_, String>(3)?,
                        r.get::<_, String>(4)?,
                    ))
                },
            )
            .optional()?
            .ok_or(StoreError::NotFound {
                what: "mounting version",
                id: id.0,
            })
            .and_then(|(node, session, created_at, how, files)| {
                Ok(MountingVersion {
                    id,
                    node,
                    session: session.map(SessionId),
                    created_at,
                    source: Source {
                        how,
                        files: from_json("mounting source files", &files)?,
                    },
                })
            })
    }

    /// A mounting version's value.
    pub fn mounting<M: serde::de::DeserializeOwned>(&self, id: MountingId) -> Result<M> {
        let json: String = self
            .conn
            .query_row(
                "SELECT MOUNTING_JSON FROM MOUNTING_VERSION WHERE MOUNTING_ID = ?1",
                [id.0],
                |r| r.get(0),
            )
            .optional()?
            .ok_or(StoreError::NotFound {
                what: "mounting version",
                id: id.0,
            })?;
        from_json("mounting", &json)
    }

    /// The versions `session` records, by node.
    pub fn session_inputs(&self, session: SessionId) -> Result<Vec<SessionInput>> {
        let mut stmt = self.conn.prepare(
            "SELECT NODE_ID, CALIBRATION_ID, MOUNTING_ID FROM SESSION_INPUT
             WHERE SESSION_ID = ?1 ORDER BY NODE_ID",
        )?;
        let rows = stmt.query_map([session.0], |r| {
            Ok(SessionInput {
                node: r.get(0)?,
                calibration: r.get::<_, Option<i64>>(1)?.map(CalibrationId),
                mounting: r.get::<_, Option<i64>>(2)?.map(MountingId),
            })
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// Records that `session` uses calibration `id` for its node.
    pub fn set_session_calibration(&mut self, session: SessionId, id: CalibrationId) -> Result<()> {
        let node = self.calibration_version(id)?.node;
        self.session(session)?;
        self.conn.execute(
            "INSERT INTO SESSION_INPUT (SESSION_ID, NODE_ID, CALIBRATION_ID) VALUES (?1, ?2, ?3)
             ON CONFLICT (SESSION_ID, NODE_ID) DO UPDATE SET CALIBRATION_ID = excluded.CALIBRATION_ID",
            params![session.0, node, id.0],
        )?;
        Ok(())
    }

    /// Records that `session` uses mounting `id` for its node.
    pub fn set_session_mounting(&mut self, session: SessionId, id: MountingId) -> Result<()> {
        let node = self.mounting_version(id)?.node;
        self.session(session)?;
        self.conn.execute(
            "INSERT INTO SESSION_INPUT (SESSION_ID, NODE_ID, MOUNTING_ID) VALUES (?1, ?2, ?3)
             ON CONFLICT (SESSION_ID, NODE_ID) DO UPDATE SET MOUNTING_ID = excluded.MOUNTING_ID",
            params![session.0, node, id.0],
        )?;
        Ok(())
    }

    /// Records a run and returns its id.
    pub fn add_run(&mut self, run: &NewRun) -> Result<RunId> {
        self.session(run.session)?;
        self.conn.execute(
            &format!(
                "INSERT INTO RUN (SESSION_ID, KIND, STARTED_AT, PROVENANCE, MODE, SETTINGS,
                    SOFTWARE_VERSION, INPUTS_JSON) VALUES (?1, ?2, {NOW}, 'recorded', ?3, ?4, ?5, ?6)"
            ),
            params![
                run.session.0,
                run.kind,
                run.mode,
                run.settings,
                run.software_version,
                to_json("run inputs", &run.inputs)?
            ],
        )?;
        Ok(RunId(self.conn.last_insert_rowid()))
    }

    /// A stored run.
    pub fn run(&self, id: RunId) -> Result<Run> {
        let row = self
            .conn
            .query_row(
                "SELECT SESSION_ID, KIND, STARTED_AT, PROVENANCE, MODE, SETTINGS, SOFTWARE_VERSION,
                    INPUTS_JSON FROM RUN WHERE RUN_ID = ?1",
                [id.0],
                |r| {
                    Ok((
                        r.get::<_, i64>(0)?,
                        r.get::<_, String>(1)?,
                        r.get::<_, String>(2)?,
                        r.get::<_, String>(3)?,
                        r.get::<_, Option<String>>(4)?,
                        r.get::<_, Option<String>>(5)?,
                        r.get::<_, Option<String>>(6)?,
                        r.get::<_, String>(7)?,
                    ))
                },
            )
            .optional()?
            .ok_or(StoreError::NotFound {
                what: "run",
                id: id.0,
            })?;
        let (session, kind, started_at, provenance, mode, settings, software, inputs) = row;
        Ok(Run {
            id,
            started_at,
            known: provenance == "recorded",
            run: NewRun {
                session: SessionId(session),
                kind,
                mode,
                settings: settings.unwrap_or_default(),
                software_version: software.unwrap_or_default(),
                inputs: from_json("run inputs", &inputs)?,
            },
        })
    }

    /// The runs whose results a session's gestures hold now, oldest first,
    /// with how many gestures each made.
    pub fn result_runs(&self, session: SessionId) -> Result<Vec<(Option<RunId>, u32)>> {
        let mut stmt = self.conn.prepare(
            "SELECT m.RUN_ID, COUNT(*) FROM SWING_METADATA m
             JOIN PLAYER_GESTURES g USING (PLAYER_GESTURES_SEQ_ID)
             WHERE g.PLAYER_SESSIONS_SEQ_ID = ?1 GROUP BY m.RUN_ID ORDER BY m.RUN_ID",
        )?;
        let rows = stmt.query_map([session.0], |r| {
            Ok((r.get::<_, Option<i64>>(0)?.map(RunId), r.get(1)?))
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// The run that made a gesture's stored results.
    pub fn gesture_run(&self, gesture: GestureId) -> Result<Option<RunId>> {
        Ok(self
            .conn
            .query_row(
                "SELECT RUN_ID FROM SWING_METADATA WHERE PLAYER_GESTURES_SEQ_ID = ?1",
                [gesture.0],
                |r| r.get::<_, Option<i64>>(0),
            )
            .optional()?
            .flatten()
            .map(RunId))
    }

    /// Names the run that made a gesture-node's calibrated rows.
    pub fn set_calibrated_run(&mut self, gesture: GestureId, node: u8, run: RunId) -> Result<()> {
        self.conn.execute(
            "UPDATE GESTURE_NODE SET CALIB_RUN_ID = ?3
             WHERE PLAYER_GESTURES_SEQ_ID = ?1 AND NODE_ID = ?2",
            params![gesture.0, node, run.0],
        )?;
        Ok(())
    }

    /// Replaces the flags of `gesture` (all of them, whatever run raised them).
    pub fn replace_gesture_flags(
        &mut self,
        session: SessionId,
        gesture: GestureId,
        flags: &[QualityFlag],
    ) -> Result<()> {
        let tx = self.savepoint()?;
        tx.execute(
            "DELETE FROM QUALITY_FLAG WHERE PLAYER_GESTURES_SEQ_ID = ?1",
            [gesture.0],
        )?;
        insert_flags(&tx, session, Some(gesture), FlagScope::Gesture, flags)?;
        tx.commit()?;
        Ok(())
    }

    /// Replaces the flags of `session` about its inputs of one kind.
    pub fn replace_session_flags(
        &mut self,
        session: SessionId,
        scope: FlagScope,
        flags: &[QualityFlag],
    ) -> Result<()> {
        let tx = self.savepoint()?;
        tx.execute(
            "DELETE FROM QUALITY_FLAG WHERE SESSION_ID = ?1 AND SCOPE = ?2",
            params![session.0, scope.as_str()],
        )?;
        insert_flags(&tx, session, None, scope, flags)?;
        tx.commit()?;
        Ok(())
    }

    /// Every flag of a session: its own, then its gestures', in gesture order.
    pub fn session_flags(&self, session: SessionId) -> Result<Vec<QualityFlag>> {
        let mut stmt = self.conn.prepare(
            "SELECT PLAYER_GESTURES_SEQ_ID, NODE_ID, RUN_ID, CODE, SEVERITY, VALUE, BOUND, MESSAGE
             FROM QUALITY_FLAG WHERE SESSION_ID = ?1
             ORDER BY PLAYER_GESTURES_SEQ_ID IS NOT NULL, PLAYER_GESTURES_SEQ_ID, FLAG_ID",
        )?;
        let rows = stmt.query_map([session.0], |r| {
            let severity: String = r.get(4)?;
            Ok(QualityFlag {
                gesture: r.get::<_, Option<i64>>(0)?.map(GestureId),
                node: r.get(1)?,
                run: r.get::<_, Option<i64>>(2)?.map(RunId),
                code: r.get(3)?,
                severity: if severity == "inputs_wrong" {
                    FlagSeverity::InputsWrong
                } else {
                    FlagSeverity::Notice
                },
                value: r.get(5)?,
                bound: r.get(6)?,
                message: r.get(7)?,
            })
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }
}

fn insert_flags(
    tx: &rusqlite::Connection,
    session: SessionId,
    gesture: Option<GestureId>,
    scope: FlagScope,
    flags: &[QualityFlag],
) -> Result<()> {
    let mut stmt = tx.prepare(
        "INSERT INTO QUALITY_FLAG (SESSION_ID, PLAYER_GESTURES_SEQ_ID, NODE_ID, RUN_ID, CODE,
            SEVERITY, VALUE, BOUND, MESSAGE, SCOPE)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
    )?;
    for f in flags {
        // a non-finite measured value is stored as NULL, its message says it
        let finite = |v: Option<f64>| v.filter(|x| x.is_finite());
        stmt.execute(params![
            session.0,
            gesture.map(|g| g.0),
            f.node,
            f.run.map(|r| r.0),
            f.code,
            f.severity.as_str(),
            finite(f.value),
            finite(f.bound),
            f.message,
            scope.as_str()
        ])?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::tests::one_gesture;

    fn source(how: &str) -> Source {
        Source {
            how: how.into(),
            files: vec![SourceFile {
                file: "rig.json".into(),
                sha256: "ab".repeat(32),
            }],
        }
    }

    #[test]
    fn versions_are_immutable_and_sessions_keep_theirs() {
        let (mut s, session, _gesture) = one_gesture();
        let node = 1;
        s.upsert_node(node, 1, "").unwrap();
        let a = s
            .set_node_calibration(node, &[], &serde_json::json!({"v": 1}), &source("rig"))
            .unwrap();
        let b = s
            .set_node_calibration(node, &[], &serde_json::json!({"v": 2}), &source("rig"))
            .unwrap();
        assert!(b > a);
        assert_eq!(s.latest_calibration(node).unwrap(), Some(b));
        s.set_session_calibration(session, a).unwrap();
        let m: serde_json::Value = s.calibration_model(a).unwrap();
        assert_eq!(m["v"], 1, "the session's version, not the latest");
        assert_eq!(s.calibration_version(a).unwrap().source, source("rig"));
        // the triggers refuse to change history
        let changed = s.conn.execute(
            "UPDATE CALIBRATION_VERSION SET MODEL_JSON = '{}' WHERE CALIBRATION_ID = ?1",
            [a.0],
        );
        assert!(changed.is_err());
        assert!(
            s.conn
                .execute("DELETE FROM CALIBRATION_VERSION", [])
                .is_err()
        );
        let mounting = s
            .add_mounting(
                node,
                Some(session),
                &serde_json::json!({"q": [1, 0, 0, 0]}),
                None::<&()>,
                &source("alignment pose"),
            )
            .unwrap();
        s.set_session_mounting(session, mounting).unwrap();
        let inputs = s.session_inputs(session).unwrap();
        assert_eq!(
            inputs,
            vec![SessionInput {
                node,
                calibration: Some(a),
                mounting: Some(mounting)
            }]
        );
    }

    #[test]
    fn runs_and_flags_round_trip() {
        let (mut s, session, gesture) = one_gesture();
        let run = NewRun {
            session,
            kind: "fuse".into(),
            mode: Some("direct".into()),
            settings: "defaults".into(),
            software_version: "inkine 0.1.0".into(),
            inputs: vec![RunInput {
                node: 1,
                calibration: CalibrationId(7),
                mounting: None,
            }],
        };
        let id = s.add_run(&run).unwrap();
        let back = s.run(id).unwrap();
        assert!(back.known);
        assert_eq!(back.run, run);
        let flag = QualityFlag {
            gesture: Some(gesture),
            node: None,
            run: Some(id),
            code: "max_er_implausible".into(),
            severity: FlagSeverity::InputsWrong,
            value: Some(630.0),
            bound: Some(f64::NAN),
            message: "max ER 630°".into(),
        };
        s.replace_gesture_flags(session, gesture, std::slice::from_ref(&flag))
            .unwrap();
        s.replace_gesture_flags(session, gesture, std::slice::from_ref(&flag))
            .unwrap();
        let flags = s.session_flags(session).unwrap();
        assert_eq!(flags.len(), 1, "replaced, not added");
        assert_eq!(flags[0].bound, None, "a NaN bound is stored as NULL");
        assert_eq!(flags[0].severity, FlagSeverity::InputsWrong);
    }
}
