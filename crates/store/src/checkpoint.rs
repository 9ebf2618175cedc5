//! The WAL checkpointer: copying committed pages from the write-ahead log
//! into the database file on a thread and connection of its own.
//!
//! SQLite's automatic checkpoint runs inside the commit of whichever
//! transaction crosses the threshold, so a day's bulk writes paid for every
//! page twice on one core (about a tenth of `import`, `calibrate` and
//! `fuse`, fsyncs included). A passive checkpoint never blocks the writer or
//! a reader; this one runs every few milliseconds beside the writer, which
//! then has automatic checkpoints off. Closing the last connection still
//! checkpoints whatever is left, as SQLite always does.

use rusqlite::{Connection, OpenFlags};
use std::path::Path;
use std::sync::mpsc::{self, RecvTimeoutError, Sender};
use std::thread::JoinHandle;
use std::time::Duration;

/// The WAL size, in pages, past which the writer checkpoints after its own
/// commits after all. The log restarts from its beginning only after a
/// checkpoint that caught up with the writer; one on another core while the
/// writer commits without pause (and the cores fuse) never does, and the
/// log grew to the size of the day (1 GB), every frame a new page of the
/// file. Beside a checkpointer that keeps up, it never triggers.
pub(crate) const WRITER_CHECKPOINT_PAGES: u32 = 2048;

/// How often the checkpointer looks for committed frames. An idle look costs
/// a read of the WAL index; a busy one copies what the writer committed.
const PERIOD: Duration = Duration::from_millis(20);

/// A running checkpointer; stops (and joins its thread) when dropped.
pub(crate) struct Checkpointer {
    stop: Option<Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl Checkpointer {
    /// Starts checkpointing the WAL database at `path`; `None` if a second
    /// connection or the thread cannot be had (the writer then keeps
    /// SQLite's automatic checkpoints).
    pub(crate) fn start(path: &Path) -> Option<Self> {
        let conn = Connection::open_with_flags(
            path,
            OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .ok()?;
        let (stop, stopped) = mpsc::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("inkine-store-checkpoint".into())
            .spawn(move || {
                while let Err(RecvTimeoutError::Timeout) = stopped.recv_timeout(PERIOD) {
                    // busy (another checkpoint, a restart) just means next time
                    let _ = conn.query_row("PRAGMA wal_checkpoint(PASSIVE)", [], |_| Ok(()));
                }
            })
            .ok()?;
        Some(Self {
            stop: Some(stop),
            thread: Some(thread),
        })
    }
}

impl Drop for Checkpointer {
    fn drop(&mut self) {
        drop(self.stop.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
