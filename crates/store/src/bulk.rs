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
    shared: (&str, &[Cell<'a>]),
    columns: &str,
    rows: impl Iterator<Item = [Cell<'a>; C]>,
) -> rusqlite::Result<()> {
    insert_into(tx, table, shared, None, columns, rows)
}

/// The column that numbers a gesture-node's rows in every sample and
/// results table.
pub(crate) const SAMPLE_INDEX: &str = "SAMPLE_INDEX";

/// [`insert_rows`] for rows numbered 0, 1, 2… in `number_column` (a
/// gesture-node's sample index): the number is not bound per row but as
/// the first row's number once per statement, each row adding its place in
/// the statement to it. One value fewer to bind per row of millions.
pub(crate) fn insert_numbered_rows<'a, const C: usize>(
    tx: &rusqlite::Connection,
    table: &str,
    shared: (&str, &[Cell<'a>]),
    number_column: &str,
    columns: &str,
    rows: impl Iterator<Item = [Cell<'a>; C]>,
) -> rusqlite::Result<()> {
    insert_into(tx, table, shared, Some(number_column), columns, rows)
}

fn insert_into<'a, const C: usize>(
    tx: &rusqlite::Connection,
    table: &str,
    (shared_columns, shared): (&str, &[Cell<'a>]),
    numbered: Option<&str>,
    columns: &str,
    rows: impl Iterator<Item = [Cell<'a>; C]>,
) -> rusqlite::Result<()> {
    let s = shared.len();
    // the statement's own parameters: the shared values, then the first number
    let own = s + usize::from(numbered.is_some());
    let shape = Shape {
        table,
        shared_columns,
        shared: s,
        numbered,
        columns,
        per_row: C,
    };
    let mut batch = tx.prepare_cached(&insert_sql(&shape, BATCH_ROWS))?;
    let mut single = tx.prepare_cached(&insert_sql(&shape, 1))?;
    for (i, v) in shared.iter().enumerate() {
        batch.raw_bind_parameter(i + 1, v)?;
        single.raw_bind_parameter(i + 1, v)?;
    }
    let mut pending: Vec<[Cell<'a>; C]> = Vec::with_capacity(BATCH_ROWS);
    let mut written: i64 = 0;
    let mut flush = |pending: &mut Vec<[Cell<'a>; C]>, full: bool| -> rusqlite::Result<()> {
        if full {
            if numbered.is_some() {
                batch.raw_bind_parameter(s + 1, written)?;
            }
            for (r, row) in pending.iter().enumerate() {
                for (c, v) in row.iter().enumerate() {
                    batch.raw_bind_parameter(own + r * C + c + 1, v)?;
                }
            }
            batch.raw_execute()?;
        } else {
            for (k, row) in pending.iter().enumerate() {
                if numbered.is_some() {
                    single.raw_bind_parameter(s + 1, written + k as i64)?;
                }
                for (c, v) in row.iter().enumerate() {
                    single.raw_bind_parameter(own + c + 1, v)?;
                }
                single.raw_execute()?;
            }
        }
        written += pending.len() as i64;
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

/// The columns of a bulk insert, which decide its statement's text.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shape<'s> {
    table: &'s str,
    shared_columns: &'s str,
    /// Values every row shares, bound first.
    shared: usize,
    /// The row number column, if the rows are numbered.
    numbered: Option<&'s str>,
    columns: &'s str,
    /// Values bound per row.
    per_row: usize,
}

/// The text of a multi-row INSERT of `n` rows of `shape`: the shared
/// parameters first, then the first row's number (if numbered), then each
/// row's own. `OR ROLLBACK`, because a bulk write that fails fails its whole
/// transaction anyway: without it SQLite keeps a statement journal for
/// every step, in case a row in the middle of the step is refused, which
/// copied the B-tree's last pages at every step.
///
/// The texts are cached per thread: each is tens of kilobytes of thousands
/// of formatted parameters, and a day of cards makes thousands of bulk
/// writes of a few table shapes.
fn insert_sql(shape: &Shape<'_>, n: usize) -> std::rc::Rc<str> {
    type Key = (String, String, usize, Option<String>, String, usize, usize);
    thread_local! {
        static TEXTS: std::cell::RefCell<Vec<(Key, std::rc::Rc<str>)>> =
            const { std::cell::RefCell::new(Vec::new()) };
    }
    let same = |(t, sc, s, nb, co, c, nn): &Key| {
        let key = Shape {
            table: t,
            shared_columns: sc,
            shared: *s,
            numbered: nb.as_deref(),
            columns: co,
            per_row: *c,
        };
        key == *shape && *nn == n
    };
    TEXTS.with_borrow_mut(|texts| {
        if let Some((_, text)) = texts.iter().find(|(key, _)| same(key)) {
            return text.clone();
        }
        let s = shape.shared;
        let own = s + usize::from(shape.numbered.is_some());
        let c = shape.per_row;
        let prefix: String = (1..=s).map(|i| format!("?{i},")).collect();
        let tuples: Vec<String> = (0..n)
            .map(|r| {
                let number = match (shape.numbered, r) {
                    (None, _) => String::new(),
                    (Some(_), 0) => format!("?{},", s + 1),
                    (Some(_), r) => format!("?{} + {r},", s + 1),
                };
                let values: Vec<String> = (0..c)
                    .map(|k| format!("?{}", own + r * c + k + 1))
                    .collect();
                format!("({prefix}{number}{})", values.join(","))
            })
            .collect();
        let all: Vec<&str> = [
            Some(shape.shared_columns),
            shape.numbered,
            Some(shape.columns),
        ]
        .into_iter()
        .flatten()
        .filter(|c| !c.is_empty())
        .collect();
        let text: std::rc::Rc<str> = format!(
            "INSERT OR ROLLBACK INTO {} ({}) VALUES {}",
            shape.table,
            all.join(", "),
            tuples.join(",")
        )
        .into();
        let key = (
            shape.table.to_string(),
            shape.shared_columns.to_string(),
            s,
            shape.numbered.map(str::to_string),
            shape.columns.to_string(),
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
    fn numbered_rows_count_from_zero_across_steps() {
        let conn = table();
        let n = BATCH_ROWS * 2 + 3;
        let rows = (0..n).map(|k| [Cell::Real(k as f64 * 2.0)]);
        insert_numbered_rows(&conn, "T", ("G", &[Cell::Int(4)]), "K", "V", rows).unwrap();
        let mut stmt = conn.prepare("SELECT G, K, V FROM T ORDER BY K").unwrap();
        let got: Vec<(i64, i64, f64)> = stmt
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
            .unwrap()
            .collect::<rusqlite::Result<_>>()
            .unwrap();
        assert_eq!(got.len(), n);
        for (k, (g, number, v)) in got.into_iter().enumerate() {
            assert_eq!((g, number, v), (4, k as i64, k as f64 * 2.0));
        }
    }

    fn shape<'s>(table: &'s str, numbered: Option<&'s str>) -> Shape<'s> {
        Shape {
            table,
            shared_columns: "G",
            shared: 1,
            numbered,
            columns: "K, V",
            per_row: 2,
        }
    }

    #[test]
    fn each_shape_has_its_own_text() {
        let a = insert_sql(&shape("T", None), 2);
        let b = insert_sql(&shape("T", None), 1);
        let c = insert_sql(&shape("U", None), 2);
        let d = insert_sql(&shape("T", Some("N")), 3);
        assert_eq!(
            &*a,
            "INSERT OR ROLLBACK INTO T (G, K, V) VALUES (?1,?2,?3),(?1,?4,?5)"
        );
        assert_eq!(&*b, "INSERT OR ROLLBACK INTO T (G, K, V) VALUES (?1,?2,?3)");
        assert!(c.starts_with("INSERT OR ROLLBACK INTO U "));
        assert_eq!(
            &*d,
            "INSERT OR ROLLBACK INTO T (G, N, K, V) VALUES \
             (?1,?2,?3,?4),(?1,?2 + 1,?5,?6),(?1,?2 + 2,?7,?8)"
        );
        assert!(std::rc::Rc::ptr_eq(&a, &insert_sql(&shape("T", None), 2)));
    }
}
