//! Bulk inserts: many rows per statement step, every value bound (never
//! formatted into SQL). Sample tables take millions of rows a day; one
//! statement step per row is what makes SQLite slow, not the B-tree. Two
//! costs of a step are avoided as well: the statement journal SQLite keeps
//! in case a step fails halfway (the inserts are `OR ROLLBACK`), and
//! building the statement's text (cached per thread).

/// A column value of a bulk-inserted row.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Cell<'a> {
    /// An integer.
    Int(i64),
    /// A real.
    Real(f64),
    /// A text (a joint name).
    Text(&'a str),
}

impl rusqlite::ToSql for Cell<'_> {
    fn to_sql(&self) -> rusqlite::Result<rusqlite::types::ToSqlOutput<'_>> {
        Ok(match *self {
            Cell::Int(v) => v.into(),
            Cell::Real(v) => v.into(),
            Cell::Text(v) => v.into(),
        })
    }
}

/// Rows per multi-row INSERT. Measured on the import bench: 64 rows per
/// step is most of the gain over one; beyond a few hundred it flattens
/// (and SQLite caps the bound variables per statement at 32766).
pub(crate) const BATCH_ROWS: usize = 256;

/// Inserts rows into `table`: the `shared` cells (the rows' gesture, node,
/// and the like) into `shared_columns` of every row, bound once per
/// statement; then each row's `C` cells into `columns`. Multi-row
/// statements, cached. `table` and the column lists are the caller's
/// constants, never data. Binding is a fifth of the writer's time on a day
/// of cards, so a value the rows share is bound once, not once per row.
///
/// A row SQLite refuses rolls back the connection's whole transaction, not
/// just this write: the caller's error path must end its transaction too
/// (every writer here returns the error, and [`crate::Store::batch`] checks).
pub(crate) fn insert_rows<'a, const C: usize>(
    tx: &rusqlite::Connection,
    table: &str,
    (shared_columns, shared): (&str, &[Cell<'a>]),
    columns: &str,
    rows: impl Iterator<Item = [Cell<'a>; C]>,
) -> rusqlite::Result<()> {
    let s = shared.len();
    let batch_sql = insert_sql(table, shared_columns, s, columns, C, BATCH_ROWS);
    let single_sql = insert_sql(table, shared_columns, s, columns, C, 1);
    let mut batch = tx.prepare_cached(&batch_sql)?;
    let mut single = tx.prepare_cached(&single_sql)?;
    let mut pending: Vec<[Cell<'a>; C]> = Vec::with_capacity(BATCH_ROWS);
    let mut flush = |pending: &mut Vec<[Cell<'a>; C]>, full: bool| -> rusqlite::Result<()> {
        if full {
            for (i, v) in shared.iter().enumerate() {
                batch.raw_bind_parameter(i + 1, v)?;
            }
            for (r, row) in pending.iter().enumerate() {
                for (c, v) in row.iter().enumerate() {
                    batch.raw_bind_parameter(s + r * C + c + 1, v)?;
                }
            }
            batch.raw_execute()?;
        } else {
            for (i, v) in shared.iter().enumerate() {
                single.raw_bind_parameter(i + 1, v)?;
            }
            for row in pending.iter() {
                for (c, v) in row.iter().enumerate() {
                    single.raw_bind_parameter(s + c + 1, v)?;
                }
                single.raw_execute()?;
            }
        }
        pending.clear();
        Ok(())
    };
    for row in rows {
        pending.push(row);
        if pending.len() == BATCH_ROWS {
            flush(&mut pending, true)?;
        }
    }
    flush(&mut pending, false)
}

/// The text of a multi-row INSERT of `n` rows: `s` shared parameters
/// first, then `c` per row. `OR ROLLBACK`, because a bulk write that fails
/// fails its whole transaction anyway: without it SQLite keeps a statement
/// journal for every step, in case a row in the middle of the step is
/// refused, which copied the B-tree's last pages at every step.
///
/// The texts are cached per thread: each is tens of kilobytes of thousands
/// of formatted parameters, and a day of cards makes thousands of bulk
/// writes of a few table shapes.
fn insert_sql(
    table: &str,
    shared_columns: &str,
    s: usize,
    columns: &str,
    c: usize,
    n: usize,
) -> std::rc::Rc<str> {
    type Key = (String, String, usize, String, usize, usize);
    thread_local! {
        static TEXTS: std::cell::RefCell<Vec<(Key, std::rc::Rc<str>)>> =
            const { std::cell::RefCell::new(Vec::new()) };
    }
    TEXTS.with_borrow_mut(|texts| {
        let found = texts.iter().find(|((t, sc, ss, co, cc, nn), _)| {
            (t.as_str(), sc.as_str(), *ss, co.as_str(), *cc, *nn)
                == (table, shared_columns, s, columns, c, n)
        });
        if let Some((_, text)) = found {
            return text.clone();
        }
        let prefix: String = (1..=s).map(|i| format!("?{i},")).collect();
        let tuples: Vec<String> = (0..n)
            .map(|r| {
                let own: Vec<String> = (0..c).map(|k| format!("?{}", s + r * c + k + 1)).collect();
                format!("({prefix}{})", own.join(","))
            })
            .collect();
        let all = if s == 0 {
            columns.to_string()
        } else {
            format!("{shared_columns}, {columns}")
        };
        let text: std::rc::Rc<str> = format!(
            "INSERT OR ROLLBACK INTO {table} ({all}) VALUES {}",
            tuples.join(",")
        )
        .into();
        let key = (
            table.to_string(),
            shared_columns.to_string(),
            s,
            columns.to_string(),
            c,
            n,
        );
        // a handful of shapes in practice; a caller with ever new ones
        // would only lose the cache, not grow it without end
        if texts.len() == 64 {
            texts.clear();
        }
        texts.push((key, text.clone()));
        text
    })
}

/// Runs `write` with SQLite's foreign-key checks off, and puts them back
/// on whatever it returns. For the bulk writers only: each checks (or
/// writes, in the same transaction) every parent its rows refer to before
/// writing them, so the per-row lookups SQLite would add to each of
/// millions of sample rows repeat what is already known. The switch has no
/// effect inside a transaction, so `write` opens its own.
///
/// Nested calls (a command's [`crate::Store::bulk`] scope around many bulk
/// writes) switch only once: every switch expires the connection's prepared
/// statements, and re-preparing the multi-row inserts per write cost a
/// tenth of `calibrate`.
pub(crate) fn with_parents_checked<T, E: From<crate::StoreError>>(
    store: &mut crate::Store,
    write: impl FnOnce(&mut crate::Store) -> Result<T, E>,
) -> Result<T, E> {
    let outermost = store.bulk_depth == 0;
    if outermost {
        store
            .conn
            .pragma_update(None, "foreign_keys", "OFF")
            .map_err(|e| E::from(e.into()))?;
    }
    store.bulk_depth += 1;
    let result = write(store);
    store.bulk_depth -= 1;
    if outermost {
        let restored = store.conn.pragma_update(None, "foreign_keys", "ON");
        let value = result?;
        restored.map_err(|e| E::from(e.into()))?;
        return Ok(value);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> rusqlite::Connection {
        let conn = rusqlite::Connection::open_in_memory().unwrap();
        conn.execute_batch(
            "CREATE TABLE T (G INTEGER NOT NULL, K INTEGER NOT NULL, V REAL NOT NULL,
             PRIMARY KEY (G, K)) WITHOUT ROWID;",
        )
        .unwrap();
        conn
    }

    fn count(conn: &rusqlite::Connection) -> i64 {
        conn.query_row("SELECT count(*) FROM T", [], |r| r.get(0))
            .unwrap()
    }

    #[test]
    fn writes_full_steps_and_the_rest_with_the_shared_values() {
        let conn = table();
        let n = BATCH_ROWS * 2 + 3;
        let rows = (0..n).map(|k| [Cell::Int(k as i64), Cell::Real(k as f64 / 2.0)]);
        insert_rows(&conn, "T", ("G", &[Cell::Int(7)]), "K, V", rows).unwrap();
        assert_eq!(count(&conn), n as i64);
        let (g, sum): (i64, f64) = conn
            .query_row("SELECT min(G) * max(G), sum(V) FROM T", [], |r| {
                Ok((r.get(0)?, r.get(1)?))
            })
            .unwrap();
        assert_eq!(g, 49);
        assert_eq!(sum, (0..n).map(|k| k as f64 / 2.0).sum::<f64>());
    }

    #[test]
    fn a_refused_row_undoes_the_whole_transaction() {
        let mut conn = table();
        let tx = conn.transaction().unwrap();
        tx.execute("INSERT INTO T VALUES (1, 0, 0.0)", []).unwrap();
        // the duplicate sits in the middle of a full step
        let rows = (0..BATCH_ROWS + 5).map(|k| [Cell::Int((k % 200) as i64), Cell::Real(1.0)]);
        let refused = insert_rows(&tx, "T", ("G", &[Cell::Int(2)]), "K, V", rows);
        assert!(refused.is_err());
        // not just the step: the row written before it is gone too, and no
        // transaction is left open to commit a part
        assert!(tx.is_autocommit());
        drop(tx);
        assert_eq!(count(&conn), 0);
    }

    #[test]
    fn each_shape_has_its_own_text() {
        let a = insert_sql("T", "G", 1, "K, V", 2, 2);
        let b = insert_sql("T", "G", 1, "K, V", 2, 1);
        let c = insert_sql("U", "G", 1, "K, V", 2, 2);
        assert_eq!(
            &*a,
            "INSERT OR ROLLBACK INTO T (G, K, V) VALUES (?1,?2,?3),(?1,?4,?5)"
        );
        assert_eq!(&*b, "INSERT OR ROLLBACK INTO T (G, K, V) VALUES (?1,?2,?3)");
        assert!(c.starts_with("INSERT OR ROLLBACK INTO U "));
        assert!(std::rc::Rc::ptr_eq(
            &a,
            &insert_sql("T", "G", 1, "K, V", 2, 2)
        ));
    }
}
