//! Sessions, their node placement and their imports (`PLAYER_SESSIONS`,
//! `SESSION_DATA`, `IMPORTED_FILE`).

use crate::error::{Result, StoreError};
use crate::model::*;
use crate::{Store, nodes};
use rusqlite::{Connection, OptionalExtension, Row, params};

pub(crate) fn require_session(conn: &Connection, id: SessionId) -> Result<()> {
    let found: Option<i64> = conn
        .query_row(
            "SELECT 1 FROM PLAYER_SESSIONS WHERE PLAYER_SESSIONS_SEQ_ID = ?1",
            [id.0],
            |r| r.get(0),
        )
        .optional()?;
    found.map(|_| ()).ok_or(StoreError::NotFound {
        what: "session",
        id: id.0,
    })
}

const SELECT: &str =
    "SELECT s.PLAYER_SESSIONS_SEQ_ID, s.PLAYER_SEQ_ID, s.SESSION_DATE, s.SESSION_NAME,
    d.PLAYER_TYPE, d.SESSION_COMMENT, d.HAND_NODE_ID, d.FOREARM_NODE_ID, d.UPPER_ARM_NODE_ID,
    d.CHEST_NODE_ID, d.WAIST_NODE_ID, d.DIST_UPPER_ARM_TO_NODE_M, d.DIST_FOREARM_TO_NODE_M,
    d.DIST_WRIST_TO_NODE_M, d.DIST_CHEST_NODE_TO_WAIST_NODE_M, d.BAT_LENGTH_M,
    d.DIST_STERNUM_TO_NODE_M, d.DIST_BAT_TIP_TO_NODE_M,
    d.STANDOFF_HAND_NODE_M, d.STANDOFF_FOREARM_NODE_M, d.STANDOFF_UPPER_ARM_NODE_M,
    d.STANDOFF_CHEST_NODE_M, d.STANDOFF_WAIST_NODE_M,
    d.FACE_HAND_NODE, d.FACE_FOREARM_NODE, d.FACE_UPPER_ARM_NODE, d.FACE_CHEST_NODE,
    d.FACE_WAIST_NODE
    FROM PLAYER_SESSIONS s JOIN SESSION_DATA d USING (PLAYER_SESSIONS_SEQ_ID)";

/// A node face column: NULL or one of [`NodeFace`]'s names.
fn face(r: &Row<'_>, i: usize) -> rusqlite::Result<Option<NodeFace>> {
    let text: Option<String> = r.get(i)?;
    text.map(|t| {
        t.parse().map_err(|_| {
            rusqlite::Error::FromSqlConversionFailure(i, rusqlite::types::Type::Text, t.into())
        })
    })
    .transpose()
}

fn session_from_row(r: &Row<'_>) -> rusqlite::Result<Session> {
    let player_type: String = r.get(4)?;
    Ok(Session {
        id: SessionId(r.get(0)?),
        info: NewSession {
            player: PlayerId(r.get(1)?),
            date: r.get(2)?,
            name: r.get(3)?,
            player_type: player_type.parse().map_err(|_| {
                rusqlite::Error::FromSqlConversionFailure(
                    4,
                    rusqlite::types::Type::Text,
                    player_type.into(),
                )
            })?,
            placement: NodePlacement {
                comment: r.get(5)?,
                hand_node: r.get(6)?,
                forearm_node: r.get(7)?,
                upper_arm_node: r.get(8)?,
                chest_node: r.get(9)?,
                waist_node: r.get(10)?,
                dist_upper_arm_to_node_m: r.get(11)?,
                dist_forearm_to_node_m: r.get(12)?,
                dist_wrist_to_node_m: r.get(13)?,
                dist_chest_node_to_waist_node_m: r.get(14)?,
                bat_length_m: r.get(15)?,
                dist_sternum_to_node_m: r.get(16)?,
                dist_bat_tip_to_node_m: r.get(17)?,
                standoff_hand_node_m: r.get(18)?,
                standoff_forearm_node_m: r.get(19)?,
                standoff_upper_arm_node_m: r.get(20)?,
                standoff_chest_node_m: r.get(21)?,
                standoff_waist_node_m: r.get(22)?,
                face_hand_node: face(r, 23)?,
                face_forearm_node: face(r, 24)?,
                face_upper_arm_node: face(r, 25)?,
                face_chest_node: face(r, 26)?,
                face_waist_node: face(r, 27)?,
            },
        },
    })
}

