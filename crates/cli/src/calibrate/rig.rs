//! `inkine node calibrate ID --rig SHEET...` and `inkine session align`:
//! a node's calibration fitted from its bench recordings (SD images with
//! the operator's step sheets, `inkine_calib::rig`), and each node's
//! placement on its segment measured from the standing alignment pose
//! (`inkine_calib::procedure::align_node`): the first a new calibration
//! version of the node, the second the session's own mounting version.

use super::store_model;
use crate::args::{NodeCalibrateArgs, SessionAlign};
use crate::output::{json, table};
use crate::people::open;
use anyhow::Context;
use inkine_calib::procedure::{AlignmentSettings, align_node};
use inkine_calib::rig::ChannelFit;
use inkine_calib::{
    NodeCalibration, RigRecording, RigSettings, RigSheet, StreamSettings, assemble_node_stream,
    fit_rig,
};
use inkine_protocol::{Record, TimedRecord, decode_all};
use inkine_store::{SessionId, Source, SourceFile};
use serde::Serialize;
use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Component, Path, PathBuf};

/// The pose is held still; its first half second is the node settling.
const SETTLE_MS: u64 = 500;

/// The largest SD image read, bytes (4 GiB). A rig or alignment-pose card
/// holds minutes of recording, a few MB; the bound is far above any of them
/// and keeps a wrong file (a disk image, a device) from being read whole
/// into memory.
const MAX_IMAGE_BYTES: u64 = 4 << 30;

/// An SD image decoded: a regular file of at most [`MAX_IMAGE_BYTES`],
/// checked before anything is read.
/// An SD image decoded, and where it came from (its hash).
fn read_image(file: &Path) -> anyhow::Result<(Vec<TimedRecord>, SourceFile)> {
    let name = file.display().to_string();
    let f = std::fs::File::open(file).with_context(|| name.clone())?;
    let meta = f.metadata().with_context(|| name.clone())?;
    // a device or a FIFO has no size to check and may never end
    if !meta.is_file() {
        anyhow::bail!("{name}: not a regular file");
    }
    if meta.len() > MAX_IMAGE_BYTES {
        anyhow::bail!(
            "{name}: {} bytes, more than the {MAX_IMAGE_BYTES} bytes (4 GiB) an SD log image is read up to",
            meta.len()
        );
    }
    // the size said may be wrong (a file growing, a /proc file saying 0):
    // never read past the bound either way
    let mut bytes = Vec::new();
    f.take(MAX_IMAGE_BYTES + 1)
        .read_to_end(&mut bytes)
        .with_context(|| name.clone())?;
    if bytes.len() as u64 > MAX_IMAGE_BYTES {
        anyhow::bail!(
            "{name}: more than the {MAX_IMAGE_BYTES} bytes (4 GiB) an SD log image is read up to"
        );
    }
    let (records, _) =
        decode_all(&bytes[..]).with_context(|| format!("{name}: not an SD log image"))?;
    Ok((records, crate::provenance::source_file(file, &bytes)))
}

/// The image a sheet names, as a path to open. The sheet is data, possibly
/// from someone else: unless `outside` allows it, its image must lie in the
/// sheet's folder (no absolute path, no `..`, and no symbolic link leading
/// out), so that a sheet cannot make the command read any file.
fn sheet_image(name: &str, file: &Path, image: &Path, outside: bool) -> anyhow::Result<PathBuf> {
    let folder = file
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or_else(|| Path::new("."));
    let joined = folder.join(image);
    if outside {
        return Ok(joined);
    }
    let refuse = |why: &str| {
        anyhow::anyhow!(
            "{name}: its image {} {why}, outside the sheet's folder (--allow-images-outside reads it anyway)",
            image.display()
        )
    };
    let plain = image
        .components()
        .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    if image.is_absolute() || !plain {
        return Err(refuse("is an absolute path or goes up with `..`"));
    }
    let folder = folder.canonicalize().with_context(|| name.to_string())?;
    let real = joined
        .canonicalize()
        .with_context(|| format!("{name}: its image {}", joined.display()))?;
    if !real.starts_with(&folder) {
        return Err(refuse(&format!("leads to {}", real.display())));
    }
    Ok(joined)
}

/// One sheet read, with its image decoded.
struct Loaded {
    name: String,
    sheet: RigSheet,
    image: PathBuf,
    records: Vec<TimedRecord>,
    /// The sheet's and the image's hashes.
    sources: [SourceFile; 2],
}

