//! The project's figures as SVG text, mirroring the paper's figures (§5): trajectories in
//! the arena (Fig 10, and Fig 14 on physics), the learning history (Fig 11), the rule
//! reproduction history (Fig 12), the leg action history or gait diagram (Fig 13) and the
//! leg-angle time history of a trial (the Fig 15 analogue); for vetting learned rule sets
//! on physics, the transfer rate over a parameter sweep and the boat's against the
//! physics' stability margin per command; for calibrating the boat model, its predicted
//! against the measured motion per leg transition and grouped bars of rates.
//!
//! Every figure returns its SVG as a `String` and writes nothing: the lab's one file
//! writer does (`gaitlab_lab::files::write_plot`). Everything is drawn with `plotters`'
//! SVG backend and its own `<text>` elements, so no system fonts are needed
//! (docs/decisions.md §6). The same input gives byte-identical text. Empty input gives a valid plot saying
//! "no data"; non-finite values are skipped (lines break at them). Legends are drawn as a
//! row under the title rather than inside the axes, so they never hide data.
//!
//! One module per figure; what they share (rendering, legend, ticks, style, the history
//! chart of Figs 11 and 12) is in `kit`, which knows no figure.

mod bars;
mod error;
mod gait;
mod kit;
mod learning;
mod leg_angles;
mod margins;
mod prediction;
mod rules;
mod sweep;
#[cfg(test)]
mod testing;
mod trajectories;

pub use bars::{grouped_bars, ArmBar};
pub use error::PlotError;
pub use gait::gait_diagram;
pub use learning::learning_history;
pub use leg_angles::leg_angles;
pub use margins::margin_scatter;
pub use prediction::{prediction_scatter, PredictionPanel};
pub use rules::rule_history;
pub use sweep::{transfer_sweep, SweepPoint};
pub use trajectories::{trajectories, Trajectory};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{
        arms, assert_svg, calibration_panels, commands, episodes, sweep_point, texts,
    };
    use gaitlab_core::action::{Command, N_JOINTS};

    #[test]
    fn empty_inputs_give_no_data_plots() {
        let all_nan = [[f64::NAN; N_JOINTS]; 4];
        for (svg, title) in [
            (learning_history("empty 11", &[]), "empty 11"),
            (rule_history("empty 12", &[]), "empty 12"),
            (gait_diagram("empty 13", &[]), "empty 13"),
            (trajectories("empty 10", &[], (0.0, 0.0), 0.0), "empty 10"),
            (leg_angles("empty 15", &[]), "empty 15"),
            (leg_angles("all nan", &all_nan), "all nan"),
        ] {
            let svg = svg.unwrap();
            assert_svg(&svg, &[title]);
            assert!(
                texts(&svg).iter().any(|t| t.starts_with("no data")),
                "{title}: no 'no data' note"
            );
        }
    }

    #[test]
    fn single_records_and_steps_do_not_panic() {
        let one = episodes(1);
        learning_history("one", &one).unwrap();
        rule_history("one", &one).unwrap();
        let mut zero = one[0].clone();
        zero.episode = 0;
        zero.steps = 0;
        zero.punishments = 0;
        zero.sub_rewards = 0;
        learning_history("zero", &[zero]).unwrap();
        gait_diagram("one", &commands(1)).unwrap();
        leg_angles("one", &[Command::STANDING.joint_angles_deg()]).unwrap();
        let still = Trajectory {
            label: "still".into(),
            points: vec![(0.0, 0.0); 5],
            falls: Vec::new(),
        };
        let svg = trajectories("one", &[still], (0.0, 0.0), 0.0).unwrap();
        assert_svg(&svg, &["still"]);
    }

    #[test]
    fn same_input_gives_byte_identical_svg() {
        let eps = episodes(50);
        let cmds = commands(80);
        let angles: Vec<[f64; N_JOINTS]> = cmds.iter().map(Command::joint_angles_deg).collect();
        let traj = [Trajectory {
            label: "r".into(),
            points: (0..50)
                .map(|i| (0.01 * f64::from(i), (0.1 * f64::from(i)).sin()))
                .collect(),
            falls: Vec::new(),
        }];
        let sweep = [sweep_point(2.0, 6, 8), sweep_point(1.0, 3, 4)];
        let margins: Vec<(f64, f64)> = (0..200)
            .map(|i| (f64::from(i) * 0.3 - 20.0, (f64::from(i) * 0.1).sin() * 15.0))
            .collect();
        let draw_all = || -> Vec<(&str, String)> {
            let panels = calibration_panels(&margins[..100], &margins[100..]);
            [
                ("h", learning_history("h", &eps)),
                ("r", rule_history("r", &eps)),
                ("g", gait_diagram("g", &cmds)),
                ("t", trajectories("t", &traj, (0.5, 0.5), 0.1)),
                ("a", leg_angles("a", &angles)),
                ("s", transfer_sweep("s", "p", &sweep)),
                ("m", margin_scatter("m", &margins)),
                ("p", prediction_scatter("p", &panels)),
                ("b", grouped_bars("b", "y", &arms(0.4))),
            ]
            .into_iter()
            .map(|(f, svg)| (f, svg.unwrap()))
            .collect()
        };
        for ((f, a), (_, b)) in draw_all().into_iter().zip(draw_all()) {
            assert!(!a.is_empty());
            assert!(a == b, "{f}: outputs differ");
        }
        // And different input gives a different SVG, so the comparison can fail.
        assert_ne!(
            learning_history("h", &eps).unwrap(),
            learning_history("h", &eps[..49]).unwrap()
        );
    }
}
