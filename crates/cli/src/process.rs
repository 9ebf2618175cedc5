//! `inkine process`: a session's cards through import, calibrate and fuse
//! in one pass, with the results of `import`, `calibrate --session` and
//! `fuse --session` run one after the other (tested table by table).
//!
//! What the pass saves is the database's work, the day's bottleneck: the
//! cards' framed samples are decoded once and kept, so calibration and
//! fusion start from them instead of reading them back; each gesture's
//! nodes are calibrated and the gesture fused in the same round; the
//! database writes one round while the cores compute the next, a round per
//! transaction; and, when nothing is read back, through SQLite's rollback
//! journal (`Store::alone`), so each page is written once.

use crate::args::{FusionModeArg, ProcessArgs};
use crate::calibrate::{Calibrated, NodeResult, RawNode, node_models, write_round};
use crate::fuse::{self, FuseOutput, FusedGesture, Skipped};
use crate::import::{FileResult, commit_files, framing_params, prepare_files};
use crate::output::{json, progress};
use crate::people::open;
use anyhow::Context;
use inkine_calib::NodeCalibration;
use inkine_fusion::skeleton::{Handedness, Skeleton};
use inkine_store::import::NodeSamples;
use inkine_store::{
    FramingParams, Gesture, GestureId, GestureType, PreparedLog, Session, SessionId, Store,
};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::mpsc;

/// What `process` did.
#[derive(Debug, Serialize)]
pub struct ProcessOutput {
    /// Each card's import.
    pub imports: Vec<FileResult>,
    /// Each node's calibration.
    pub calibrated: Vec<NodeResult>,
    /// The fusion.
    pub fuse: FuseOutput,
}

/// The stages of the pass, for progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Writing the cards' samples (sample rows).
    Import,
    /// Calibrating and fusing (gestures).
    Fuse,
}

/// Where a gesture-node's raw samples come from.
enum Source<'a> {
    /// A card of this pass, as framed.
    Framed(&'a NodeSamples),
    /// The database (an import before this pass), read when its round comes.
    Stored(GestureId),
    /// The database, read beforehand (a database without a second connection).
    Read(RawNode),
}

/// One gesture of the session, by number (a new gesture has no id until
/// its import is written), with where each node's samples come from.
struct Work<'a> {
    number: u32,
    nodes: Vec<(u8, Source<'a>)>,
}

/// A gesture-node's calibrated rows: (stream rows, low rows).
type CalibratedRows = (
    Vec<inkine_store::CalibSample>,
    Vec<inkine_store::CalibSample>,
);

/// The session's skeleton, or why it has none.
type Body = anyhow::Result<(Skeleton, Handedness)>;

/// One gesture's results: its nodes' calibrated rows, and the fusion.
struct Done {
    number: u32,
    /// Its nodes' calibrated rows, as `calibrate` writes them.
    calibrated: Vec<(u8, CalibratedRows)>,
    /// The fusion, or why it failed.
    fused: anyhow::Result<fuse::Fused>,
}

/// Rounds computed ahead of the writer at most: the cores calibrate and
/// fuse while the cards are written, and memory stays bounded.
const AHEAD: usize = 2;

/// Imports `files` into `session`, then calibrates and fuses every gesture
/// of the session (from the cards as decoded, and from the database what
/// was imported before) and rebuilds its summaries. Every node needs a
/// stored calibration; that is checked, like the files, before anything is
/// written. A gesture that cannot be fused is skipped, as `fuse` does; one
/// that cannot be calibrated stops the pass, as `calibrate` does (what was
/// written stays: the imports, and the rounds of gestures before it).
///
/// The cores calibrate and fuse from the decoded cards while this thread
/// writes them, then the results in gesture order, a few rounds behind.
pub fn process_session(
    store: &mut Store,
    session: SessionId,
    files: &[PathBuf],
    params: &FramingParams,
    gesture_type: GestureType,
    mode: FusionModeArg,
    progress: &mut dyn FnMut(Stage, u64, u64),
) -> anyhow::Result<ProcessOutput> {
    store.session(session)?;
    let prepared = prepare_files(files, params)?;
    process_prepared(store, session, &prepared, gesture_type, mode, progress)
}

