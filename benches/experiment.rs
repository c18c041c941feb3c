//! Wall time of the learning part of `gaitlab experiment experiments/paper.toml`: the
//! paper's 10 runs × 90 episodes on the boat model, seeds in parallel, no file output.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

use gaitlab_core::progress::Silent;
use gaitlab_experiment::{learn_all, ExperimentFile};

fn paper_protocol(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/paper.toml");
    let exp = ExperimentFile::load(&path).expect("experiments/paper.toml loads");
    let (robot, _) = exp.robot().expect("robot loads");
    let target = gaitlab_physics::PhysicsSpec::embedded(&exp.set, &exp.physics);
    let mut g = c.benchmark_group("experiment");
    g.sample_size(10);
    g.bench_function("paper_learning_10x90", |b| {
        b.iter(|| black_box(learn_all(&exp, &robot, &target, &Silent).expect("learns")))
    });
    g.finish();
}

criterion_group!(benches, paper_protocol);
criterion_main!(benches);