const SELECT_IMPORT: &str = "SELECT IMPORT_ID, PLAYER_SESSIONS_SEQ_ID, FILE_NAME, FILE_SHA256,
    FILE_BYTES, IMPORTED_AT, BLOCKS_READ, BLOCKS_LOST, RECORDS_DECODED, RECORDS_LOST_ON_NODE,
    CLOCK_ALIGNED, GESTURES_FRAMED, SAMPLES_STORED, SAMPLES_OUTSIDE_GESTURES, REPLACED_BY_IMPORT_ID
    FROM IMPORTED_FILE";

fn import_from_row(r: &Row<'_>) -> rusqlite::Result<ImportRecord> {
    let u = |i: usize| -> rusqlite::Result<u64> { Ok(r.get::<_, i64>(i)? as u64) };
    Ok(ImportRecord {
        id: ImportId(r.get(0)?),
        session: SessionId(r.get(1)?),
        file_name: r.get(2)?,
        sha256: r.get(3)?,
        bytes: u(4)?,
        imported_at: r.get(5)?,
        blocks_read: u(6)?,
        blocks_lost: u(7)?,
        records_decoded: u(8)?,
        records_lost_on_node: u(9)?,
        clock_aligned: r.get(10)?,
        gestures_framed: u(11)?,
        samples_stored: u(12)?,
        samples_outside_gestures: u(13)?,
        replaced_by: r.get::<_, Option<i64>>(14)?.map(ImportId),
    })
}

pub(crate) fn import_by_hash(conn: &Connection, sha256: &str) -> Result<Option<ImportRecord>> {
    Ok(conn
        .query_row(
            &format!("{SELECT_IMPORT} WHERE FILE_SHA256 = ?1"),
            [sha256],
            import_from_row,
        )
        .optional()?)
}

