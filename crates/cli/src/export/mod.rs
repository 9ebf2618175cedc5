//! `inkine export`: CSV of any table or of one gesture's samples; a fused
//! gesture as MCAP for Foxglove (`mcap.rs`) or as OpenSim files
//! (`opensim.rs`), from the segment poses `fuse` stores for them
//! (`inkine_pipeline::poses`). Every file is written through
//! [`crate::output::write_atomically`]: a failed export leaves no file.

pub mod mcap;
pub mod opensim;
pub mod schemas;

use crate::args::{ExportArgs, ExportFormat};
use crate::output::write_out;
use anyhow::bail;
use inkine_store::{CalibTable, Gesture, GestureId, Hand, ImuRange, Store};
use std::io::Write;
use std::path::{Path, PathBuf};

fn gesture_csv(
    store: &Store,
    gesture: GestureId,
    nodes: &[u8],
    data: &str,
    out: &mut dyn Write,
) -> anyhow::Result<u64> {
    let mut n = 0;
    match data {
        "raw" | "low" => {
            let range = if data == "raw" {
                ImuRange::High
            } else {
                ImuRange::Low
            };
            writeln!(
                out,
                "node,sample_index,node_time_ms,base_time_s,gyro_pitch_counts,gyro_roll_counts,gyro_yaw_counts,acc_x_counts,acc_y_counts,acc_z_counts"
            )?;
            for &node in nodes {
                for s in store.raw_imu(gesture, node, range)? {
                    let (g, a) = (s.sample.gyro_counts, s.sample.acc_counts);
                    writeln!(
                        out,
                        "{node},{},{},{},{},{},{},{},{},{}",
                        s.sample_index,
                        s.sample.node_time_ms,
                        s.base_time_s,
                        g[0],
                        g[1],
                        g[2],
                        a[0],
                        a[1],
                        a[2]
                    )?;
                    n += 1;
                }
            }
        }
        "compass" => {
            writeln!(
                out,
                "node,sample_index,sample_number,node_time_ms,base_time_s,heading_decideg,pitch_decideg,roll_decideg"
            )?;
            for &node in nodes {
                for (number, s) in store.raw_compass(gesture, node)? {
                    let c = s.sample;
                    writeln!(
                        out,
                        "{node},{},{number},{},{},{},{},{}",
                        s.sample_index,
                        c.node_time_ms,
                        s.base_time_s,
                        c.heading_decideg,
                        c.pitch_decideg,
                        c.roll_decideg
                    )?;
                    n += 1;
                }
            }
        }
        "calib" | "calib-low" => {
            let table = if data == "calib" {
                CalibTable::Stream
            } else {
                CalibTable::Low
            };
            writeln!(
                out,
                "node,sample_index,base_time_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,flags"
            )?;
            for &node in nodes {
                for s in store.calibrated(gesture, node, table)? {
                    let (a, g) = (s.sample.acc_m_s2, s.sample.gyro_rad_s);
                    writeln!(
                        out,
                        "{node},{},{},{},{},{},{},{},{},{}",
                        s.sample_index,
                        s.base_time_s,
                        a[0],
                        a[1],
                        a[2],
                        g[0],
                        g[1],
                        g[2],
                        s.sample.flags
                    )?;
                    n += 1;
                }
            }
        }
        other => anyhow::bail!("--data {other}: one of raw, low, compass, calib, calib-low"),
    }
    Ok(n)
}

/// The format: `--format`, else `--out`'s extension, else CSV.
fn format_of(a: &ExportArgs) -> ExportFormat {
    if let Some(f) = a.format {
        return f;
    }
    let ext = a
        .out
        .as_deref()
        .and_then(Path::extension)
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("mcap") => ExportFormat::Mcap,
        Some("sto") => ExportFormat::Sto,
        Some("mot") => ExportFormat::Mot,
        _ => ExportFormat::Csv,
    }
}

/// `r` or `l`: the side of the thrower's arm, for OpenSim's names.
fn side(store: &Store, gesture: &Gesture) -> anyhow::Result<char> {
    let session = store.session(gesture.session)?;
    let player = store.player(session.info.player)?;
    Ok(match player.info.pitching_hand {
        Hand::Left => 'l',
        Hand::Right => 'r',
    })
}

