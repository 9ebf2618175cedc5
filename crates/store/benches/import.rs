//! Import throughput: sample rows written per second by `commit_log`, on a
//! synthetic log of one node with marked gestures (every record framed),
//! into a fresh WAL database on disk; and the same for the day's usual
//! case, a second node's card of the same gestures into a database that
//! holds the first's.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use inkine_protocol::{
    BLOCK_LEN, BlockBuilder, CompassRecord, EventKind, ImuRecord, Meta, MetaRecord, Record,
};
use inkine_store::{
    FramingParams, GestureType, NewPlayer, NewSession, PreparedLog, Store, prepare_log_bytes,
};

/// `gestures` marked gestures of 3 s, back to back: 1 kHz IMU records (two
/// high-range to one low-range, as the node multiplexes), a compass reading
/// every 150 ms and a beacon every 100 ms.
fn synthetic_log(gestures: u32, node: u8) -> Vec<u8> {
    let mut records = Vec::new();
    let total_ms = gestures as u64 * 3000;
    for t in 1..=total_ms {
        let ts = t as u16;
        if t % 3000 == 1 {
            records.push(Record::Meta(MetaRecord {
                timestamp_ms: ts,
                meta: Meta::Event {
                    event: EventKind::NewGesture,
                    value: (t / 3000) as u32 + 1,
                },
            }));
        }
        if t % 100 == 0 {
            records.push(Record::Meta(MetaRecord {
                timestamp_ms: ts,
                meta: Meta::BeaconSync {
                    base_time_ms: t as u32 + 5000,
                    beacon_seq: (t / 100) as u16,
                },
            }));
        }
        if t % 150 == 0 {
            records.push(Record::Compass(CompassRecord {
                heading_decideg: 900,
                pitch_decideg: 10,
                roll_decideg: -5,
                timestamp_ms: ts,
            }));
        }
        let v = (t % 1024) as u16;
        let imu = ImuRecord {
            gyro: [v, 512, 511],
            acc: [500, v, 520],
            timestamp_ms: ts,
        };
        records.push(if t % 3 == 0 {
            Record::Low(imu)
        } else {
            Record::High(imu)
        });
    }
    let mut image = Vec::new();
    let mut sector = [0u8; BLOCK_LEN];
    let mut it = records.into_iter().peekable();
    let mut seq = 0;
    while let Some(first) = it.peek().copied() {
        let mut b = BlockBuilder::new(&mut sector, node, seq, u32::from(first.timestamp_ms()));
        while let Some(r) = it.peek() {
            if !b.fits(r.bit_len()) {
                break;
            }
            b.push(r).expect("valid record");
            it.next();
        }
        b.finish();
        image.extend_from_slice(&sector);
        seq += 1;
    }
    image
}

/// A database with one pitcher's session, in memory with
/// `INKINE_BENCH_MEMORY` set, else the file `path`.
fn fresh_store(path: &std::path::Path) -> (Store, inkine_store::SessionId) {
    let mut store = if std::env::var_os("INKINE_BENCH_MEMORY").is_some() {
        Store::open_in_memory().expect("open")
    } else {
        Store::open(path).expect("open")
    };
    let player = store
        .add_player(&NewPlayer {
            first_name: "Bench".into(),
            last_name: "Mark".into(),
            number: None,
            player_type: inkine_store::PlayerType::Pitcher,
            date_of_birth: None,
            age_years: None,
            height_m: 1.85,
            mass_kg: 90.0,
            prev_shoulder_pain: false,
            prev_shoulder_surgery: false,
            batting_hand: inkine_store::Hand::Right,
            pitching_hand: inkine_store::Hand::Right,
            anthropometrics: None,
        })
        .expect("player");
    let session = store
        .add_session(&NewSession {
            player,
            date: "2026-01-01".into(),
            name: "bench".into(),
            player_type: inkine_store::PlayerType::Pitcher,
            placement: Default::default(),
        })
        .expect("session");
    (store, session)
}

