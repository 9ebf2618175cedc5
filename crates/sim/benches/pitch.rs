//! Generating one pitch: the 10 kHz ground truth plus every node's SD log
//! (the full sensor model, every error on).

use criterion::{Criterion, criterion_group, criterion_main};
use inkine_sim::gesture::GestureKind;
use inkine_sim::scenario::Scenario;
use std::hint::black_box;

fn one_pitch(c: &mut Criterion) {
    let scenario = Scenario {
        gestures: vec![GestureKind::Pitch],
        lead_in_s: 0.5,
        rest_s: 0.5,
        ..Scenario::default()
    };
    c.bench_function("pitch: truth 10 kHz + 5 node logs", |b| {
        b.iter(|| {
            let s = scenario.build();
            let fine = s.truth[0].fine();
            let logs = s.logs();
            black_box((fine.samples.len(), logs.len()))
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = one_pitch
}
criterion_main!(benches);
