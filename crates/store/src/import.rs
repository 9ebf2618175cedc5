//! Importing one SD log image: decode, frame by the base station's markers,
//! and write the framed samples in a single transaction.
//!
//! Two stages, so the expensive one can run on another core while the
//! database writes the previous file: [`prepare_log`] reads the file (twice,
//! streaming: markers and beacons first, then the samples inside the
//! windows they define) and holds only framed samples in memory;
//! [`Store::commit_log`] writes them. The file's SHA-256 is checked to be
//! the same in both passes and is unique in `IMPORTED_FILE`, so importing a
//! file twice adds nothing, and since everything of one file is written in
//! one transaction, a process killed mid-import leaves the database as it
//! was before that file.

use crate::bulk::{Cell, insert_rows};
use crate::error::{Result, StoreError};
use crate::framing::{FramingParams, Marker, Window, window_of, windows};
use crate::model::*;
use crate::{Store, nodes};
use inkine_protocol::{
    Aligner, Alignment, ConfigKey, EventKind, LogAccount, LogDecoder, Meta, Record,
};
use rusqlite::{OptionalExtension, TransactionBehavior, params};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::io::{self, Read};
use std::path::{Path, PathBuf};

/// A reader that hashes what passes through it.
struct Hashing<R> {
    inner: R,
    hasher: Sha256,
}

impl<R: Read> Read for Hashing<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.hasher.update(&buf[..n]);
        Ok(n)
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// One node's samples inside one gesture window, in node-time order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NodeSamples {
    /// High-range records, with base time in s.
    pub high: Vec<(f64, RawImuSample)>,
    /// Low-range records.
    pub low: Vec<(f64, RawImuSample)>,
    /// Compass records.
    pub compass: Vec<(f64, RawCompassSample)>,
    /// Raw magnetometer records.
    pub mag: Vec<(f64, RawMagSample)>,
}

impl NodeSamples {
    /// Sample rows this node adds.
    pub fn rows(&self) -> u64 {
        (self.high.len() + self.low.len() + self.compass.len() + self.mag.len()) as u64
    }

    fn push(&mut self, t: f64, r: &inkine_protocol::TimedRecord) {
        let imu = |s: &inkine_protocol::ImuRecord| RawImuSample {
            node_time_ms: r.time_ms,
            gyro_counts: s.gyro,
            acc_counts: s.acc,
        };
        match r.record {
            Record::High(s) => self.high.push((t, imu(&s))),
            Record::Low(s) => self.low.push((t, imu(&s))),
            Record::Compass(c) => self.compass.push((
                t,
                RawCompassSample {
                    node_time_ms: r.time_ms,
                    heading_decideg: c.heading_decideg,
                    pitch_decideg: c.pitch_decideg,
                    roll_decideg: c.roll_decideg,
                },
            )),
            Record::Meta(m) => {
                if let Meta::Magnetometer { raw } = m.meta {
                    self.mag.push((
                        t,
                        RawMagSample {
                            node_time_ms: r.time_ms,
                            mag_counts: raw,
                        },
                    ));
                }
            }
        }
    }

    fn sort(&mut self) {
        self.high.sort_by_key(|s| s.1.node_time_ms);
        self.low.sort_by_key(|s| s.1.node_time_ms);
        self.compass.sort_by_key(|s| s.1.node_time_ms);
        self.mag.sort_by_key(|s| s.1.node_time_ms);
    }
}

/// One gesture framed in a log.
#[derive(Debug, Clone, PartialEq)]
pub struct FramedGesture {
    /// The marker's gesture number.
    pub number: u32,
    /// Window start, base-station time, s (from the lowest node id).
    pub start_base_s: f64,
    /// Window end, base-station time, s.
    pub end_base_s: f64,
    /// Samples, per node.
    pub nodes: BTreeMap<u8, NodeSamples>,
}

