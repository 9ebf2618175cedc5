//! Bulk inserts: many rows per statement step, every value bound (never
//! formatted into SQL). Sample tables take millions of rows a day; one
//! statement step per row is what makes SQLite slow, not the B-tree.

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
pub(crate) fn insert_rows<'a, const C: usize>(
    tx: &rusqlite::Connection,
    table: &str,
    (shared_columns, shared): (&str, &[Cell<'a>]),
    columns: &str,
    rows: impl Iterator<Item = [Cell<'a>; C]>,
) -> rusqlite::Result<()> {
    let s = shared.len();
    let prefix: String = (1..=s).map(|i| format!("?{i},")).collect();
    let sql = |n: usize| {
        let tuples: Vec<String> = (0..n)
            .map(|r| {
                let own: Vec<String> = (0..C).map(|c| format!("?{}", s + r * C + c + 1)).collect();
                format!("({prefix}{})", own.join(","))
            })
            .collect();
        let all = if s == 0 {
            columns.to_string()
        } else {
            format!("{shared_columns}, {columns}")
        };
        format!("INSERT INTO {table} ({all}) VALUES {}", tuples.join(","))
    };
    let mut batch = tx.prepare_cached(&sql(BATCH_ROWS))?;
    let mut single = tx.prepare_cached(&sql(1))?;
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
