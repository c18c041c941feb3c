//! One classifier-system decision at 10 … 10 000 rules, n_s = 16: matching and
//! selection alone (`decide`), and the whole step (`decide` + `reinforce`: credit
//! assignment, reproduction, removal) on a fresh copy of the rule set each time.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use gaitlab_core::action::Command;
use gaitlab_core::task::Event;
use gaitlab_lcs::classifier::{ClassifierParams, ClassifierSystem, SensorVec};

fn random_command(rng: &mut ChaCha8Rng) -> Command {
    Command::from_index(rng.random_range(0..65_536)).unwrap()
}

/// A rule set of `n` rules (the indefinite one included) over Table 1 states.
fn system(n: usize, rng: &mut ChaCha8Rng) -> ClassifierSystem {
    let mut cs = ClassifierSystem::new(ClassifierParams::default());
    for _ in 0..200 {
        cs.observe(&random_command(rng).joint_angles_deg());
    }
    while cs.len() < n {
        let v = random_command(rng).joint_angles_deg();
        let mut w: SensorVec = [1.0; 16];
        for wk in w.iter_mut() {
            *wk = rng.random_range(0.5..=1.0);
        }
        cs.insert_rule(v, w, rng.random_range(9.5..40.0), random_command(rng));
    }
    cs
}

fn decision(c: &mut Criterion) {
    let mut g = c.benchmark_group("decision");
    for n in [10usize, 100, 1_000, 10_000] {
        let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
        let base = system(n, &mut rng);
        let states: Vec<SensorVec> = (0..64)
            .map(|_| random_command(&mut rng).joint_angles_deg())
            .collect();
        g.bench_with_input(BenchmarkId::new("match_select", n), &n, |b, _| {
            let mut cs = base.clone();
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % states.len();
                black_box(cs.decide(black_box(&states[i]), &mut rng))
            })
        });
        g.bench_with_input(BenchmarkId::new("full_step", n), &n, |b, _| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                let mut cs = base.clone();
                for k in 0..iters {
                    if k % 64 == 0 {
                        cs = base.clone(); // keep the rule count at n (untimed)
                    }
                    let x = &states[(k % 64) as usize];
                    let event = if k % 3 == 0 {
                        Event::Backward
                    } else {
                        Event::Forward
                    };
                    let t = Instant::now();
                    cs.observe(x);
                    let d = cs.decide(x, &mut rng);
                    black_box(cs.reinforce(&d, x, event));
                    total += t.elapsed();
                }
                total
            })
        });
    }
    g.finish();
}

criterion_group!(benches, decision);
criterion_main!(benches);
