//! `inkine log inspect`: the decoder's account of one image, read
//! streaming (a two-hour card is never held in memory).

use crate::args::InspectArgs;
use crate::output::{json, opt, table};
use anyhow::Context;
use inkine_protocol::{Aligner, EventKind, LogDecoder, LossReason, Meta, RecordKind};
use serde::Serialize;
use std::collections::BTreeMap;

/// What one node's blocks held.
#[derive(Debug, Serialize)]
struct NodeReport {
    node: u8,
    blocks: u64,
    high: u64,
    low: u64,
    compass: u64,
    meta: u64,
    first_sequence: Option<u32>,
    last_sequence: Option<u32>,
    missing_sequences: u64,
    records_lost_on_node: BTreeMap<String, u64>,
    gesture_markers: u64,
    other_events: u64,
    beacons: usize,
    first_node_s: Option<f64>,
    last_node_s: Option<f64>,
    span_s: Option<f64>,
    first_base_s: Option<f64>,
    last_base_s: Option<f64>,
    clock_rate_ppm: Option<f64>,
}

/// One damaged or dropped region.
#[derive(Debug, Serialize)]
struct IssueReport {
    offset: u64,
    len: u64,
    node: Option<u8>,
    sequence: Option<u32>,
    problem: &'static str,
    records_kept: bool,
}

/// The whole account.
#[derive(Debug, Serialize)]
struct Report {
    file: String,
    bytes_read: u64,
    blocks_read: u64,
    /// Missing by sequence number.
    blocks_lost: u64,
    /// Second copies dropped; nothing lost.
    blocks_duplicate: u64,
    /// Sectors of bytes neither a block nor blank.
    blocks_garbage: u64,
    records_decoded: u64,
    trailing_blank_bytes: u64,
    /// Why the decoder stopped before the end of the file, if it did.
    stopped: Option<String>,
    /// Sectors not delivered, by reason (the name predates the sequence
    /// count of `blocks_lost` and is kept for the JSON's readers).
    lost_blocks_by_reason: BTreeMap<String, u64>,
    issues: Vec<IssueReport>,
    nodes: Vec<NodeReport>,
}

fn loss_name(r: LossReason) -> String {
    match r {
        LossReason::SdStall => "SD stall".into(),
        LossReason::CardFull => "card full".into(),
        LossReason::CompassTimeout => "compass timeout".into(),
        LossReason::AdcFault => "ADC fault".into(),
        LossReason::Other(c) => format!("code {c}"),
    }
}

/// `inkine log inspect FILE`
pub fn run(a: &InspectArgs) -> anyhow::Result<()> {
    let name = a.file.display().to_string();
    let file = std::fs::File::open(&a.file).with_context(|| name.clone())?;
    let mut decoder = LogDecoder::new(file);
    let mut aligner = Aligner::default();
    let mut losses: BTreeMap<u8, BTreeMap<String, u64>> = BTreeMap::new();
    let mut events: BTreeMap<u8, (u64, u64)> = BTreeMap::new();
    // the columnar path: only the meta records are looked at one by one
    while let Some(block) = decoder.next_columns().with_context(|| name.clone())? {
        let node = block.header().node_id;
        let meta = &block.columns().meta;
        for (i, &time_ms) in meta.time_ms().iter().enumerate() {
            let Some(m) = meta.get(i) else { continue };
            match m.meta {
                Meta::BeaconSync { base_time_ms, .. } => {
                    aligner.add_beacon(node, time_ms, base_time_ms)
                }
                Meta::Loss { reason, count } => {
                    *losses
                        .entry(node)
                        .or_default()
                        .entry(loss_name(reason))
                        .or_default() += u64::from(count);
                }
                Meta::Event { event, .. } => {
                    let e = events.entry(node).or_default();
                    if event == EventKind::NewGesture {
                        e.0 += 1;
                    } else {
                        e.1 += 1;
                    }
                }
                _ => {}
            }
        }
    }
    let account = decoder.finish().with_context(|| name.clone())?;
    if account.blocks_read == 0 {
        anyhow::bail!(
            "{name}: not an inkine log: no valid block in {} bytes",
            account.bytes_read
        );
    }
    let alignment = aligner.finish();
    let nodes = account
        .nodes
        .iter()
        .map(|(&node, n)| {
            let clock = alignment.node(node);
            let base = |t: Option<u64>| Some(clock?.to_base_ms(t?) / 1000.0);
            let (gesture_markers, other_events) = events.get(&node).copied().unwrap_or_default();
            NodeReport {
                node,
                blocks: n.blocks,
                high: n.records(RecordKind::High),
                low: n.records(RecordKind::Low),
                compass: n.records(RecordKind::Compass),
                meta: n.records(RecordKind::Meta),
                first_sequence: n.first_sequence,
                last_sequence: n.last_sequence,
                missing_sequences: n.missing_sequences,
                records_lost_on_node: losses.remove(&node).unwrap_or_default(),
                gesture_markers,
                other_events,
                beacons: clock.map_or(0, |c| c.beacons()),
                first_node_s: n.first_time_ms.map(|t| t as f64 / 1000.0),
                last_node_s: n.last_time_ms.map(|t| t as f64 / 1000.0),
                span_s: n
                    .first_time_ms
                    .zip(n.last_time_ms)
                    .map(|(a, b)| (b - a) as f64 / 1000.0),
                first_base_s: base(n.first_time_ms),
                last_base_s: base(n.last_time_ms),
                clock_rate_ppm: clock.map(|c| (c.global().rate - 1.0) * 1e6),
            }
        })
        .collect();
    let report = Report {
        file: name,
        bytes_read: account.bytes_read,
        blocks_read: account.blocks_read,
        blocks_lost: account.blocks_lost(),
        blocks_duplicate: account.blocks_duplicate(),
        blocks_garbage: account.blocks_garbage(),
        records_decoded: account.records_decoded,
        trailing_blank_bytes: account.trailing_blank_bytes,
        stopped: account.stopped.map(|s| s.to_string()),
        lost_blocks_by_reason: account
            .lost_by_problem()
            .into_iter()
            .map(|(p, n)| (p.name().to_string(), n))
            .collect(),
        issues: account
            .issues
            .iter()
            .map(|i| IssueReport {
                offset: i.offset,
                len: i.len,
                node: i.node,
                sequence: i.sequence,
                problem: i.problem.name(),
                records_kept: i.records_kept(),
            })
            .collect(),
        nodes,
    };
    if a.json {
        return json(&report);
    }
    print(&report, a.issues);
    Ok(())
}

