//! `inkine export`: CSV of any table, or of one gesture's samples.

use crate::args::ExportArgs;
use crate::people::open;
use anyhow::Context;
use inkine_store::{CalibTable, GestureId, ImuRange, Store};
use std::io::Write;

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

/// `inkine export`
pub fn run(db: &std::path::Path, a: &ExportArgs) -> anyhow::Result<()> {
    let store = open(db)?;
    let mut out: Box<dyn Write> = match &a.out {
        Some(p) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| p.display().to_string())?,
        )),
        None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
    };
    let rows = match (&a.table, a.gesture) {
        (Some(t), None) => store.export_table_csv(t, &mut out)?,
        (None, Some(g)) => {
            let gesture = store.gesture(GestureId(g))?;
            let nodes = match a.node {
                Some(n) if gesture.nodes.contains(&n) => vec![n],
                Some(n) => anyhow::bail!("gesture {g} has no samples of node {n}"),
                None => gesture.nodes.clone(),
            };
            gesture_csv(&store, gesture.id, &nodes, &a.data, &mut out)?
        }
        _ => anyhow::bail!("give either --table NAME or --gesture ID"),
    };
    out.flush()?;
    if let Some(p) = &a.out {
        eprintln!("{}: {rows} rows", p.display());
    }
    Ok(())
}
