//! The database half of a round of `calibrate` or `fuse`: the writer stores
//! the round before while the round after is read, on the store's second
//! (read-only) connection where the database has one.

use inkine_store::Store;

/// Runs `write` on `store` and `read` on `reader` side by side on the rayon
/// pool, or one after the other on `store` for a database without a second
/// connection (one in memory).
pub(crate) fn write_and_read<W: Send, R: Send>(
    store: &mut Store,
    reader: Option<&mut Store>,
    write: impl FnOnce(&mut Store) -> W + Send,
    read: impl FnOnce(&Store) -> R + Send,
) -> (W, R) {
    match reader {
        // moved in: a connection may move between threads, not be shared
        Some(reader) => rayon::join(|| write(store), move || read(reader)),
        None => {
            let wrote = write(store);
            (wrote, read(store))
        }
    }
}