fn load_sheet(file: &Path, outside: bool) -> anyhow::Result<Loaded> {
    let name = file.display().to_string();
    let text = std::fs::read_to_string(file).with_context(|| name.clone())?;
    let sheet: RigSheet =
        serde_json::from_str(&text).with_context(|| format!("{name}: not a rig step sheet"))?;
    let image = sheet_image(&name, file, &sheet.image, outside)?;
    let (records, image_source) =
        read_image(&image).with_context(|| format!("{name}: its image"))?;
    Ok(Loaded {
        sources: [
            crate::provenance::source_file(file, text.as_bytes()),
            image_source,
        ],
        name,
        sheet,
        image,
        records,
    })
}

/// What `node calibrate --rig --json` prints.
#[derive(Debug, Serialize)]
struct RigOutput<'a> {
    node: u8,
    hardware_revision: u32,
    sheets: Vec<&'a str>,
    images: Vec<&'a Path>,
    channels: &'a [ChannelFit],
    calibration: &'a NodeCalibration,
}

/// `inkine node calibrate ID --rig SHEET...`
pub fn node(db: &Path, a: &NodeCalibrateArgs) -> anyhow::Result<()> {
    let loaded = a
        .rig
        .iter()
        .map(|f| load_sheet(f.as_path(), a.allow_images_outside))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if let Some(l) = loaded.iter().find(|l| l.sheet.node != a.id) {
        anyhow::bail!(
            "{}: the sheet is for node {}, not node {}",
            l.name,
            l.sheet.node,
            a.id
        );
    }
    let recordings: Vec<RigRecording<'_>> = loaded
        .iter()
        .map(|l| RigRecording {
            name: &l.name,
            sheet: &l.sheet,
            records: &l.records,
        })
        .collect();
    let fit =
        fit_rig(&recordings, &RigSettings::default()).with_context(|| format!("node {}", a.id))?;
    let mut cal = fit.calibration;
    if let Some(rev) = a.hw_rev {
        cal.hardware_revision = rev;
    }
    let mut store = open(db)?;
    // The sensors were calibrated; how the node sits on its segment was not.
    if store.nodes()?.iter().any(|n| n.id == a.id)
        && let Some(old) = store.node_model::<NodeCalibration>(a.id)?
    {
        cal.mounting = old.mounting;
    }
    let files = loaded.iter().flat_map(|l| l.sources.clone()).collect();
    let source = Source {
        how: "rig".into(),
        files,
    };
    let version = store_model(&mut store, &cal, &source)?;
    if a.json {
        return json(&RigOutput {
            node: cal.node,
            hardware_revision: cal.hardware_revision,
            sheets: loaded.iter().map(|l| l.name.as_str()).collect(),
            images: loaded.iter().map(|l| l.image.as_path()).collect(),
            channels: &fit.channels,
            calibration: &cal,
        });
    }
    say!(
        "node {}: calibration fitted from {} rig recording{} and stored (version {version})",
        cal.node,
        loaded.len(),
        if loaded.len() == 1 { "" } else { "s" }
    );
    let rows: Vec<Vec<String>> = fit
        .channels
        .iter()
        .map(|c| {
            vec![
                c.sensor.name().to_string(),
                inkine_calib::model::AXIS_NAMES[c.axis.min(2)].to_string(),
                c.procedure.to_string(),
                format!("{:.5}", c.channel.slope_counts_per_si),
                c.sensor.unit().to_string(),
                format!("{:.2}", c.channel.offset_counts),
                c.channel
                    .offset_sigma_counts
                    .map_or_else(|| "-".into(), |s| format!("{s:.2}")),
                if c.steps_excluded > 0 {
                    format!("{} (+{} saturated)", c.steps_used, c.steps_excluded)
                } else {
                    c.steps_used.to_string()
                },
                format!("{:.3}", c.precision_pct),
            ]
        })
        .collect();
    table(
        &[
            "sensor",
            "axis",
            "procedure",
            "slope_counts_per_si",
            "per",
            "offset_counts",
            "sigma",
            "steps",
            "precision_%",
        ],
        &rows,
    );
    crate::provenance::print_flag_list(&inkine_pipeline::plausibility::fit_flags(
        cal.node,
        &fit.channels,
    ));
    Ok(())
}

/// One node's measured placement.
#[derive(Debug, Serialize)]
struct Aligned {
    node: u8,
    segment: String,
    image: PathBuf,
    /// Node to segment, `[w, x, y, z]`.
    segment_from_node_wxyz: [f64; 4],
    deviation_from_nominal_deg: f64,
    tilt_disagreement_deg: f64,
    compass_spread_deg: f64,
    samples: usize,
    /// The alignment's quality flags.
    flags: Vec<inkine_store::QualityFlag>,
}