/// A decoded and framed log, ready for [`Store::commit_log`].
#[derive(Debug, Clone)]
pub struct PreparedLog {
    /// The file name as given.
    pub file_name: String,
    /// SHA-256 of its bytes, hex.
    pub sha256: String,
    /// Its size.
    pub bytes: u64,
    /// The decoder's account.
    pub account: LogAccount,
    /// Whether every node in it heard at least one beacon.
    pub clock_aligned: bool,
    /// Hardware revisions the nodes logged.
    pub hw_revs: BTreeMap<u8, u32>,
    /// Gestures, by number.
    pub gestures: Vec<FramedGesture>,
    /// Samples outside every window (not stored).
    pub samples_outside_gestures: u64,
}

impl PreparedLog {
    /// Sample rows the import adds.
    pub fn rows(&self) -> u64 {
        self.gestures
            .iter()
            .flat_map(|g| g.nodes.values())
            .map(NodeSamples::rows)
            .sum()
    }
}

/// What an import did.
#[derive(Debug, Clone, PartialEq)]
pub enum ImportOutcome {
    /// The file was new and is now in the database.
    Imported(ImportSummary),
    /// A file with the same bytes was imported before; nothing was added.
    AlreadyImported(ImportRecord),
}

/// A new import.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ImportSummary {
    /// Its id.
    pub import: ImportId,
    /// The file.
    pub file_name: String,
    /// Gestures framed in the file.
    pub gestures_framed: u64,
    /// Of them, gestures new to the session (the others came with another
    /// node's card).
    pub gestures_new: u64,
    /// Sample rows written.
    pub samples_stored: u64,
}

/// Decodes and frames the log at `path`.
pub fn prepare_log(path: &Path, params: &FramingParams) -> Result<PreparedLog> {
    let io_err = |source| StoreError::Io {
        path: path.to_path_buf(),
        source,
    };
    let bytes = std::fs::metadata(path).map_err(io_err)?.len();
    prepare(
        path,
        bytes,
        || std::fs::File::open(path).map_err(io_err),
        params,
    )
}

/// Decodes and frames a log held in memory (tests, benches, the simulator).
pub fn prepare_log_bytes(name: &str, image: &[u8], params: &FramingParams) -> Result<PreparedLog> {
    prepare(Path::new(name), image.len() as u64, || Ok(image), params)
}