fn print(r: &Report, all_issues: bool) {
    say!(
        "{}: {} bytes, {} blocks read, {} blocks lost, {} records, {} bytes of blank card after the log",
        r.file,
        r.bytes_read,
        r.blocks_read,
        r.blocks_lost,
        r.records_decoded,
        r.trailing_blank_bytes
    );
    if r.blocks_duplicate > 0 || r.blocks_garbage > 0 {
        say!(
            "{} duplicate blocks dropped (nothing lost), {} sectors of damaged or foreign data",
            r.blocks_duplicate,
            r.blocks_garbage
        );
    }
    if let Some(why) = &r.stopped {
        say!("{why}");
    }
    if r.lost_blocks_by_reason.is_empty() {
        say!("no block lost");
    } else {
        say!("sectors not delivered, by reason:");
        for (why, n) in &r.lost_blocks_by_reason {
            say!("  {why:<20} {n}");
        }
    }
    let kept = r.issues.iter().filter(|i| i.records_kept).count();
    if kept > 0 {
        say!("out-of-sequence blocks (records kept): {kept}");
    }
    if all_issues && !r.issues.is_empty() {
        say!("issues:");
        let rows: Vec<Vec<String>> = r
            .issues
            .iter()
            .map(|i| {
                vec![
                    i.offset.to_string(),
                    i.len.to_string(),
                    opt(i.node),
                    opt(i.sequence),
                    i.problem.to_string(),
                ]
            })
            .collect();
        table(&["offset", "bytes", "node", "sequence", "problem"], &rows);
    }
    for n in &r.nodes {
        if !n.records_lost_on_node.is_empty() {
            let parts: Vec<String> = n
                .records_lost_on_node
                .iter()
                .map(|(why, k)| format!("{k} ({why})"))
                .collect();
            say!(
                "node {}: records lost on the node: {}",
                n.node,
                parts.join(", ")
            );
        }
    }
    let f = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.3}"));
    let rows: Vec<Vec<String>> = r
        .nodes
        .iter()
        .map(|n| {
            vec![
                n.node.to_string(),
                n.blocks.to_string(),
                n.high.to_string(),
                n.low.to_string(),
                n.compass.to_string(),
                n.meta.to_string(),
                n.missing_sequences.to_string(),
                n.gesture_markers.to_string(),
                n.beacons.to_string(),
                f(n.first_node_s),
                f(n.span_s),
                f(n.first_base_s),
                f(n.last_base_s),
                n.clock_rate_ppm
                    .map_or_else(|| "-".to_string(), |p| format!("{p:+.1}")),
            ]
        })
        .collect();
    table(
        &[
            "node",
            "blocks",
            "high",
            "low",
            "compass",
            "meta",
            "missing_seq",
            "gestures",
            "beacons",
            "first_node_s",
            "span_s",
            "first_base_s",
            "last_base_s",
            "drift_ppm",
        ],
        &rows,
    );
}