/// `inkine session align SESSION --pose IMAGES...`: each node's mounting
/// measured with the session's calibration of it and stored as the
/// session's own mounting version; other sessions keep theirs.
pub fn align(db: &Path, a: &SessionAlign) -> anyhow::Result<()> {
    let mut store = open(db)?;
    let session = store.session(SessionId(a.session))?;
    let placed = session.info.placement.nodes();
    let mut flags = Vec::new();
    // Standing, arms hanging: every segment in its neutral orientation, the
    // segment frame (ISB: X anterior, Y proximal, Z right) to the world.
    let world_from_segment = inkine_fusion::frames::world::isb_from_segment().inverse();
    let mut done = Vec::new();
    let mut seen = BTreeSet::new();
    for file in &a.pose {
        let name = file.display().to_string();
        let (records, pose_source) = read_image(file)?;
        let nodes: BTreeSet<u8> = records
            .iter()
            .filter(|r| matches!(r.record, Record::High(_)))
            .map(|r| r.node)
            .collect();
        if nodes.is_empty() {
            anyhow::bail!("{name}: no IMU records");
        }
        for n in nodes {
            if !seen.insert(n) {
                anyhow::bail!("{name}: node {n} is in more than one pose image");
            }
            let segment = placed
                .iter()
                .find(|&&(_, id)| id == n)
                .map(|(s, _)| s.to_string())
                .ok_or_else(|| {
                    anyhow::anyhow!("{name}: node {n} is not placed in session {}", a.session)
                })?;
            // the session's calibration of the node (recorded now if it had none)
            let inputs = inkine_pipeline::inputs::resolve(
                &mut store,
                session.id,
                [n],
                inkine_pipeline::InputChoice::Recorded,
            )
            .with_context(|| name.clone())?;
            crate::provenance::print_changes(session.id, &inputs.changes);
            let mut model: NodeCalibration = inputs
                .nodes
                .get(&n)
                .map(|i| (*i.model).clone())
                .with_context(|| format!("{name}: node {n} has no calibration"))?;
            let mine: Vec<TimedRecord> = records.iter().filter(|r| r.node == n).cloned().collect();
            let stream = assemble_node_stream(&mine, &model, &StreamSettings::default())
                .with_context(|| name.clone())?;
            let start = stream.start_ms().unwrap_or(0) + SETTLE_MS;
            let from = stream.samples.partition_point(|s| s.time_ms < start);
            let what = format!("{name}: node {n} ({segment})");
            let al = align_node(
                &what,
                &stream.samples[from..],
                &world_from_segment,
                &AlignmentSettings::default(),
            )?;
            model.mounting.measured_segment_from_node = Some(al.segment_from_node);
            let q = al.segment_from_node;
            let aligned = Aligned {
                node: n,
                segment,
                image: file.clone(),
                segment_from_node_wxyz: [q.w, q.i, q.j, q.k],
                deviation_from_nominal_deg: model
                    .mounting
                    .deviation_from_nominal_rad()
                    .unwrap_or(0.0)
                    .to_degrees(),
                tilt_disagreement_deg: al.tilt_disagreement_rad.to_degrees(),
                compass_spread_deg: al.compass_spread_rad.to_degrees(),
                samples: al.samples,
                flags: inkine_pipeline::plausibility::mounting_flags(n, &model.mounting, &al),
            };
            let source = Source {
                how: "alignment pose".into(),
                files: vec![pose_source.clone()],
            };
            let id = store.add_mounting(
                n,
                Some(session.id),
                &model.mounting,
                Some(&aligned),
                &source,
            )?;
            store.set_session_mounting(session.id, id)?;
            flags.extend(aligned.flags.iter().cloned());
            done.push(aligned);
        }
    }
    store.replace_session_flags(session.id, inkine_store::FlagScope::Mounting, &flags)?;
    if a.json {
        return json(&done);
    }
    say!(
        "session {}: {} node{} aligned",
        a.session,
        done.len(),
        if done.len() == 1 { "" } else { "s" }
    );
    let rows: Vec<Vec<String>> = done
        .iter()
        .map(|d| {
            vec![
                d.node.to_string(),
                d.segment.clone(),
                format!("{:.1}", d.deviation_from_nominal_deg),
                format!("{:.2}", d.tilt_disagreement_deg),
                format!("{:.2}", d.compass_spread_deg),
                d.samples.to_string(),
            ]
        })
        .collect();
    table(
        &[
            "node",
            "segment",
            "off_nominal_deg",
            "compass_tilt_off_deg",
            "compass_spread_deg",
            "samples",
        ],
        &rows,
    );
    crate::provenance::print_flag_list(&flags);
    Ok(())
}
