//! Parts of `gaitlab experiment experiments/reality-gap.toml` (issue 5): the calibration
//! of the boat on physics (240 designed transitions), and the learning of its three arms
//! (paper, calibrated, calibrated + noise: 3 × 10 runs × 90 episodes, seeds in parallel).
//! The whole comparison (minutes, dominated by vetting 3 × 70 physics trials) is timed
//! with `/usr/bin/time` instead: criterion's 10 samples would take an hour
//! (docs/reality-gap.md).

use gaitlab_physics::PhysicsSpec;
use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

use gaitlab_boat::BoatParams;
use gaitlab_core::progress::Silent;
use gaitlab_core::urdf;
use gaitlab_experiment::comparison;
use gaitlab_experiment::{learn_all, ExperimentFile};
use gaitlab_lab::calibration;

fn reality_gap(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/reality-gap.toml");
    let exp = ExperimentFile::load(&path).expect("experiments/reality-gap.toml loads");
    let (xml, label) =
        gaitlab_core::oct1b::urdf_text_or_embedded(exp.urdf.as_deref()).expect("URDF");
    let target = PhysicsSpec {
        urdf_xml: &xml,
        urdf_label: &label,
        overrides: &exp.set,
        physics: &exp.physics,
    };
    let mut g = c.benchmark_group("reality_gap");
    g.sample_size(10);
    g.bench_function("calibration_240_transitions", |b| {
        b.iter(|| {
            black_box(
                calibration::run(
                    &target,
                    &exp.boat,
                    &exp.calibration,
                    &exp.controller,
                    &Silent,
                )
                .expect("calibrates"),
            )
        })
    });
    // The three arms' boats, as the comparison builds them.
    let (cal, _) = calibration::run(
        &target,
        &exp.boat,
        &exp.calibration,
        &exp.controller,
        &Silent,
    )
    .expect("calibrates");
    let boats: Vec<BoatParams> = exp
        .arms
        .iter()
        .map(|arm| comparison::arm_boat(&exp, arm, Some(&cal)))
        .collect();
    let spec = urdf::robot_from_str(&xml, &label).expect("robot");
    g.bench_function("learning_3_arms_10x90", |b| {
        b.iter(|| {
            for boat in &boats {
                let e = ExperimentFile {
                    boat: boat.clone(),
                    ..exp.clone()
                };
                black_box(learn_all(&e, &spec, &target, &Silent).expect("learns"));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, reality_gap);
criterion_main!(benches);
