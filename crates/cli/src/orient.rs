//! `inkine orient CSV`: the orientation filter on any IMU recording, in
//! the units and earth frame the user works in.

use crate::args::OrientArgs;

/// The slowest `--rate` accepted, Hz.
const MIN_RATE_HZ: f64 = 1.0;
/// The fastest `--rate` accepted, Hz.
const MAX_RATE_HZ: f64 = 100_000.0;
use crate::output::write_out;
use anyhow::Context;
use inkine_fusion::frames::EarthFrame;
use inkine_fusion::orientation::{HeadingInput, OrientationFilter, Settings};
use nalgebra::Vector3;
use std::io::BufRead;

/// Finds a column by any of its accepted names, case-insensitively.
fn find(header: &[String], names: &[&str]) -> Option<usize> {
    header
        .iter()
        .position(|h| names.iter().any(|n| h.eq_ignore_ascii_case(n)))
}

/// Three columns: the user's names, or the first triple of defaults found.
fn triple(
    file: &str,
    header: &[String],
    given: Option<&str>,
    defaults: &[[&str; 3]],
    what: &str,
) -> anyhow::Result<Option<[usize; 3]>> {
    if let Some(given) = given {
        let names: Vec<&str> = given.split(',').map(str::trim).collect();
        if names.len() != 3 {
            anyhow::bail!("{what} columns: give three names separated by commas, not {given:?}");
        }
        let mut out = [0; 3];
        for (o, n) in out.iter_mut().zip(&names) {
            *o = find(header, &[n]).ok_or_else(|| {
                anyhow::anyhow!(
                    "{file}: no column {n:?} for the {what} (columns: {})",
                    header.join(",")
                )
            })?;
        }
        return Ok(Some(out));
    }
    for d in defaults {
        if let (Some(a), Some(b), Some(c)) = (
            find(header, &[d[0]]),
            find(header, &[d[1]]),
            find(header, &[d[2]]),
        ) {
            return Ok(Some([a, b, c]));
        }
    }
    Ok(None)
}

