//! The boat's per-move error against physics trials (docs/transfer.md "The legs boat"):
//! reads the `steps.csv` of vettings (`gaitlab vet`), rebuilds every stable move in the
//! frame it started in, and prints the RMS error (forward cm, sideways cm, rotation °)
//! of the paper's boat, of the legs boat with gains 1, and of the legs boat with gains
//! fitted on the other files (held out), per file and over all.
//!
//! `cargo run --release -p gaitlab-boat --example boat_error -- EXECUTION MIN_MARGIN FILE...`

use gaitlab_boat::corrections::Measurement;
use gaitlab_boat::legs::{fit_gains, gained, move_motion, LegsGains};
use gaitlab_boat::table::MotionIndex;
use gaitlab_boat::{predict, BoatParams};
use gaitlab_core::action::Command;
use gaitlab_core::body::Pose;
use gaitlab_core::execution::Execution;
use gaitlab_core::robot::RobotSpec;

fn read(path: &str) -> Result<Vec<Measurement>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("{path}: no column {name}"))
    };
    let (trial, command, x, y, theta, stable) = (
        col("trial")?,
        col("command")?,
        col("x")?,
        col("y")?,
        col("theta")?,
        col("stable")?,
    );
    let mut out = Vec::new();
    let (mut at, mut before, mut current) = (Command::STANDING, Pose::default(), "");
    for (n, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let bad = |what: &str| format!("{path}: row {}: bad {what}", n + 2);
        if f[trial] != current {
            // Every trial starts standing at the origin (the task's defaults).
            (current, at, before) = (f[trial], Command::STANDING, Pose::default());
        }
        let to: Command = f[command].parse().map_err(|_| bad("command"))?;
        let num = |i: usize| f[i].parse::<f64>().map_err(|_| bad(header[i]));
        let now = Pose {
            x: num(x)?,
            y: num(y)?,
            theta: num(theta)?,
        };
        let d = before.displacement_to(&now);
        let ok = f[stable] == "1";
        out.push(Measurement {
            from: at,
            to,
            fell: !ok,
            dv_cm: d.forward_cm,
            lateral_cm: d.lateral_cm,
            dtheta_deg: d.rotation_deg,
        });
        if ok {
            at = to;
        }
        before = now;
    }
    Ok(out)
}

/// Sum of squared errors (forward, sideways, rotation) and the number of stable moves.
fn squared_errors(
    moves: &[Measurement],
    predict_move: &dyn Fn(&Measurement) -> [f64; 3],
) -> ([f64; 3], usize) {
    let mut sq = [0.0; 3];
    let mut n = 0;
    for m in moves.iter().filter(|m| !m.fell) {
        let p = predict_move(m);
        for (s, (p, o)) in sq
            .iter_mut()
            .zip(p.iter().zip([m.dv_cm, m.lateral_cm, m.dtheta_deg]))
        {
            *s += (p - o) * (p - o);
        }
        n += 1;
    }
    (sq, n)
}

fn rms(sq: [f64; 3], n: usize) -> String {
    let r = sq.map(|s| (s / n.max(1) as f64).sqrt());
    format!("{:.2} cm {:.2} cm {:.2}°", r[0], r[1], r[2])
}

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: boat_error EXECUTION MIN_MARGIN STEPS.CSV...";
    let e: Execution = args.next().ok_or(usage)?.parse()?;
    let min_margin: f64 = args.next().ok_or(usage)?.parse().map_err(|_| usage)?;
    let files: Vec<String> = args.collect();
    let robot = RobotSpec::oct1b();
    let sets = files
        .iter()
        .map(|f| read(f))
        .collect::<Result<Vec<_>, _>>()?;
    let paper = BoatParams {
        min_margin,
        ..BoatParams::default()
    };
    let index = MotionIndex::new(&paper.table);
    let linear = |m: &Measurement| {
        let (b, lat, _) = predict(&paper, &index, e, &m.from, &m.to);
        [b.dv_cm, lat, b.dtheta_deg]
    };
    let legs = |g: LegsGains| {
        let robot = robot.clone();
        move |m: &Measurement| {
            let k = gained(move_motion(&robot, e, &m.from, &m.to), &g);
            [k.forward_cm, k.lateral_cm, k.turn_deg]
        }
    };
    let all: Vec<Measurement> = sets.iter().flatten().copied().collect();
    println!(
        "gains fitted on all files: {:?}",
        fit_gains(&robot, e, &all)
    );
    let mut total = [[0.0; 3]; 3];
    let mut moves = 0;
    for (i, set) in sets.iter().enumerate() {
        let others: Vec<Measurement> = sets
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .flat_map(|(_, s)| s.clone())
            .collect();
        let held_out = fit_gains(&robot, e, &others);
        let rows = [
            squared_errors(set, &linear),
            squared_errors(set, &legs(LegsGains::default())),
            squared_errors(set, &legs(held_out)),
        ];
        println!(
            "{}: {} moves; paper's boat {}; legs, gains 1 {}; legs, held-out gains {}",
            files[i],
            rows[0].1,
            rms(rows[0].0, rows[0].1),
            rms(rows[1].0, rows[1].1),
            rms(rows[2].0, rows[2].1)
        );
        for (t, (sq, _)) in total.iter_mut().zip(rows) {
            for k in 0..3 {
                t[k] += sq[k];
            }
        }
        moves += rows_len(set);
    }
    println!(
        "all: {moves} moves; paper's boat {}; legs, gains 1 {}; legs, held-out gains {}",
        rms(total[0], moves),
        rms(total[1], moves),
        rms(total[2], moves)
    );
    Ok(())
}

fn rows_len(set: &[Measurement]) -> usize {
    set.iter().filter(|m| !m.fell).count()
}