fn commit(store: &mut Store, session: inkine_store::SessionId, log: &PreparedLog) {
    match store
        .commit_log(session, log, GestureType::Pitch, &mut |_| {})
        .expect("import")
    {
        inkine_store::ImportOutcome::Imported(s) => assert_eq!(s.samples_stored, log.rows()),
        other => panic!("not imported: {other:?}"),
    }
}

/// [`commit`] through the rollback journal, as `inkine import` writes a
/// file that is its alone.
fn commit_alone(store: &mut Store, session: inkine_store::SessionId, log: &PreparedLog) {
    store
        .alone(|store| -> Result<(), inkine_store::StoreError> {
            commit(store, session, log);
            Ok(())
        })
        .expect("alone");
}

fn bench_import(c: &mut Criterion) {
    let image = synthetic_log(40, 1);
    let log = prepare_log_bytes("bench.log", &image, &FramingParams::default()).expect("decodes");
    let second = prepare_log_bytes(
        "bench2.log",
        &synthetic_log(40, 2),
        &FramingParams::default(),
    )
    .expect("decodes");
    let rows = log.rows();
    eprintln!("{rows} sample rows in {} bytes of log", image.len());
    let dir = tempfile::tempdir().expect("tempdir");
    let mut group = c.benchmark_group("import");
    group.throughput(Throughput::Elements(rows));
    group.sample_size(10);
    let mut n = 0;
    let mut path = || {
        n += 1;
        dir.path().join(format!("bench{n}.db"))
    };
    group.bench_function("commit_log (sample rows)", |b| {
        b.iter_batched(
            || fresh_store(&path()),
            |(mut store, session)| commit(&mut store, session, &log),
            criterion::BatchSize::PerIteration,
        );
    });
    // what `inkine import` does when the file is its alone: the rollback
    // journal, each page written once (the WAL's checkpoint is not timed
    // above, but it is work the machine does)
    group.bench_function("commit_log alone (sample rows)", |b| {
        b.iter_batched(
            || fresh_store(&path()),
            |(mut store, session)| commit_alone(&mut store, session, &log),
            criterion::BatchSize::PerIteration,
        );
    });
    group.throughput(Throughput::Elements(second.rows()));
    group.bench_function("commit_log, second node's card (sample rows)", |b| {
        b.iter_batched(
            || {
                let (mut store, session) = fresh_store(&path());
                commit(&mut store, session, &log);
                (store, session)
            },
            |(mut store, session)| commit(&mut store, session, &second),
            criterion::BatchSize::PerIteration,
        );
    });
    // as a second `inkine import` finds the file: the first card's WAL
    // checkpointed when its command closed the database
    group.bench_function("commit_log alone, second node's card (sample rows)", |b| {
        b.iter_batched(
            || {
                let p = path();
                let (mut store, session) = fresh_store(&p);
                commit(&mut store, session, &log);
                if std::env::var_os("INKINE_BENCH_MEMORY").is_none() {
                    drop(store);
                    store = Store::open(&p).expect("reopen");
                }
                (store, session)
            },
            |(mut store, session)| commit_alone(&mut store, session, &second),
            criterion::BatchSize::PerIteration,
        );
    });
    group.finish();
    let mut prep = c.benchmark_group("prepare");
    prep.throughput(Throughput::Bytes(image.len() as u64));
    prep.sample_size(10);
    prep.bench_function("prepare_log (decode + frame, bytes)", |b| {
        b.iter(|| prepare_log_bytes("bench.log", &image, &FramingParams::default()).expect("ok"))
    });
    prep.bench_function("decode only (bytes)", |b| {
        b.iter(|| {
            inkine_protocol::LogDecoder::new(&image[..])
                .finish()
                .expect("ok")
        })
    });
    prep.finish();
}

criterion_group!(benches, bench_import);
criterion_main!(benches);
