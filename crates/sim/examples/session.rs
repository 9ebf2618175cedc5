//! Generates the default session (a 90 kg right-handed pitcher, ten
//! fastballs), writes each node's SD image and the first pitch's truth to a
//! directory, and prints what it made.
//!
//! `cargo run --release -p inkine-sim --example session -- /tmp/inkine-sim`

use inkine_sim::scenario::Scenario;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/tmp/inkine-sim".to_string());
    std::fs::create_dir_all(&dir)?;
    let t0 = Instant::now();
    let session = Scenario::default().build();
    let logs = session.logs();
    println!(
        "session {:.1} s, {} gestures, logs in {:.2} s",
        session.duration_s,
        session.truth.len(),
        t0.elapsed().as_secs_f64()
    );
    for (log, node) in logs.iter().zip(&session.nodes) {
        let path = format!("{dir}/node{}.img", log.node_id);
        std::fs::write(&path, &log.image)?;
        println!(
            "{path}: {:?} {} blocks, generated {:?}, written {:?}",
            node.node, log.stats.blocks, log.stats.generated, log.stats.written
        );
    }
    let t1 = Instant::now();
    let fine = session.truth[0].fine();
    std::fs::write(format!("{dir}/pitch0.truth"), fine.to_bytes()?)?;
    fine.decimated(10)
        .write_csv(std::fs::File::create(format!("{dir}/pitch0_1khz.csv"))?)?;
    println!(
        "pitch 0 truth: {} samples at 10 kHz in {:.2} s",
        fine.samples.len(),
        t1.elapsed().as_secs_f64()
    );
    Ok(())
}
