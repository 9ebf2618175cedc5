//! Checks a run of the RP2040 firmware in rp2040js (`rp2040/emu/run.mjs`):
//! decodes the UART block stream with the host protocol crate and verifies
//! every sample against what the emulator fed, in order and at the right
//! node time, then replays the same sensor answers through the host port and
//! requires the same bytes.
//!
//! usage: `cargo run -p inkine-firmware --example emu_check -- <out-dir>`

use inkine_firmware::drivers::hmc6343::{Heading, triple_from_bytes};
use inkine_firmware::host::{SensorFeed, record_session};
use inkine_firmware::{AnalogChannel, Axis, NodeConfig};
use inkine_protocol::decoder::BlockProblem;
use inkine_protocol::{
    BLOCK_LEN, CompassRecord, ImuRecord, Meta, MetaRecord, Record, RecordKind, decode_all,
};
use std::collections::BTreeMap;
use std::process::ExitCode;

/// What the emulator answered: ADC values by (ms, channel), compass answers
/// by request ms.
#[derive(Default, Clone)]
struct Trace {
    adc: BTreeMap<(u64, usize), u16>,
    reads_per_ms: BTreeMap<u64, usize>,
    answers: BTreeMap<u64, (u8, [u8; 6])>,
    requests: BTreeMap<u64, u8>,
}

fn parse_trace(text: &str) -> Result<Trace, String> {
    let mut t = Trace::default();
    for (n, line) in text.lines().enumerate() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let num = |i: usize| -> Result<i64, String> {
            f.get(i)
                .and_then(|s| s.parse::<i64>().ok())
                .ok_or_else(|| format!("trace line {}: bad field {i}: {line}", n + 1))
        };
        match f.first().copied() {
            Some("adc") => {
                let (ms, ch, v) = (num(1)? as u64, num(2)?, num(3)? as u16);
                if !(0..12).contains(&ch) {
                    return Err(format!("trace line {}: conversion of no channel", n + 1));
                }
                if t.adc.insert((ms, ch as usize), v).is_some() {
                    return Err(format!("ms {ms}: channel {ch} converted twice"));
                }
                *t.reads_per_ms.entry(ms).or_default() += 1;
            }
            Some("req") => {
                t.requests.insert(num(1)? as u64, num(2)? as u8);
            }
            Some("ans") => {
                let ms = num(1)? as u64;
                let mut b = [0u8; 6];
                for (i, x) in b.iter_mut().enumerate() {
                    *x = num(2 + i)? as u8;
                }
                let cmd = *t.requests.get(&ms).ok_or("answer without request")?;
                t.answers.insert(ms, (cmd, b));
            }
            None => {}
            Some(other) => return Err(format!("trace line {}: unknown {other}", n + 1)),
        }
    }
    Ok(t)
}

/// The emulator's answers as a host-port sensor feed.
struct TraceFeed(Trace);

impl SensorFeed for TraceFeed {
    fn adc(&mut self, c: AnalogChannel, t_us: u64) -> u16 {
        self.0
            .adc
            .get(&(t_us / 1000, c.index()))
            .copied()
            .unwrap_or(0)
    }
    fn compass(&mut self, t_us: u64) -> Heading {
        self.0
            .answers
            .get(&(t_us / 1000))
            .map(|(_, b)| Heading::from_bytes(*b))
            .unwrap_or_default()
    }
    fn magnetometer(&mut self, t_us: u64) -> [i16; 3] {
        self.0
            .answers
            .get(&(t_us / 1000))
            .map(|(_, b)| triple_from_bytes(*b))
            .unwrap_or_default()
    }
}

/// The high-range record fed in millisecond `t` (channels 0..6).
fn high(trace: &Trace, t: u64) -> Option<ImuRecord> {
    let v = |ch: usize| trace.adc.get(&(t, ch)).copied();
    Some(ImuRecord {
        gyro: [v(0)?, v(1)?, v(2)?],
        acc: [v(3)?, v(4)?, v(5)?],
        timestamp_ms: t as u16,
    })
}

fn low(trace: &Trace, t: u64) -> Option<ImuRecord> {
    let v = |ch: usize, t: u64| trace.adc.get(&(t, ch)).copied();
    let times = [t - 2, t - 1, t];
    let g = |a: Axis| v(6 + a.index(), times[a.index()]);
    let a = |a: Axis| v(9 + a.index(), times[a.index()]);
    Some(ImuRecord {
        gyro: [g(Axis::X)?, g(Axis::Y)?, g(Axis::Z)?],
        acc: [a(Axis::X)?, a(Axis::Y)?, a(Axis::Z)?],
        timestamp_ms: t as u16,
    })
}