/// Writes a fused gesture's `.sto` to `out` (standard output if `None`);
/// returns the rows.
pub fn sto(store: &Store, gesture: &Gesture, out: Option<&Path>) -> anyhow::Result<usize> {
    let poses = store.poses(gesture.id)?;
    if poses.is_empty() {
        bail!(
            "gesture {} has no segment poses: run `inkine fuse` first",
            gesture.id
        );
    }
    let side = side(store, gesture)?;
    write_out(out, |w| opensim::write_sto(&poses, side, w))
}

/// Writes a fused gesture's `.mot` to `out` (standard output if `None`);
/// returns the rows.
pub fn mot(store: &Store, gesture: &Gesture, out: Option<&Path>) -> anyhow::Result<usize> {
    let joints = store.physics(gesture.id)?;
    if joints.is_empty() {
        bail!(
            "gesture {} has no joint angles: run `inkine fuse` first",
            gesture.id
        );
    }
    let name = format!("inkine gesture {} joint angles", gesture.id);
    let side = side(store, gesture)?;
    write_out(out, |w| opensim::write_mot(&joints, side, &name, w))
}

/// Writes a gesture's MCAP file.
pub fn mcap_file(
    store: &Store,
    gesture: &Gesture,
    out: &Path,
) -> anyhow::Result<mcap::McapSummary> {
    let session = store.session(gesture.session)?;
    mcap::write(store, gesture, &session, out)
}

/// The files `demo` writes for a fused gesture beside its CSV: the MCAP
/// file (if `with_mcap`), the `.sto` and the `.mot`, named `<stem>.mcap`
/// etc. in `dir`.
pub fn gesture_files(
    store: &Store,
    gesture: GestureId,
    dir: &Path,
    stem: &str,
    with_mcap: bool,
) -> anyhow::Result<Vec<PathBuf>> {
    let g = store.gesture(gesture)?;
    let mut files = Vec::new();
    if with_mcap {
        let path = dir.join(format!("{stem}.mcap"));
        mcap_file(store, &g, &path)?;
        files.push(path);
    }
    let path = dir.join(format!("{stem}.sto"));
    sto(store, &g, Some(&path))?;
    files.push(path);
    let path = dir.join(format!("{stem}.mot"));
    mot(store, &g, Some(&path))?;
    files.push(path);
    Ok(files)
}

/// `inkine export`
pub fn run(db: &std::path::Path, a: &ExportArgs) -> anyhow::Result<()> {
    let store = crate::people::open_read(db)?;
    let format = format_of(a);
    if format != ExportFormat::Csv {
        let Some(id) = a.gesture else {
            bail!("--format {}: give --gesture ID", format.as_str());
        };
        let gesture = store.gesture(GestureId(id))?;
        let out = a.out.as_deref();
        match format {
            ExportFormat::Mcap => {
                let Some(path) = out else {
                    bail!("--format mcap writes a file: give --out FILE.mcap");
                };
                let s = mcap_file(&store, &gesture, path)?;
                if !s.fused {
                    eprintln!(
                        "inkine: gesture {id} is not fused: no skeleton, joints or orientations (run `inkine fuse`)"
                    );
                }
                eprintln!(
                    "{}: {} messages on {} topics, {:.3} s to {:.3} s base-station time",
                    path.display(),
                    s.messages,
                    s.channels,
                    s.span_ns.0 as f64 * 1e-9,
                    s.span_ns.1 as f64 * 1e-9
                );
            }
            ExportFormat::Sto | ExportFormat::Mot => {
                let rows = if format == ExportFormat::Sto {
                    sto(&store, &gesture, out)?
                } else {
                    mot(&store, &gesture, out)?
                };
                if let Some(p) = out {
                    eprintln!("{}: {rows} rows", p.display());
                }
            }
            ExportFormat::Csv => {}
        }
        return Ok(());
    }
    let rows = write_out(a.out.as_deref(), |out| {
        Ok(match (&a.table, a.gesture) {
            (Some(t), None) => store.export_table_csv(t, out)?,
            (None, Some(g)) => {
                let gesture = store.gesture(GestureId(g))?;
                let nodes = match a.node {
                    Some(n) if gesture.nodes.contains(&n) => vec![n],
                    Some(n) => anyhow::bail!("gesture {g} has no samples of node {n}"),
                    None => gesture.nodes.clone(),
                };
                gesture_csv(&store, gesture.id, &nodes, &a.data, out)?
            }
            _ => anyhow::bail!("give either --table NAME or --gesture ID"),
        })
    })?;
    if let Some(p) = &a.out {
        eprintln!("{}: {rows} rows", p.display());
    }
    Ok(())
}