/// [`process_session`] of cards already decoded and framed ([`prepare_files`]).
pub fn process_prepared(
    store: &mut Store,
    session: SessionId,
    prepared: &[PreparedLog],
    gesture_type: GestureType,
    mode: FusionModeArg,
    progress: &mut dyn FnMut(Stage, u64, u64),
) -> anyhow::Result<ProcessOutput> {
    let session = store.session(session)?;
    let mut reader = store.reader()?;
    let work = plan(store, reader.is_some(), &session, prepared)?;
    let reads = work
        .iter()
        .any(|w| w.nodes.iter().any(|(_, s)| matches!(s, Source::Stored(_))));
    if !reads {
        reader = None;
    }
    let models = node_models(
        store,
        work.iter().flat_map(|w| w.nodes.iter().map(|&(n, _)| n)),
    )?;
    let body = fuse::skeleton_of(store, &session);
    let total = work.len() as u64;
    // The writer is the pass's bottleneck: computing on every core starved it
    // of one, so the computation leaves it one (on one core, it takes turns).
    let compute = match std::thread::available_parallelism().map_or(1, |n| n.get()) {
        n if n > 1 => rayon::ThreadPoolBuilder::new()
            .num_threads(n - 1)
            .build()
            .ok(),
        _ => None,
    };
    let (send, results) = mpsc::sync_channel::<anyhow::Result<Vec<Done>>>(AHEAD);
    let job = |store: &mut Store| {
        std::thread::scope(|scope| {
            let (session, models, body, prepared, compute) =
                (&session, &models, &body, prepared, &compute);
            scope.spawn(move || {
                let mut work = work.into_iter();
                loop {
                    let round: Vec<Work<'_>> = work.by_ref().take(fuse::ROUND).collect();
                    if round.is_empty() {
                        break;
                    }
                    let run = || compute_round(round, reader.as_mut(), session, models, body, mode);
                    let done = match compute {
                        Some(pool) => pool.install(run),
                        None => run(),
                    };
                    // a closed channel: the writer stopped, and says why
                    if send.send(done).is_err() {
                        break;
                    }
                }
            });
            // the writers check their parents: no per-row checks in between
            store.bulk(move |store| {
                let imports =
                    commit_files(store, session.id, prepared, gesture_type, &mut |d, t| {
                        progress(Stage::Import, d, t)
                    })?;
                let gestures: BTreeMap<u32, Gesture> = store
                    .gestures(session.id)?
                    .into_iter()
                    .map(|g| (g.number, g))
                    .collect();
                let mut node_results: BTreeMap<u8, NodeResult> = BTreeMap::new();
                let (mut fused, mut skipped) = (Vec::<FusedGesture>::new(), Vec::<Skipped>::new());
                let mut done = 0;
                for round in results {
                    let round = round?;
                    let n = round.len() as u64;
                    // a round in one transaction: a commit is an fsync or two
                    store.batch(|store| -> anyhow::Result<()> {
                        for d in round {
                            let g = gestures.get(&d.number).with_context(|| {
                                format!("gesture {} was not imported", d.number)
                            })?;
                            let (nodes, rows): (Vec<u8>, Calibrated) =
                                d.calibrated.into_iter().unzip();
                            let which: Vec<(GestureId, u8)> =
                                nodes.into_iter().map(|n| (g.id, n)).collect();
                            write_round(store, &which, rows, &mut node_results)?;
                            fuse::write_results(
                                store,
                                vec![(g.clone(), d.fused)],
                                &mut fused,
                                &mut skipped,
                            )?;
                        }
                        Ok(())
                    })?;
                    done += n;
                    progress(Stage::Fuse, done, total);
                }
                fuse::summarise_sessions(store, std::slice::from_ref(session))?;
                skipped.sort_by_key(|s| s.gesture.0);
                Ok(ProcessOutput {
                    imports,
                    calibrated: node_results.into_values().collect(),
                    fuse: FuseOutput { fused, skipped },
                })
            })
        })
    };
    // Nothing is read back when every sample comes from the cards: the file
    // is the writer's alone, and each page is written once.
    if reads { job(store) } else { store.alone(job) }
}

/// The session's gestures by number, each node's samples from this pass's
/// cards or, imported before, from the database. A card imported before
/// (the same bytes) is read from the database too: its stored framing may
/// not be this pass's. Without a second connection (a database in memory)
/// the stored samples are read here.
fn plan<'a>(
    store: &Store,
    has_reader: bool,
    session: &Session,
    prepared: &'a [PreparedLog],
) -> anyhow::Result<Vec<Work<'a>>> {
    let mut by_number: BTreeMap<u32, BTreeMap<u8, Source<'a>>> = BTreeMap::new();
    for g in store.gestures(session.id)? {
        for &n in &g.nodes {
            let source = if has_reader {
                Source::Stored(g.id)
            } else {
                Source::Read(RawNode::load(store, g.id, n)?)
            };
            by_number.entry(g.number).or_default().insert(n, source);
        }
    }
    for log in prepared {
        if store.import_by_hash(&log.sha256)?.is_some() {
            continue;
        }
        for g in &log.gestures {
            let nodes = by_number.entry(g.number).or_default();
            for (&n, samples) in &g.nodes {
                // a second source of one gesture-node is refused when written
                nodes.entry(n).or_insert(Source::Framed(samples));
            }
        }
    }
    Ok(by_number
        .into_iter()
        .map(|(number, nodes)| Work {
            number,
            nodes: nodes.into_iter().collect(),
        })
        .collect())
}

