//! Players and their anthropometrics (`PLAYER_INFO`, `PLAYER_ANTHRO_DATA`).

use crate::Store;
use crate::error::{Result, StoreError};
use crate::model::*;
use rusqlite::{OptionalExtension, Row, params};

const SELECT: &str = "SELECT p.PLAYER_SEQ_ID, p.FIRST_NAME, p.LAST_NAME, p.NUMBER, p.PLAYER_TYPE,
    p.DATE_OF_BIRTH, p.AGE_YEARS, p.HEIGHT_M, p.MASS_KG, p.PREV_SHOULDER_PAIN,
    p.PREV_SHOULDER_SURGERY, p.BATTING_HAND, p.PITCHING_HAND,
    a.FOREARM_LENGTH_M, a.UPPER_ARM_LENGTH_M, a.STERNUM_TO_SHOULDER_M
    FROM PLAYER_INFO p LEFT JOIN PLAYER_ANTHRO_DATA a USING (PLAYER_SEQ_ID)";

fn parse<T: std::str::FromStr>(row: &Row<'_>, i: usize) -> rusqlite::Result<T> {
    let s: String = row.get(i)?;
    s.parse().map_err(|_| {
        rusqlite::Error::FromSqlConversionFailure(i, rusqlite::types::Type::Text, s.into())
    })
}

fn player_from_row(row: &Row<'_>) -> rusqlite::Result<Player> {
    let forearm: Option<f64> = row.get(13)?;
    let anthropometrics = match forearm {
        Some(forearm_length_m) => Some(Anthropometrics {
            forearm_length_m,
            upper_arm_length_m: row.get(14)?,
            sternum_to_shoulder_m: row.get(15)?,
        }),
        None => None,
    };
    Ok(Player {
        id: PlayerId(row.get(0)?),
        info: NewPlayer {
            first_name: row.get(1)?,
            last_name: row.get(2)?,
            number: row.get(3)?,
            player_type: parse(row, 4)?,
            date_of_birth: row.get(5)?,
            age_years: row.get(6)?,
            height_m: row.get(7)?,
            mass_kg: row.get(8)?,
            prev_shoulder_pain: row.get(9)?,
            prev_shoulder_surgery: row.get(10)?,
            batting_hand: parse(row, 11)?,
            pitching_hand: parse(row, 12)?,
            anthropometrics,
        },
    })
}

impl Store {
    /// Adds a player (after [`NewPlayer::validate`]) and returns its id.
    pub fn add_player(&mut self, p: &NewPlayer) -> Result<PlayerId> {
        p.validate()?;
        let tx = self.conn.transaction()?;
        tx.execute(
            "INSERT INTO PLAYER_INFO (FIRST_NAME, LAST_NAME, NUMBER, PLAYER_TYPE, DATE_OF_BIRTH,
                AGE_YEARS, HEIGHT_M, MASS_KG, PREV_SHOULDER_PAIN, PREV_SHOULDER_SURGERY,
                BATTING_HAND, PITCHING_HAND)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)",
            params![
                p.first_name,
                p.last_name,
                p.number,
                p.player_type.as_str(),
                p.date_of_birth,
                p.age_years,
                p.height_m,
                p.mass_kg,
                p.prev_shoulder_pain,
                p.prev_shoulder_surgery,
                p.batting_hand.as_str(),
                p.pitching_hand.as_str(),
            ],
        )?;
        let id = tx.last_insert_rowid();
        if let Some(a) = &p.anthropometrics {
            tx.execute(
                "INSERT INTO PLAYER_ANTHRO_DATA (PLAYER_SEQ_ID, FOREARM_LENGTH_M,
                    UPPER_ARM_LENGTH_M, STERNUM_TO_SHOULDER_M) VALUES (?1, ?2, ?3, ?4)",
                params![
                    id,
                    a.forearm_length_m,
                    a.upper_arm_length_m,
                    a.sternum_to_shoulder_m
                ],
            )?;
        }
        tx.commit()?;
        Ok(PlayerId(id))
    }

    /// Every player, by id.
    pub fn players(&self) -> Result<Vec<Player>> {
        let mut stmt = self
            .conn
            .prepare(&format!("{SELECT} ORDER BY p.PLAYER_SEQ_ID"))?;
        let rows = stmt.query_map([], player_from_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// One player.
    pub fn player(&self, id: PlayerId) -> Result<Player> {
        self.conn
            .query_row(
                &format!("{SELECT} WHERE p.PLAYER_SEQ_ID = ?1"),
                [id.0],
                player_from_row,
            )
            .optional()?
            .ok_or(StoreError::NotFound {
                what: "player",
                id: id.0,
            })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn pitcher() -> NewPlayer {
        NewPlayer {
            first_name: "Ada".into(),
            last_name: "Pitch".into(),
            number: Some(21),
            player_type: PlayerType::Pitcher,
            date_of_birth: Some("2001-04-03".into()),
            age_years: Some(25.0),
            height_m: 1.88,
            mass_kg: 90.0,
            prev_shoulder_pain: false,
            prev_shoulder_surgery: true,
            batting_hand: Hand::Left,
            pitching_hand: Hand::Right,
            anthropometrics: Some(Anthropometrics {
                forearm_length_m: 0.28,
                upper_arm_length_m: 0.34,
                sternum_to_shoulder_m: 0.19,
            }),
        }
    }

    #[test]
    fn players_round_trip() {
        let mut s = Store::open_in_memory().unwrap();
        let id = s.add_player(&pitcher()).unwrap();
        let p = s.player(id).unwrap();
        assert_eq!(p.info, pitcher());
        assert_eq!(s.players().unwrap().len(), 1);
        assert!(matches!(
            s.player(PlayerId(99)),
            Err(StoreError::NotFound { what: "player", .. })
        ));
    }

    #[test]
    fn impossible_bodies_are_refused_and_nothing_is_written() {
        let mut s = Store::open_in_memory().unwrap();
        for bad in [
            NewPlayer {
                height_m: 3.1,
                ..pitcher()
            },
            NewPlayer {
                mass_kg: f64::NAN,
                ..pitcher()
            },
            NewPlayer {
                anthropometrics: Some(Anthropometrics {
                    forearm_length_m: 1.2,
                    upper_arm_length_m: 0.34,
                    sternum_to_shoulder_m: 0.19,
                }),
                ..pitcher()
            },
            NewPlayer {
                date_of_birth: Some("03/04/2001".into()),
                ..pitcher()
            },
        ] {
            assert!(matches!(
                s.add_player(&bad),
                Err(StoreError::Invalid { .. })
            ));
        }
        assert!(s.players().unwrap().is_empty());
    }
}