fn prepare<R: Read>(
    path: &Path,
    bytes: u64,
    mut open: impl FnMut() -> Result<R>,
    params: &FramingParams,
) -> Result<PreparedLog> {
    let io_err = |source| StoreError::Io {
        path: path.to_path_buf(),
        source,
    };
    // Pass 1: markers, beacons, configuration.
    let mut reader = Hashing {
        inner: open()?,
        hasher: Sha256::new(),
    };
    let mut decoder = LogDecoder::new(&mut reader);
    let mut aligner = Aligner::default();
    let mut markers: BTreeMap<u8, Vec<Marker>> = BTreeMap::new();
    let mut hw_revs = BTreeMap::new();
    for r in decoder.records() {
        let r = r.map_err(io_err)?;
        let Record::Meta(m) = r.record else { continue };
        match m.meta {
            Meta::BeaconSync { .. } => aligner.observe(&r),
            Meta::Event { event, value } => markers.entry(r.node).or_default().push(Marker {
                node_time_ms: r.time_ms,
                gesture: (event == EventKind::NewGesture).then_some(value),
            }),
            Meta::Config { key, value } if key == ConfigKey::HARDWARE_REVISION => {
                hw_revs.insert(r.node, value);
            }
            _ => {}
        }
    }
    let account = decoder.finish().map_err(io_err)?;
    let sha256 = hex(&reader.hasher.finalize());
    let alignment = aligner.finish();
    let clock_aligned = account.nodes.keys().all(|n| alignment.node(*n).is_some());
    let node_windows: BTreeMap<u8, Vec<Window>> = markers
        .iter()
        .map(|(n, m)| (*n, windows(m, params)))
        .collect();

    // Pass 2: the samples inside the windows, block by block; a block
    // outside every window (most of a day) is skipped whole.
    let mut frames: BTreeMap<u8, NodeFrames> = node_windows
        .into_iter()
        .map(|(node, windows)| {
            let maps = windows
                .iter()
                .map(|w| {
                    // the clock fit is smooth over a window: map it linearly
                    let b0 = base_s(&alignment, node, w.start_ms);
                    let b1 = base_s(&alignment, node, w.end_ms);
                    (b0, (b1 - b0) / (w.end_ms - w.start_ms) as f64)
                })
                .collect();
            let buckets = vec![NodeSamples::default(); windows.len()];
            (
                node,
                NodeFrames {
                    windows,
                    maps,
                    buckets,
                },
            )
        })
        .collect();
    let mut reader = Hashing {
        inner: open()?,
        hasher: Sha256::new(),
    };
    let mut decoder = LogDecoder::new(&mut reader);
    let mut outside = 0u64;
    let mut records = Vec::with_capacity(inkine_protocol::MAX_RECORDS_PER_BLOCK);
    while let Some(block) = decoder.next_block().map_err(io_err)? {
        records.clear();
        records.extend(block.records());
        let samples = records.iter().filter(|r| is_sample(&r.record)).count() as u64;
        let Some(f) = frames.get_mut(&block.header().node_id) else {
            outside += samples;
            continue;
        };
        let lo = records.iter().map(|r| r.time_ms).min().unwrap_or(0);
        let hi = records.iter().map(|r| r.time_ms).max().unwrap_or(0);
        let first = f.windows.partition_point(|w| w.end_ms <= lo);
        if f.windows.get(first).is_none_or(|w| w.start_ms > hi) {
            outside += samples;
            continue;
        }
        for r in &records {
            if !is_sample(&r.record) {
                continue;
            }
            let Some(i) = window_of(&f.windows, r.time_ms) else {
                outside += 1;
                continue;
            };
            let (b0, rate) = f.maps[i];
            let t = b0 + (r.time_ms - f.windows[i].start_ms) as f64 * rate;
            f.buckets[i].push(t, r);
        }
    }
    drop(decoder);
    if hex(&reader.hasher.finalize()) != sha256 {
        return Err(StoreError::FileChanged {
            path: path.to_path_buf(),
        });
    }
    let mut framed: BTreeMap<u32, FramedGesture> = BTreeMap::new();
    for (node, f) in frames {
        for ((w, (b0, rate)), bucket) in f.windows.iter().zip(f.maps).zip(f.buckets) {
            let g = framed.entry(w.gesture).or_insert_with(|| FramedGesture {
                number: w.gesture,
                start_base_s: b0,
                end_base_s: b0 + (w.end_ms - w.start_ms) as f64 * rate,
                nodes: BTreeMap::new(),
            });
            g.nodes.insert(node, bucket);
        }
    }
    let mut gestures: Vec<FramedGesture> = framed.into_values().collect();
    for g in &mut gestures {
        for n in g.nodes.values_mut() {
            n.sort();
        }
    }
    Ok(PreparedLog {
        file_name: path.display().to_string(),
        sha256,
        bytes,
        account,
        clock_aligned,
        hw_revs,
        gestures,
        samples_outside_gestures: outside,
    })
}

/// One node's windows, their clock maps (base s at start, s per ms) and
/// the samples collected in each.
struct NodeFrames {
    windows: Vec<Window>,
    maps: Vec<(f64, f64)>,
    buckets: Vec<NodeSamples>,
}

fn is_sample(r: &Record) -> bool {
    match r {
        Record::High(_) | Record::Low(_) | Record::Compass(_) => true,
        Record::Meta(m) => matches!(m.meta, Meta::Magnetometer { .. }),
    }
}

/// Base-station time in s, or node time where the node heard no beacon.
fn base_s(alignment: &Alignment, node: u8, node_ms: u64) -> f64 {
    alignment
        .to_base_ms(node, node_ms)
        .unwrap_or(node_ms as f64)
        / 1000.0
}

/// Rows written between two progress reports.
const PROGRESS_EVERY: u64 = 1 << 16;