/// Calibrates every node of a round's gestures and fuses each gesture, on
/// every core; the stored samples are read first, on `reader`.
fn compute_round(
    round: Vec<Work<'_>>,
    mut reader: Option<&mut Store>,
    session: &Session,
    models: &BTreeMap<u8, NodeCalibration>,
    body: &Body,
    mode: FusionModeArg,
) -> anyhow::Result<Vec<Done>> {
    let mut raw: Vec<(u32, Vec<RawNode>)> = Vec::with_capacity(round.len());
    for w in round {
        let mut nodes = Vec::with_capacity(w.nodes.len());
        for (n, source) in w.nodes {
            nodes.push(match source {
                Source::Framed(samples) => RawNode::from_framed(n, samples),
                Source::Read(r) => r,
                Source::Stored(id) => match reader.as_deref_mut() {
                    Some(reader) => RawNode::load(reader, id, n)?,
                    None => anyhow::bail!("gesture {id}: no connection to read node {n} on"),
                },
            });
        }
        raw.push((w.number, nodes));
    }
    raw.into_par_iter()
        .map(|(number, nodes)| {
            // each node's stream once, for its calibrated rows and the fusion
            let streams = nodes
                .iter()
                .map(|r| {
                    let model = &models[&r.node];
                    let stream = r.stream(model)?;
                    let rows = r.calibrated_rows(model, &stream.0, &stream.1);
                    Ok((r.node, rows, stream))
                })
                .collect::<anyhow::Result<Vec<_>>>()
                .with_context(|| format!("gesture number {number}"))?;
            drop(nodes);
            let mut calibrated = Vec::with_capacity(streams.len());
            let mut timed = BTreeMap::new();
            for (node, rows, stream) in streams {
                calibrated.push((node, rows));
                timed.insert(node, stream);
            }
            let fused = fuse_input(timed, session, body).and_then(|p| fuse::fuse_one(&p, mode));
            Ok(Done {
                number,
                calibrated,
                fused,
            })
        })
        .collect()
}

/// A gesture's calibrated streams put in chain order, with their segments,
/// on the session's skeleton, ready to fuse.
fn fuse_input(
    mut streams: BTreeMap<u8, fuse::TimedStream>,
    session: &Session,
    body: &Body,
) -> anyhow::Result<fuse::Prepared> {
    let body = body.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))?;
    let present: Vec<u8> = streams.keys().copied().collect();
    let chain = fuse::chain_nodes(&present, session)?
        .into_iter()
        .map(|(kind, segment, node)| {
            let s = streams
                .remove(&node)
                .with_context(|| format!("no samples of node {node} ({segment})"))?;
            Ok((kind, node, s))
        })
        .collect::<anyhow::Result<_>>()?;
    fuse::prepare_streams(body.0.clone(), body.1, chain)
}

/// `inkine process --session ID FILES...`
pub fn run(db: &std::path::Path, a: &ProcessArgs) -> anyhow::Result<()> {
    let i = &a.import;
    let params = framing_params(i.pre_roll_s, i.max_len_s)?;
    let mut store = open(db)?;
    let bar = progress(0, "importing");
    let mut stage = Stage::Import;
    // as `process_session`, with the cards checked between decoding and writing
    let session = SessionId(i.session);
    store.session(session)?;
    let prepared = prepare_files(&i.files, &params)?;
    if !i.all {
        crate::import::refuse_non_sessions(&prepared)?;
    }
    let out = process_prepared(
        &mut store,
        session,
        &prepared,
        i.gesture_type,
        a.mode,
        &mut |s, done, total| {
            if s != stage {
                stage = s;
                bar.set_message("calibrating and fusing");
            }
            bar.set_length(total);
            bar.set_position(done);
        },
    )?;
    bar.finish_and_clear();
    if i.json {
        return json(&out);
    }
    for r in &out.imports {
        crate::import::print_result(r);
    }
    for r in &out.calibrated {
        crate::calibrate::print_node_result(r);
    }
    for s in &out.fuse.skipped {
        eprintln!("inkine: gesture {} skipped: {}", s.gesture, s.reason);
    }
    println!(
        "{} gestures fused ({}), {} skipped",
        out.fuse.fused.len(),
        a.mode.as_str(),
        out.fuse.skipped.len()
    );
    let rows: Vec<_> = out
        .fuse
        .fused
        .iter()
        .map(|f| (f.session, f.number, f.gesture, &f.stats))
        .collect();
    fuse::print_table(&rows);
    Ok(())
}