impl Store {
    /// Adds a session with its node placement; the date must be an ISO 8601
    /// calendar date ([`NewSession::validate`]), the player and every placed node
    /// must exist.
    pub fn add_session(&mut self, s: &NewSession) -> Result<SessionId> {
        s.validate()?;
        let tx = self.conn.transaction()?;
        let player: Option<i64> = tx
            .query_row(
                "SELECT 1 FROM PLAYER_INFO WHERE PLAYER_SEQ_ID = ?1",
                [s.player.0],
                |r| r.get(0),
            )
            .optional()?;
        if player.is_none() {
            return Err(StoreError::NotFound {
                what: "player",
                id: s.player.0,
            });
        }
        for (_, node) in s.placement.nodes() {
            nodes::require_node(&tx, node)?;
        }
        tx.execute(
            "INSERT INTO PLAYER_SESSIONS (PLAYER_SEQ_ID, SESSION_DATE, SESSION_NAME)
             VALUES (?1, ?2, ?3)",
            params![s.player.0, s.date, s.name],
        )?;
        let id = tx.last_insert_rowid();
        let p = &s.placement;
        tx.execute(
            "INSERT INTO SESSION_DATA (PLAYER_SESSIONS_SEQ_ID, SESSION_COMMENT, HAND_NODE_ID,
                FOREARM_NODE_ID, UPPER_ARM_NODE_ID, CHEST_NODE_ID, WAIST_NODE_ID,
                DIST_UPPER_ARM_TO_NODE_M, DIST_FOREARM_TO_NODE_M, DIST_WRIST_TO_NODE_M,
                DIST_CHEST_NODE_TO_WAIST_NODE_M, BAT_LENGTH_M, DIST_STERNUM_TO_NODE_M,
                DIST_BAT_TIP_TO_NODE_M, PLAYER_TYPE, STANDOFF_HAND_NODE_M,
                STANDOFF_FOREARM_NODE_M, STANDOFF_UPPER_ARM_NODE_M, STANDOFF_CHEST_NODE_M,
                STANDOFF_WAIST_NODE_M, FACE_HAND_NODE, FACE_FOREARM_NODE, FACE_UPPER_ARM_NODE,
                FACE_CHEST_NODE, FACE_WAIST_NODE)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16,
                ?17, ?18, ?19, ?20, ?21, ?22, ?23, ?24, ?25)",
            params![
                id,
                p.comment,
                p.hand_node,
                p.forearm_node,
                p.upper_arm_node,
                p.chest_node,
                p.waist_node,
                p.dist_upper_arm_to_node_m,
                p.dist_forearm_to_node_m,
                p.dist_wrist_to_node_m,
                p.dist_chest_node_to_waist_node_m,
                p.bat_length_m,
                p.dist_sternum_to_node_m,
                p.dist_bat_tip_to_node_m,
                s.player_type.as_str(),
                p.standoff_hand_node_m,
                p.standoff_forearm_node_m,
                p.standoff_upper_arm_node_m,
                p.standoff_chest_node_m,
                p.standoff_waist_node_m,
                p.face_hand_node.map(NodeFace::as_str),
                p.face_forearm_node.map(NodeFace::as_str),
                p.face_upper_arm_node.map(NodeFace::as_str),
                p.face_chest_node.map(NodeFace::as_str),
                p.face_waist_node.map(NodeFace::as_str),
            ],
        )?;
        tx.commit()?;
        Ok(SessionId(id))
    }

    /// Every session (of one player, if given), by id.
    pub fn sessions(&self, player: Option<PlayerId>) -> Result<Vec<Session>> {
        let mut stmt = self.conn.prepare(&format!(
            "{SELECT} WHERE ?1 IS NULL OR s.PLAYER_SEQ_ID = ?1 ORDER BY s.PLAYER_SESSIONS_SEQ_ID"
        ))?;
        let rows = stmt.query_map([player.map(|p| p.0)], session_from_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// One session.
    pub fn session(&self, id: SessionId) -> Result<Session> {
        self.conn
            .query_row(
                &format!("{SELECT} WHERE s.PLAYER_SESSIONS_SEQ_ID = ?1"),
                [id.0],
                session_from_row,
            )
            .optional()?
            .ok_or(StoreError::NotFound {
                what: "session",
                id: id.0,
            })
    }

    /// The files imported into a session, in import order.
    pub fn imports(&self, session: SessionId) -> Result<Vec<ImportRecord>> {
        require_session(&self.conn, session)?;
        let mut stmt = self.conn.prepare(&format!(
            "{SELECT_IMPORT} WHERE PLAYER_SESSIONS_SEQ_ID = ?1 ORDER BY IMPORT_ID"
        ))?;
        let rows = stmt.query_map([session.0], import_from_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// The import of a file with these bytes, if there was one.
    pub fn import_by_hash(&self, sha256: &str) -> Result<Option<ImportRecord>> {
        import_by_hash(&self.conn, sha256)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_round_trips_with_stand_offs_and_faces() {
        let mut store = Store::open_in_memory().unwrap();
        let player = store.add_player(&crate::players::tests::pitcher()).unwrap();
        let placement = NodePlacement {
            comment: "tape".into(),
            dist_upper_arm_to_node_m: Some(0.15),
            dist_forearm_to_node_m: Some(0.2145),
            dist_wrist_to_node_m: Some(0.03),
            dist_sternum_to_node_m: Some(0.1),
            dist_chest_node_to_waist_node_m: Some(0.37),
            standoff_upper_arm_node_m: Some(0.045),
            standoff_forearm_node_m: Some(0.03),
            standoff_hand_node_m: Some(0.02),
            standoff_chest_node_m: Some(0.11),
            standoff_waist_node_m: Some(0.12),
            face_upper_arm_node: Some(NodeFace::Lateral),
            face_forearm_node: Some(NodeFace::Posterior),
            face_hand_node: Some(NodeFace::Posterior),
            face_chest_node: Some(NodeFace::Anterior),
            face_waist_node: Some(NodeFace::Posterior),
            ..NodePlacement::default()
        };
        let s = NewSession {
            player,
            date: "2026-12-15".into(),
            name: "placed".into(),
            player_type: PlayerType::Pitcher,
            placement: placement.clone(),
        };
        let id = store.add_session(&s).unwrap();
        assert_eq!(store.session(id).unwrap().info.placement, placement);
        // an impossible stand-off is refused before anything is written
        let bad = NewSession {
            placement: NodePlacement {
                standoff_waist_node_m: Some(-0.1),
                ..placement
            },
            ..s.clone()
        };
        assert!(matches!(
            store.add_session(&bad),
            Err(StoreError::Invalid {
                field: "standoff_waist_node_m",
                ..
            })
        ));
        assert_eq!(store.sessions(None).unwrap().len(), 1);
        // so is a date that is not ISO 8601
        for date in ["14/12/2026", "yesterday", "2026-02-30"] {
            let bad = NewSession {
                date: date.into(),
                ..s.clone()
            };
            assert!(matches!(
                store.add_session(&bad),
                Err(StoreError::Invalid { field: "date", .. })
            ));
        }
        assert_eq!(store.sessions(None).unwrap().len(), 1);
    }
}