impl Store {
    /// Writes a prepared log into `session` in one transaction; see the
    /// module docs. `progress` is told the sample rows written so far.
    pub fn commit_log(
        &mut self,
        session: SessionId,
        log: &PreparedLog,
        gesture_type: GestureType,
        progress: &mut dyn FnMut(u64),
    ) -> Result<ImportOutcome> {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        if let Some(existing) = crate::sessions::import_by_hash(&tx, &log.sha256)? {
            return Ok(ImportOutcome::AlreadyImported(existing));
        }
        crate::sessions::require_session(&tx, session)?;
        let note = format!("registered by the import of {}", log.file_name);
        for &node in log.account.nodes.keys() {
            let hw_rev = log.hw_revs.get(&node).copied().unwrap_or(1);
            nodes::ensure_node(&tx, node, hw_rev, &note)?;
        }
        let rows = log.rows();
        tx.execute(
            "INSERT INTO IMPORTED_FILE (PLAYER_SESSIONS_SEQ_ID, FILE_NAME, FILE_SHA256, FILE_BYTES,
                BLOCKS_READ, BLOCKS_LOST, RECORDS_DECODED, RECORDS_LOST_ON_NODE, CLOCK_ALIGNED,
                GESTURES_FRAMED, SAMPLES_STORED, SAMPLES_OUTSIDE_GESTURES)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)",
            params![
                session.0,
                log.file_name,
                log.sha256,
                log.bytes as i64,
                log.account.blocks_read as i64,
                log.account.blocks_lost() as i64,
                log.account.records_decoded as i64,
                log.account
                    .nodes
                    .values()
                    .map(|n| n.records_lost_on_node)
                    .sum::<u64>() as i64,
                log.clock_aligned,
                log.gestures.len() as i64,
                rows as i64,
                log.samples_outside_gestures as i64,
            ],
        )?;
        let import = ImportId(tx.last_insert_rowid());
        let mut gestures_new = 0;
        let mut written = 0u64;
        let mut next_report = PROGRESS_EVERY;
        for g in &log.gestures {
            let existing: Option<i64> = tx
                .query_row(
                    "SELECT PLAYER_GESTURES_SEQ_ID FROM PLAYER_GESTURES
                     WHERE PLAYER_SESSIONS_SEQ_ID = ?1 AND GESTURE_NUMBER = ?2",
                    params![session.0, g.number],
                    |r| r.get(0),
                )
                .optional()?;
            let gesture = match existing {
                Some(id) => id,
                None => {
                    tx.execute(
                        "INSERT INTO PLAYER_GESTURES (PLAYER_SESSIONS_SEQ_ID, GESTURE_NUMBER,
                            GESTURE_TYPE, SOURCE_FILE_NAME, FRAMING, START_BASE_S, END_BASE_S)
                         VALUES (?1, ?2, ?3, ?4, 'marker', ?5, ?6)",
                        params![
                            session.0,
                            g.number,
                            gesture_type.as_str(),
                            log.file_name,
                            g.start_base_s,
                            g.end_base_s.max(g.start_base_s),
                        ],
                    )?;
                    gestures_new += 1;
                    tx.last_insert_rowid()
                }
            };
            for (&node, samples) in &g.nodes {
                let other: Option<String> = tx
                    .query_row(
                        "SELECT f.FILE_NAME FROM GESTURE_NODE g JOIN IMPORTED_FILE f USING (IMPORT_ID)
                         WHERE g.PLAYER_GESTURES_SEQ_ID = ?1 AND g.NODE_ID = ?2",
                        params![gesture, node],
                        |r| r.get(0),
                    )
                    .optional()?;
                if let Some(other_file) = other {
                    return Err(StoreError::Overlap {
                        path: PathBuf::from(&log.file_name),
                        node,
                        gesture_number: g.number,
                        other_file,
                    });
                }
                tx.execute(
                    "INSERT INTO GESTURE_NODE (PLAYER_GESTURES_SEQ_ID, NODE_ID, IMPORT_ID,
                        HIGH_SAMPLES, LOW_SAMPLES, COMPASS_SAMPLES, MAG_SAMPLES)
                     VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                    params![
                        gesture,
                        node,
                        import.0,
                        samples.high.len() as i64,
                        samples.low.len() as i64,
                        samples.compass.len() as i64,
                        samples.mag.len() as i64,
                    ],
                )?;
                write_samples(&tx, gesture, node, samples)?;
                written += samples.rows();
                if written >= next_report {
                    progress(written);
                    next_report = written + PROGRESS_EVERY;
                }
            }
        }
        tx.commit()?;
        progress(written);
        Ok(ImportOutcome::Imported(ImportSummary {
            import,
            file_name: log.file_name.clone(),
            gestures_framed: log.gestures.len() as u64,
            gestures_new,
            samples_stored: written,
        }))
    }
}