fn check(dir: &str) -> Result<String, String> {
    let stream = std::fs::read(format!("{dir}/stream.bin")).map_err(|e| e.to_string())?;
    let text = std::fs::read_to_string(format!("{dir}/trace.txt")).map_err(|e| e.to_string())?;
    let trace = parse_trace(&text)?;
    let (recs, acc) = decode_all(&stream[..]).map_err(|e| e.to_string())?;
    // The emulator may stop in the middle of a block on the wire.
    let complete = stream.len() / BLOCK_LEN;
    for issue in &acc.issues {
        let at_end = issue.offset == (complete * BLOCK_LEN) as u64;
        if !(issue.problem == BlockProblem::Truncated && at_end) {
            return Err(format!("stream issue: {issue:?}"));
        }
    }
    let node = acc.nodes.get(&1).ok_or("no blocks from node 1")?;
    if node.missing_sequences != 0 || node.records_lost_on_node != 0 {
        return Err(format!("node lost data: {node:?}"));
    }
    let highs: Vec<(u64, ImuRecord)> = recs
        .iter()
        .filter_map(|r| match r.record {
            Record::High(h) => Some((r.time_ms, h)),
            _ => None,
        })
        .collect();
    let (first, last) = match (highs.first(), highs.last()) {
        (Some(a), Some(b)) => (a.0, b.0),
        _ => return Err("no high-range records".into()),
    };
    // Every millisecond from the first to the last, in order, exactly as fed.
    for (i, (t, h)) in highs.iter().enumerate() {
        if *t != first + i as u64 {
            return Err(format!(
                "high record {i} at {t} ms, expected {}",
                first + i as u64
            ));
        }
        let want = high(&trace, *t).ok_or(format!("no conversions fed at {t} ms"))?;
        if *h != want {
            return Err(format!("high record at {t} ms: {h:?}, fed {want:?}"));
        }
        // Six high-range plus two low-range conversions per tick.
        if trace.reads_per_ms.get(t) != Some(&8) {
            return Err(format!(
                "{t} ms: {:?} conversions",
                trace.reads_per_ms.get(t)
            ));
        }
    }
    // No tick converted anything that was not logged (up to the last block).
    let unlogged = trace.reads_per_ms.keys().filter(|&&t| t < first).count();
    if unlogged != 0 {
        return Err(format!(
            "{unlogged} ms of conversions before the first record"
        ));
    }
    // Low-range records every 3 ms, at counter values ≡ 2 (mod 3).
    let lows: Vec<(u64, ImuRecord)> = recs
        .iter()
        .filter_map(|r| match r.record {
            Record::Low(l) => Some((r.time_ms, l)),
            _ => None,
        })
        .collect();
    // A record of the last high record's tick may sit in the next block,
    // not yet streamed: compare the times before it.
    let before_last = |v: &[u64]| v.iter().copied().filter(|&t| t < last).collect::<Vec<_>>();
    let want_lows: Vec<u64> = (first + 2..last).filter(|t| t % 3 == 2).collect();
    if before_last(&lows.iter().map(|l| l.0).collect::<Vec<_>>()) != want_lows {
        return Err(format!(
            "low records at the wrong times: {} of {}",
            lows.len(),
            want_lows.len()
        ));
    }
    for (t, l) in &lows {
        let want = low(&trace, *t).ok_or("low conversions missing")?;
        if *l != want {
            return Err(format!("low record at {t} ms: {l:?}, fed {want:?}"));
        }
    }
    // The compass: requested at multiples of 150 ms, stamped at RxData (+5)
    // with the answer to that request.
    let compass: Vec<(u64, CompassRecord)> = recs
        .iter()
        .filter_map(|r| match r.record {
            Record::Compass(c) => Some((r.time_ms, c)),
            _ => None,
        })
        .collect();
    let want_compass: Vec<u64> = (first + 5..last).filter(|t| t % 150 == 5).collect();
    if before_last(&compass.iter().map(|c| c.0).collect::<Vec<_>>()) != want_compass {
        return Err(format!("compass records at the wrong times: {compass:?}"));
    }
    for (t, c) in &compass {
        let (cmd, b) = trace
            .answers
            .get(&(t - 5))
            .ok_or(format!("no compass answer for {t}"))?;
        let h = Heading::from_bytes(*b);
        let want = CompassRecord {
            heading_decideg: h.heading_decideg,
            pitch_decideg: h.pitch_decideg,
            roll_decideg: h.roll_decideg,
            timestamp_ms: *t as u16,
        };
        if *cmd != 0x50 || *c != want {
            return Err(format!("compass at {t} ms: {c:?}, fed {want:?}"));
        }
    }
    let metas = recs
        .iter()
        .filter(|r| r.record.kind() == RecordKind::Meta)
        .count();
    let start_ms = recs
        .iter()
        .find_map(|r| match r.record {
            Record::Meta(MetaRecord {
                meta: Meta::Config { .. },
                ..
            }) => Some(r.time_ms),
            _ => None,
        })
        .ok_or("no configuration records")?;
    if start_ms + 1 != first {
        return Err(format!(
            "sampling started at {start_ms} but slot 0 is {first}"
        ));
    }

    // The same answers through the host port give the same bytes.
    let image = record_session(
        TraceFeed(trace),
        NodeConfig::new(1),
        start_ms,
        last - start_ms + 200,
        &[],
    );
    let n = complete * BLOCK_LEN;
    if image.len() < n || image[..n] != stream[..n] {
        let first_diff = (0..n.min(image.len()))
            .find(|&i| image[i] != stream[i])
            .unwrap_or(n.min(image.len()));
        return Err(format!(
            "host port image differs from the MCU stream at byte {first_diff} (block {})",
            first_diff / BLOCK_LEN
        ));
    }
    Ok(format!(
        "emulator stream OK: {complete} blocks, {} high ({first}..={last} ms), {} low, {} compass, \
         {metas} meta records, all as fed; host port image identical for all {complete} blocks",
        highs.len(),
        lows.len(),
        compass.len()
    ))
}

fn main() -> ExitCode {
    let Some(dir) = std::env::args().nth(1) else {
        eprintln!("usage: emu_check <emulator out-dir>");
        return ExitCode::from(2);
    };
    match check(&dir) {
        Ok(summary) => {
            println!("{summary}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("emulator check FAILED: {e}");
            ExitCode::FAILURE
        }
    }
}