/// `inkine orient CSV`
pub fn run(a: &OrientArgs) -> anyhow::Result<()> {
    let file = a.csv.display().to_string();
    let input = std::fs::File::open(&a.csv).with_context(|| file.clone())?;
    let mut lines = std::io::BufReader::new(input).lines();
    let header: Vec<String> = match lines.next() {
        Some(h) => h
            .with_context(|| file.clone())?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect(),
        None => anyhow::bail!("{file}: empty file, expected a header line"),
    };
    let gyro = triple(
        &file,
        &header,
        a.gyro_cols.as_deref(),
        &[["gx", "gy", "gz"], ["gyro_x", "gyro_y", "gyro_z"], ["wx", "wy", "wz"]],
        "gyroscope",
    )?
    .ok_or_else(|| {
        anyhow::anyhow!(
            "{file}: no gyroscope columns (gx,gy,gz or gyro_x,gyro_y,gyro_z; or --gyro-cols); columns: {}",
            header.join(",")
        )
    })?;
    let acc = triple(
        &file,
        &header,
        a.acc_cols.as_deref(),
        &[["ax", "ay", "az"], ["acc_x", "acc_y", "acc_z"]],
        "accelerometer",
    )?
    .ok_or_else(|| {
        anyhow::anyhow!(
            "{file}: no accelerometer columns (ax,ay,az or acc_x,acc_y,acc_z; or --acc-cols); columns: {}",
            header.join(",")
        )
    })?;
    let mag = triple(
        &file,
        &header,
        a.mag_cols.as_deref(),
        &[["mx", "my", "mz"], ["mag_x", "mag_y", "mag_z"]],
        "magnetometer",
    )?;
    let time = match &a.time_col {
        Some(n) => Some(find(&header, &[n]).ok_or_else(|| {
            anyhow::anyhow!(
                "{file}: no time column {n:?} (columns: {})",
                header.join(",")
            )
        })?),
        None => find(&header, &["t", "time", "t_s", "time_s", "timestamp"]),
    };
    let dt_fixed = match (time, a.rate) {
        // a rate near zero makes every step's interval huge (every quaternion
        // NaN); below 1 Hz or above 100 kHz no IMU recording is meant
        (_, Some(r)) if !(MIN_RATE_HZ..=MAX_RATE_HZ).contains(&r) => {
            anyhow::bail!("--rate {r}: must be between {MIN_RATE_HZ} and {MAX_RATE_HZ} Hz")
        }
        (_, Some(r)) => Some(1.0 / r),
        (Some(_), None) => None,
        (None, None) => anyhow::bail!(
            "{file}: no time column (t, time, t_s, time_s or timestamp; or --time-col) and no --rate"
        ),
    };
    let gyro_scale = match a.gyro_unit.as_str() {
        "rad/s" => 1.0,
        "deg/s" => std::f64::consts::PI / 180.0,
        u => anyhow::bail!("--gyro-unit {u}: rad/s or deg/s"),
    };
    let acc_scale = match a.acc_unit.as_str() {
        "m/s2" | "m/s^2" => 1.0,
        "g" => 9.806_65,
        u => anyhow::bail!("--acc-unit {u}: m/s2 or g"),
    };
    let time_scale = match a.time_unit.as_str() {
        "s" => 1.0,
        "ms" => 1e-3,
        "us" => 1e-6,
        u => anyhow::bail!("--time-unit {u}: s, ms or us"),
    };
    // the filter only needs the field's direction: any magnetometer unit works
    match a.mag_unit.as_str() {
        "ut" | "uT" | "gauss" | "nt" | "nT" | "counts" => {}
        u => anyhow::bail!("--mag-unit {u}: uT, nT, gauss or counts"),
    }
    let frame: EarthFrame = a
        .frame
        .parse()
        .map_err(|e| anyhow::anyhow!("--frame {}: {e}", a.frame))?;
    let settings = if mag.is_some() {
        Settings::default()
    } else {
        Settings::six_axis()
    };
    let mut filter = OrientationFilter::new(settings);
    // a bad line half way leaves no half-written --out file
    write_out(a.out.as_deref(), |out| {
        writeln!(out, "t_s,qw,qx,qy,qz")?;
        let mut last_t: Option<f64> = None;
        for (i, line) in lines.enumerate() {
            let line_no = i + 2;
            let line = line.with_context(|| file.clone())?;
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let num = |c: usize| -> anyhow::Result<f64> {
                let s = cells.get(c).ok_or_else(|| {
                    anyhow::anyhow!("{file}:{line_no}: no value in column {:?}", header[c])
                })?;
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        anyhow::anyhow!(
                            "{file}:{line_no}: {:?} in column {:?} is not a number",
                            s,
                            header[c]
                        )
                    })
            };
            let v3 = |c: [usize; 3], k: f64| -> anyhow::Result<Vector3<f64>> {
                Ok(Vector3::new(num(c[0])? * k, num(c[1])? * k, num(c[2])? * k))
            };
            let t = match (time, dt_fixed) {
                (_, Some(dt)) => (i as f64) * dt,
                (Some(c), None) => num(c)? * time_scale,
                (None, None) => unreachable!("checked above"),
            };
            let dt = match (dt_fixed, last_t) {
                (Some(dt), _) => dt,
                (None, Some(prev)) if t > prev => t - prev,
                (None, Some(prev)) => {
                    anyhow::bail!(
                        "{file}:{line_no}: time {t} s does not increase (previous {prev} s)"
                    )
                }
                (None, None) => 0.0,
            };
            last_t = Some(t);
            let w = v3(gyro, gyro_scale)?;
            let f = v3(acc, acc_scale)?;
            let h = match mag {
                Some(m) => Some(HeadingInput::Magnetometer(v3(m, 1.0)?)),
                None => None,
            };
            if dt > 0.0 {
                filter.update(&w, Some(&f), h.as_ref(), dt);
            } else {
                // the first sample: no interval to integrate over, just look
                filter.update_acc(&f);
                if let Some(h) = &h {
                    filter.update_heading(h);
                }
            }
            let q = frame.orientation_from_world(&filter.orientation());
            writeln!(out, "{t},{},{},{},{}", q.w, q.i, q.j, q.k)?;
        }
        Ok(())
    })
}