const IMU_COLUMNS: &str = "PLAYER_GESTURES_SEQ_ID, NODE_ID, SAMPLE_INDEX, NODE_TIME_MS, \
    BASE_TIME_S, GYRO_PITCH_COUNTS, GYRO_ROLL_COUNTS, GYRO_YAW_COUNTS, ACC_X_COUNTS, \
    ACC_Y_COUNTS, ACC_Z_COUNTS";

fn imu_rows(
    gesture: i64,
    node: u8,
    rows: &[(f64, RawImuSample)],
) -> impl Iterator<Item = [Cell<'static>; 11]> + '_ {
    rows.iter().enumerate().map(move |(i, (t, s))| {
        let c = |v: u16| Cell::Int(i64::from(v));
        [
            Cell::Int(gesture),
            Cell::Int(i64::from(node)),
            Cell::Int(i as i64),
            Cell::Int(s.node_time_ms as i64),
            Cell::Real(*t),
            c(s.gyro_counts[0]),
            c(s.gyro_counts[1]),
            c(s.gyro_counts[2]),
            c(s.acc_counts[0]),
            c(s.acc_counts[1]),
            c(s.acc_counts[2]),
        ]
    })
}

fn write_samples(
    tx: &rusqlite::Transaction<'_>,
    gesture: i64,
    node: u8,
    s: &NodeSamples,
) -> rusqlite::Result<()> {
    let n = i64::from(node);
    insert_rows(
        tx,
        "RAW_GESTURE_DATA",
        IMU_COLUMNS,
        imu_rows(gesture, node, &s.high),
    )?;
    insert_rows(
        tx,
        "RAW_LOW_GESTURE_DATA",
        IMU_COLUMNS,
        imu_rows(gesture, node, &s.low),
    )?;
    insert_rows(
        tx,
        "RAW_COMPASS_GESTURE_DATA",
        "PLAYER_GESTURES_SEQ_ID, NODE_ID, SAMPLE_INDEX, SAMPLE_NUMBER, NODE_TIME_MS, \
         BASE_TIME_S, HEADING_DECIDEG, PITCH_DECIDEG, ROLL_DECIDEG",
        s.compass.iter().enumerate().map(|(i, (t, c))| {
            // the thesis' sample number: the high-range sample this reading sits at
            let sample_number = s
                .high
                .partition_point(|h| h.1.node_time_ms < c.node_time_ms);
            [
                Cell::Int(gesture),
                Cell::Int(n),
                Cell::Int(i as i64),
                Cell::Int(sample_number as i64),
                Cell::Int(c.node_time_ms as i64),
                Cell::Real(*t),
                Cell::Int(i64::from(c.heading_decideg)),
                Cell::Int(i64::from(c.pitch_decideg)),
                Cell::Int(i64::from(c.roll_decideg)),
            ]
        }),
    )?;
    insert_rows(
        tx,
        "RAW_MAG_GESTURE_DATA",
        "PLAYER_GESTURES_SEQ_ID, NODE_ID, SAMPLE_INDEX, NODE_TIME_MS, BASE_TIME_S, \
         MAG_X_COUNTS, MAG_Y_COUNTS, MAG_Z_COUNTS",
        s.mag.iter().enumerate().map(|(i, (t, m))| {
            [
                Cell::Int(gesture),
                Cell::Int(n),
                Cell::Int(i as i64),
                Cell::Int(m.node_time_ms as i64),
                Cell::Real(*t),
                Cell::Int(i64::from(m.mag_counts[0])),
                Cell::Int(i64::from(m.mag_counts[1])),
                Cell::Int(i64::from(m.mag_counts[2])),
            ]
        }),
    )?;
    Ok(())
}
