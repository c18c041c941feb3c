//! The paper's minimal simulation model, the "virtual boat" (§4, eqs 16–25).
//!
//! Legs that stay in contact or push/pull while in contact (transitions 1→1, 2→2, 1→2,
//! 2→1) make forces; legs in the air or in transition (code 3 or 4 at t or t+1) are
//! ignored. Each side's forces combine Coulomb-like (eq 18); the sides make a propulsion
//! force F and a moment M (eqs 19–20), and the body moves like a rowing boat (eqs 21–25).
//! Δv is in centimetres and Δθ in degrees (docs/decisions.md §4); the pose is in metres/radians.
//!
//! Under a phased controller ([`Controller`]) a move runs as phases (docs/transfer.md):
//! the boat counts the transitions of the one phase in which legs sweep on the ground,
//! with every leg down in that phase counted (a landed or a not-yet-lifted leg resists
//! the stroke), and the stability test asks every phase's support to hold the centre of
//! mass with the margin.

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::corrections::{Correction, CorrectionIndex};
use crate::counts::SideCounts;
use crate::legs::{self, MotionForm};
use crate::params::{BoatParams, Support, TurnConvention};
use crate::table::{move_key, MotionEntry, MotionIndex};
use gaitlab_core::action::{Command, LegAction, N_LEGS};
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_core::execution::{phases, Controller, Execution, PhaseKind};
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stability::{is_stable, MarginTable};

/// Eqs (16)–(18): the total driving force of one side.
pub fn side_force(c: SideCounts, p: f64, q: f64) -> f64 {
    let f_drv = p * (c.n12 as f64 - c.n21 as f64); // eq 16
    let f_res = q * (c.n11 + c.n22) as f64; // eq 17
    if f_drv > f_res {
        f_drv - f_res // eq 18, first case
    } else if f_drv < -f_res {
        f_drv + f_res // eq 18, second case
    } else {
        0.0 // |f_drv| ≤ f_res: no motion
    }
}

/// The result of one boat step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoatMotion {
    /// Total propulsion force, eq (19).
    pub f: f64,
    /// Moment, eq (20) in the chosen convention.
    pub m: f64,
    /// Linear displacement along the body axis, cm (eq 21).
    pub dv_cm: f64,
    /// Rotational displacement, degrees (eq 22).
    pub dtheta_deg: f64,
}

/// Eqs (19)–(22) for a transition of the whole robot.
pub fn motion(from: &Command, to: &Command, params: &BoatParams) -> BoatMotion {
    motion_of_counts(
        [
            SideCounts::between(from, to, true),
            SideCounts::between(from, to, false),
        ],
        params,
    )
}

/// The transition counts (left, right) that move the body in the move `from → to` under
/// `execution`: the whole move's when simultaneous; a phased move's power stroke (the
/// one phase with legs sweeping on the ground), or none if it has none, since in every
/// other phase no leg moves on the ground.
pub fn stroke_counts(execution: Execution, from: &Command, to: &Command) -> [SideCounts; 2] {
    let mut at = *from;
    for phase in phases(execution, from, to) {
        if matches!(phase.kind, PhaseKind::Whole | PhaseKind::Sweep) {
            return [
                SideCounts::between(&at, &phase.to, true),
                SideCounts::between(&at, &phase.to, false),
            ];
        }
        at = phase.to;
    }
    [SideCounts::default(); 2]
}

/// Eqs (19)–(22) for the move `from → to` under `execution` ([`stroke_counts`]).
#[cfg(test)]
pub(crate) fn move_motion(
    execution: Execution,
    from: &Command,
    to: &Command,
    params: &BoatParams,
) -> BoatMotion {
    motion_of_counts(stroke_counts(execution, from, to), params)
}

/// The boat's motion for the move `from → to` under `execution`, without noise: the
/// measured table's entry for the stroke's key if `params.table` holds it (`index` is its
/// index), else eqs 16–22; with the sideways displacement (cm; the linear form has none)
/// and the entry used. `f` and `m` are eqs 19–20's either way.
pub fn predict<'a>(
    params: &'a BoatParams,
    index: &MotionIndex,
    execution: Execution,
    from: &Command,
    to: &Command,
) -> (BoatMotion, f64, Option<&'a MotionEntry>) {
    let counts = stroke_counts(execution, from, to);
    let mut m = motion_of_counts(counts, params);
    if params.table.is_empty() {
        return (m, 0.0, None);
    }
    match index.get(&params.table, move_key(counts)) {
        Some(e) => {
            m.dv_cm = e.dv_cm;
            m.dtheta_deg = e.dtheta_deg;
            (m, e.lateral_cm, Some(e))
        }
        None => (m, 0.0, None),
    }
}

/// [`predict`], with the grounding corrections: a move they hold (`correction`) moves
/// as measured; any other, when there are corrections, by the boat's form with its
/// forward motion times `unmeasured_forward` (the pessimistic prior). Also returns the
/// spread (Δv cm, sideways cm, Δθ °) of a measured move, the table's or the correction's.
///
/// Under `boat.motion = "legs"` the boat's form is the legs boat's ([`crate::legs`]) on
/// `robot` instead of eqs 21–22 (f and m stay eqs 19–20's, for the logs).
pub fn corrected_predict(
    params: &BoatParams,
    robot: &RobotSpec,
    index: &MotionIndex,
    correction: Option<&Correction>,
    execution: Execution,
    from: &Command,
    to: &Command,
) -> (BoatMotion, f64, Option<[f64; 3]>) {
    let (mut m, mut lateral, entry) = predict(params, index, execution, from, to);
    if params.motion == MotionForm::Legs && entry.is_none() {
        let k = legs::gained(legs::move_motion(robot, execution, from, to), &params.legs);
        m.dv_cm = k.forward_cm;
        m.dtheta_deg = k.turn_deg;
        lateral = k.lateral_cm;
    }
    match correction {
        Some(c) => {
            m.dv_cm = c.dv_cm;
            m.dtheta_deg = c.dtheta_deg;
            (
                m,
                c.lateral_cm,
                Some([c.sd_dv_cm, c.sd_lateral_cm, c.sd_dtheta_deg]),
            )
        }
        None => {
            if !params.corrections.is_empty() {
                m.dv_cm *= params.unmeasured_forward;
            }
            let spread = entry.map(|e| [e.sd_dv_cm, e.sd_lateral_cm, e.sd_dtheta_deg]);
            (m, lateral, spread)
        }
    }
}

/// Eqs (19)–(22) from the (left, right) transition counts.
pub(crate) fn motion_of_counts(counts: [SideCounts; 2], params: &BoatParams) -> BoatMotion {
    let fl = side_force(counts[0], params.p, params.q);
    let fr = side_force(counts[1], params.p, params.q);
    let f = fl + fr; // eq 19
    let m = match params.turn {
        TurnConvention::Paper => fl - fr, // eq 20
        TurnConvention::Physical => fr - fl,
    };
    BoatMotion {
        f,
        m,
        dv_cm: params.c_v * f,          // eq 21
        dtheta_deg: params.c_theta * m, // eq 22
    }
}

/// Eqs (23)–(25): the pose at t+1. The heading used is θ(t), as printed.
pub(crate) fn advance(pose: Pose, m: &BoatMotion) -> Pose {
    let dv = m.dv_cm / 100.0;
    Pose {
        x: pose.x + dv * pose.theta.cos(),
        y: pose.y + dv * pose.theta.sin(),
        theta: pose.theta + m.dtheta_deg.to_radians(),
    }
}

/// One step of the boat as the CLI's `boat` command reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoatStep {
    pub motion: BoatMotion,
    pub pose: Pose,
    pub stable: bool,
    pub margin: Option<f64>,
}

/// The boat model as a [`Body`]: stability from the robot geometry, motion from eqs 16–25.
///
/// An unstable command is a fall: the body does not move and the legs return to the
/// configuration they had (the robot is caught and reset to its last stable stance), so
/// the next transition starts from a stable configuration as §4 assumes.
///
/// With [`crate::noise::BoatNoise`] on, every [`Body::reset`] (an episode's start) draws the episode's
/// parameters and every stable step adds motion noise, from the boat's own stream.
#[derive(Clone, Debug)]
pub struct BoatModel {
    /// The parameters as given.
    given: BoatParams,
    /// This episode's parameters (the given ones unless randomized).
    episode: BoatParams,
    noise_rng: ChaCha8Rng,
    margins: MarginTable,
    /// The robot's geometry, for the legs boat.
    robot: RobotSpec,
    /// The measured table of the given parameters, indexed.
    index: MotionIndex,
    /// The grounding corrections of the given parameters, indexed.
    corrections: CorrectionIndex,
    controller: Controller,
    command: Command,
    pose: Pose,
}

/// The ChaCha8 stream of the boat's noise (learning uses stream 0 of the run's seed).
pub(crate) const NOISE_STREAM: u64 = 1;

impl BoatModel {
    /// A boat whose noise stream (if noise is on) is seeded by `noise.seed` or else 0.
    pub fn new(robot: RobotSpec, params: BoatParams) -> Self {
        Self::for_run(robot, params, 0)
    }

    /// A boat for the run `seed`: its noise stream is seeded by `noise.seed` or else by
    /// the run's seed.
    pub fn for_run(robot: RobotSpec, params: BoatParams, seed: u64) -> Self {
        let index = MotionIndex::new(&params.table);
        let corrections = CorrectionIndex::new(&params.corrections);
        let mut noise_rng = ChaCha8Rng::seed_from_u64(params.noise.seed.unwrap_or(seed));
        noise_rng.set_stream(NOISE_STREAM);
        BoatModel {
            given: params.clone(),
            episode: params,
            noise_rng,
            margins: MarginTable::new(robot.clone()),
            robot,
            index,
            corrections,
            controller: Controller::default(),
            command: Command::STANDING,
            pose: Pose::default(),
        }
    }

    /// The same boat executing its moves as `controller` does (default: simultaneous).
    pub fn with_controller(mut self, controller: Controller) -> Self {
        self.controller = controller;
        self
    }

    /// The parameters as given.
    #[cfg(test)]
    pub(crate) fn params(&self) -> &BoatParams {
        &self.given
    }

    /// This episode's parameters: the given ones, randomized at the last reset if the
    /// noise settings say so.
    #[cfg(test)]
    pub(crate) fn episode_params(&self) -> &BoatParams {
        &self.episode
    }

    /// Draw the next episode's parameters (a no-op without randomization).
    fn randomize(&mut self) {
        let noise = &self.given.noise;
        if !noise.has_randomization() {
            return;
        }
        let d = noise.draw_episode(&mut self.noise_rng);
        let b = &self.given;
        self.episode = BoatParams {
            p: b.p * d.p_factor,
            q: b.q * d.q_factor,
            c_v: b.c_v * d.c_v_factor,
            c_theta: b.c_theta * d.c_theta_factor,
            min_margin: d.min_margin.unwrap_or(b.min_margin),
            ..b.clone()
        };
    }

    /// The current configuration.
    #[cfg(test)]
    pub(crate) fn command(&self) -> Command {
        self.command
    }

    /// The current pose.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// Put the body at `pose` in `command` without checking stability.
    pub fn place(&mut self, command: Command, pose: Pose) {
        self.command = command;
        self.pose = pose;
    }

    /// Execute one command and return the full step record.
    pub fn step(&mut self, to: &Command) -> BoatStep {
        let margin = self.margins.margin(to);
        let mut stable = is_stable(margin, self.episode.min_margin);
        let correction = self
            .corrections
            .get(&self.given.corrections, &self.command, to);
        let execution = self.controller.execution;
        if stable && execution != Execution::Simultaneous {
            let min = self.episode.min_margin;
            stable = phase_supports(execution, &self.command, to)
                .iter()
                .all(|c| is_stable(self.margins.margin(c), min));
        } else if stable && self.episode.support == Support::Transition {
            let (a, b) = transition_supports(&self.command, to);
            stable = is_stable(self.margins.margin(&a), self.episode.min_margin)
                && is_stable(self.margins.margin(&b), self.episode.min_margin);
        }
        // A move measured to fall on physics falls here too.
        stable &= !correction.is_some_and(Correction::falls);
        if !stable {
            let none = BoatMotion {
                f: 0.0,
                m: 0.0,
                dv_cm: 0.0,
                dtheta_deg: 0.0,
            };
            return BoatStep {
                motion: none,
                pose: self.pose,
                stable,
                margin,
            };
        }
        let (mut m, lateral_cm, spread) = corrected_predict(
            &self.episode,
            &self.robot,
            &self.index,
            correction,
            execution,
            &self.command,
            to,
        );
        let heading = self.pose.theta;
        let mut lateral_m = lateral_cm / 100.0;
        let noise = &self.given.noise;
        if noise.has_step_noise() {
            let n = match spread {
                // Only what the measured entry does not predict: its own spread.
                Some([dv, lat, th]) => {
                    let s = noise.table_spread;
                    crate::noise::draw(&mut self.noise_rng, s * dv, s * lat, s * th)
                }
                None => noise.draw_step(&mut self.noise_rng),
            };
            m.dv_cm += n.dv_cm;
            m.dtheta_deg += n.dtheta_deg;
            lateral_m += n.lateral_cm / 100.0;
        }
        self.pose = advance(self.pose, &m);
        if lateral_m != 0.0 {
            // Sideways, perpendicular to the old heading (as eqs 23–24 use θ(t)).
            self.pose.x -= lateral_m * heading.sin();
            self.pose.y += lateral_m * heading.cos();
        }
        self.command = *to;
        BoatStep {
            motion: m,
            pose: self.pose,
            stable,
            margin,
        }
    }

    fn observe(&self, stable: bool, margin: Option<f64>) -> Observation {
        let mut contacts = [false; N_LEGS];
        for (c, a) in contacts.iter_mut().zip(self.command.0) {
            *c = a.is_down();
        }
        Observation {
            joints_deg: self.command.joint_angles_deg(),
            pose: Some(self.pose),
            contacts,
            stable,
            margin,
        }
    }
}

/// The configurations at the start and at the end of the move `from → to` with every leg
/// that is not down in both lifted in place (code 1 → 4, 2 → 3: same β, leg up), so that
/// their margins are those of the support that carries the body during the move.
pub(crate) fn transition_supports(from: &Command, to: &Command) -> (Command, Command) {
    let lift = |c: &Command| {
        let mut out = *c;
        for (i, a) in out.0.iter_mut().enumerate() {
            if !(from.0[i].is_down() && to.0[i].is_down()) {
                *a = match *a {
                    LegAction::ForwardDown => LegAction::ForwardUp,
                    LegAction::BackDown => LegAction::BackUp,
                    up => up,
                };
            }
        }
        out
    };
    (lift(from), lift(to))
}

/// The supports of every phase of the move `from → to` under `execution`, at each
/// phase's start and end (`transition_supports` of each phase, in order): what a phased
/// move must hold. The stability test, the calibration's design and the measured
/// table's moves all check these.
pub fn phase_supports(execution: Execution, from: &Command, to: &Command) -> Vec<Command> {
    let mut out = Vec::new();
    let mut at = *from;
    for phase in phases(execution, from, to) {
        let (a, b) = transition_supports(&at, &phase.to);
        out.extend([a, b]);
        at = phase.to;
    }
    out
}

impl Body for BoatModel {
    type Error = std::convert::Infallible;

    fn reset(&mut self, command: &Command, pose: Pose) -> Result<Observation, Self::Error> {
        self.randomize();
        self.place(*command, pose);
        let margin = self.margins.margin(command);
        Ok(self.observe(is_stable(margin, self.episode.min_margin), margin))
    }

    fn execute(
        &mut self,
        command: &Command,
        _rng: &mut dyn RngCore,
    ) -> Result<Observation, Self::Error> {
        let s = self.step(command);
        Ok(self.observe(s.stable, s.margin))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::BoatNoise;

    fn counts(n11: u32, n12: u32, n21: u32, n22: u32) -> SideCounts {
        SideCounts { n11, n12, n21, n22 }
    }

    fn paper_fm(l: SideCounts, r: SideCounts, p: f64, q: f64) -> (f64, f64) {
        let fl = side_force(l, p, q);
        let fr = side_force(r, p, q);
        (fl + fr, fl - fr)
    }

    const P: f64 = 2.0;
    const Q: f64 = 1.0;

    #[test]
    fn example_1_pure_translation() {
        let (f, m) = paper_fm(counts(0, 4, 0, 0), counts(0, 4, 0, 0), P, Q);
        assert_eq!((f, m), (8.0 * P, 0.0));
    }

    #[test]
    fn example_2_pure_rotation_left() {
        let (f, m) = paper_fm(counts(0, 4, 0, 0), counts(0, 0, 4, 0), P, Q);
        assert_eq!((f, m), (0.0, 8.0 * P));
    }

    #[test]
    fn example_3_forward_and_right() {
        let (f, m) = paper_fm(counts(4, 0, 0, 0), counts(0, 4, 0, 0), P, Q);
        assert_eq!((f, m), (4.0 * P, -4.0 * P));
    }

    #[test]
    fn example_4_all_three_regimes() {
        let l = counts(2, 0, 2, 0);
        let r = counts(1, 2, 0, 0);
        // p ≤ q/2: no motion (boundary included).
        assert_eq!(paper_fm(l, r, 0.5, 1.0), (0.0, 0.0));
        assert_eq!(paper_fm(l, r, 0.3, 1.0), (0.0, 0.0));
        // q/2 < p ≤ q: F = 2p − q, M = q − 2p (boundary p = q included).
        for p in [0.75, 1.0] {
            let (f, m) = paper_fm(l, r, p, 1.0);
            assert_eq!((f, m), (2.0 * p - 1.0, 1.0 - 2.0 * p), "p={p}");
        }
        // p > q: F = q, M = 3q − 4p.
        for (p, q) in [(2.0, 1.0), (1.5, 1.0), (3.0, 2.0)] {
            assert_eq!(paper_fm(l, r, p, q), (q, 3.0 * q - 4.0 * p), "p={p} q={q}");
        }
    }

    #[test]
    fn eq18_is_coulomb_like_in_both_directions() {
        // Driving exactly equal to resisting: no motion.
        assert_eq!(side_force(counts(2, 1, 0, 0), 2.0, 1.0), 0.0);
        assert_eq!(side_force(counts(2, 0, 1, 0), 2.0, 1.0), 0.0);
        assert_eq!(side_force(counts(0, 3, 0, 1), 2.0, 1.0), 5.0);
        assert_eq!(side_force(counts(0, 0, 3, 1), 2.0, 1.0), -5.0);
    }

    #[test]
    fn transitions_through_the_air_do_not_count() {
        let from: Command = "12341234".parse().unwrap();
        let to: Command = "23412341".parse().unwrap();
        // 1→2 propels; 2→3, 3→4, 4→1 involve a lifted state.
        let l = SideCounts::between(&from, &to, true);
        assert_eq!(l, counts(0, 1, 0, 0));
    }

    #[test]
    fn examples_from_commands_match_counts() {
        // The paper's Examples are printed with its own sign of the moment.
        let p = BoatParams {
            turn: TurnConvention::Paper,
            ..BoatParams::default()
        };
        let m = motion(
            &"11111111".parse().unwrap(),
            &"22222222".parse().unwrap(),
            &p,
        );
        assert_eq!((m.f, m.m), (16.0, 0.0));
        assert_eq!(m.dv_cm, 8.0); // eq 21: 0.5 × 16
        let m = motion(
            &"11112222".parse().unwrap(),
            &"22221111".parse().unwrap(),
            &p,
        );
        assert_eq!((m.f, m.m), (0.0, 16.0));
        assert!((m.dtheta_deg - 13.92).abs() < 1e-12); // eq 22: 0.87 × 16
        let m = motion(
            &"11111111".parse().unwrap(),
            &"11112222".parse().unwrap(),
            &p,
        );
        assert_eq!((m.f, m.m), (8.0, -8.0));
        let m = motion(
            &"22111113".parse().unwrap(),
            &"11112214".parse().unwrap(),
            &p,
        );
        assert_eq!((m.f, m.m), (Q, 3.0 * Q - 4.0 * P));
    }

    #[test]
    fn physical_convention_flips_only_the_moment() {
        let paper = BoatParams {
            turn: TurnConvention::Paper,
            ..BoatParams::default()
        };
        let phys = BoatParams::default();
        assert_eq!(
            phys.turn,
            TurnConvention::Physical,
            "the physics model's sign"
        );
        let (a, b): (Command, Command) = ("11111111".parse().unwrap(), "11112222".parse().unwrap());
        let mp = motion(&a, &b, &paper);
        let mq = motion(&a, &b, &phys);
        assert_eq!(mp.f, mq.f);
        assert_eq!(mp.m, -mq.m);
        // Right legs pushing: physically the body turns left (counter-clockwise).
        assert!(mq.dtheta_deg > 0.0);
    }

    #[test]
    fn eqs_23_to_25_use_the_old_heading() {
        let m = BoatMotion {
            f: 0.0,
            m: 0.0,
            dv_cm: 10.0,
            dtheta_deg: 90.0,
        };
        let p = advance(
            Pose {
                x: 1.0,
                y: 2.0,
                theta: 0.0,
            },
            &m,
        );
        assert!((p.x - 1.1).abs() < 1e-15);
        assert_eq!(p.y, 2.0);
        assert!((p.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        let q = advance(p, &m);
        assert!((q.x - 1.1).abs() < 1e-15);
        assert!((q.y - 2.1).abs() < 1e-15);
    }

    #[test]
    fn transition_support_keeps_only_the_legs_down_throughout() {
        let (a, b) =
            transition_supports(&"12341234".parse().unwrap(), &"21431243".parse().unwrap());
        // Down in both: L1 (1→2), L2 (2→1), R1 (1→1), R2 (2→2); the others are lifted with
        // their beta kept.
        assert_eq!(a.to_string(), "12341234");
        assert_eq!(b.to_string(), "21431243");
        let (a, b) =
            transition_supports(&"11111111".parse().unwrap(), &"13133131".parse().unwrap());
        assert_eq!(a.to_string(), "14144141");
        assert_eq!(b.to_string(), "13133131");
    }

    #[test]
    fn transition_support_makes_a_support_swap_a_fall() {
        // Tetrapod A down → tetrapod B down in one move: each configuration is stable, but
        // no leg is down throughout.
        let robot = RobotSpec::oct1b();
        let (from, to): (Command, Command) =
            ("13133131".parse().unwrap(), "31311313".parse().unwrap());
        let mut fin = BoatModel::new(robot.clone(), BoatParams::default());
        fin.place(from, Pose::default());
        assert!(fin.step(&to).stable);
        let mut tr = BoatModel::new(
            robot,
            BoatParams {
                support: Support::Transition,
                ..BoatParams::default()
            },
        );
        tr.place(from, Pose::default());
        assert!(!tr.step(&to).stable);
        // Lifting the swing legs from a full stance keeps four legs down: stable.
        tr.place(Command::STANDING, Pose::default());
        assert!(tr.step(&from).stable);
    }

    #[test]
    fn a_fall_neither_moves_nor_changes_configuration() {
        let mut b = BoatModel::new(RobotSpec::oct1b(), BoatParams::default());
        b.place(Command::STANDING, Pose::default());
        let s = b.step(&"11113333".parse().unwrap());
        assert!(!s.stable);
        assert_eq!(s.pose, Pose::default());
        assert_eq!(b.command(), Command::STANDING);
        let s = b.step(&"22222222".parse().unwrap());
        assert!(s.stable);
        assert!((s.pose.x - 0.08).abs() < 1e-15);
        assert_eq!(b.command().to_string(), "22222222");
    }

    fn noisy(noise: BoatNoise) -> BoatModel {
        BoatModel::for_run(
            RobotSpec::oct1b(),
            BoatParams {
                noise,
                ..BoatParams::default()
            },
            5,
        )
    }

    #[test]
    fn step_noise_moves_the_pose_reproducibly_but_never_on_a_fall() {
        let noise = BoatNoise {
            dv_sd_cm: 1.0,
            dtheta_sd_deg: 2.0,
            lateral_sd_cm: 0.5,
            ..BoatNoise::default()
        };
        let run = |b: &mut BoatModel| {
            b.reset(&Command::STANDING, Pose::default()).unwrap();
            let a = b.step(&"22222222".parse().unwrap()).pose;
            let fall = b.step(&"11113333".parse().unwrap());
            assert!(!fall.stable);
            assert_eq!(fall.pose, a, "a fall does not move, noise or not");
            (a, b.step(&"11111111".parse().unwrap()).pose)
        };
        let (a, c) = run(&mut noisy(noise.clone()));
        assert_ne!(a.x, 0.08, "noise on Δv");
        assert!(
            (a.x - 0.08).abs() < 0.05 && a.y != 0.0 && a.theta != 0.0,
            "{a:?}"
        );
        // 22222222 → 11111111 makes no force: only the noise moves the body.
        assert!(c != a, "noise on a still step too");
        assert_eq!(
            run(&mut noisy(noise.clone())),
            (a, c),
            "same seed, same draws"
        );
        let other = BoatNoise {
            seed: Some(9),
            ..noise
        };
        assert_ne!(run(&mut noisy(other)).0, a, "the noise seed matters");
    }

    #[test]
    fn randomization_draws_new_parameters_each_episode() {
        let mut b = noisy(BoatNoise {
            p_spread: 0.3,
            c_v_spread: 0.2,
            min_margin_range: Some([0.0, 0.05]),
            ..BoatNoise::default()
        });
        let mut seen = Vec::new();
        for _ in 0..20 {
            b.reset(&Command::STANDING, Pose::default()).unwrap();
            let e = b.episode_params().clone();
            assert!((1.4..=2.6).contains(&e.p), "{}", e.p);
            assert!((0.4..=0.6).contains(&e.c_v), "{}", e.c_v);
            assert_eq!((e.q, e.c_theta), (1.0, 0.87), "not randomized");
            assert!((0.0..=0.05).contains(&e.min_margin));
            seen.push(e.p);
        }
        seen.sort_by(f64::total_cmp);
        seen.dedup();
        assert_eq!(seen.len(), 20, "a new draw every episode");
        assert_eq!(
            b.params(),
            &BoatParams {
                noise: b.params().noise.clone(),
                ..BoatParams::default()
            }
        );
        // The episode's parameters are the ones the step uses: Example 1 moves c_v × 8p.
        let e = b.episode_params().clone();
        b.place(Command::STANDING, Pose::default());
        let s = b.step(&"22222222".parse().unwrap());
        assert!((s.motion.dv_cm - e.c_v * 8.0 * e.p).abs() < 1e-12);
    }

    #[test]
    fn noise_off_is_not_written_and_on_is() {
        let off = toml::to_string(&BoatParams::default()).unwrap();
        assert!(!off.contains("noise"), "{off}");
        let on = BoatParams {
            noise: BoatNoise {
                dv_sd_cm: 0.5,
                ..BoatNoise::default()
            },
            ..BoatParams::default()
        };
        let text = toml::to_string(&on).unwrap();
        let back: BoatParams = toml::from_str(&text).unwrap();
        assert_eq!(back, on, "{text}");
    }

    #[test]
    fn a_phased_stroke_counts_every_leg_down_during_it() {
        let (a, b): (Command, Command) = ("31131111".parse().unwrap(), "12341111".parse().unwrap());
        let c = |n11, n12| SideCounts {
            n11,
            n12,
            n21: 0,
            n22: 0,
        };
        // Simultaneous: the landing L1 and the lifting L3 are in the air, ignored.
        assert_eq!(
            stroke_counts(Execution::Simultaneous, &a, &b),
            [c(1 - 1, 1), c(4, 0)]
        );
        // Land, sweep, lift: L1 has landed and L3 not yet lifted, both resist.
        assert_eq!(
            stroke_counts(Execution::LandSweepLift, &a, &b),
            [c(2, 1), c(4, 0)]
        );
        // Land, lift, sweep: L1 resists, L3 is already up.
        assert_eq!(
            stroke_counts(Execution::LandLiftSweep, &a, &b),
            [c(1, 1), c(4, 0)]
        );
        // A move without a stroke does not move the body.
        let lift: Command = "41111111".parse().unwrap();
        let m = move_motion(
            Execution::LandSweepLift,
            &Command::STANDING,
            &lift,
            &BoatParams::default(),
        );
        assert_eq!((m.dv_cm, m.dtheta_deg), (0.0, 0.0));
    }

    #[test]
    fn a_phased_boat_asks_every_phase_to_hold_the_body() {
        let robot = RobotSpec::oct1b();
        let params = BoatParams {
            min_margin: 0.02,
            ..BoatParams::default()
        };
        let mut simultaneous = BoatModel::new(robot.clone(), params.clone());
        let mut phased = BoatModel::new(robot, params).with_controller(Controller {
            execution: Execution::LandSweepLift,
            ..Controller::default()
        });
        let (mut only_final, mut both) = (0, 0);
        for to in Command::all().step_by(7) {
            let from = Command::from_index(to.index() * 31 % 65_536).unwrap();
            simultaneous.place(from, Pose::default());
            phased.place(from, Pose::default());
            let s = simultaneous.step(&to).stable;
            let p = phased.step(&to).stable;
            assert!(!p || s, "{to}: a phased move stable whose end is not");
            only_final += (s && !p) as usize;
            both += (s && p) as usize;
        }
        // A phase's support (legs lifted before the stroke, or not yet landed) can be
        // weaker than the end's.
        assert!(only_final > 0 && both > 0, "{only_final} {both}");
    }

    #[test]
    fn a_measured_table_moves_the_moves_it_holds_and_leaves_the_rest_to_eqs_16_to_22() {
        use crate::table::{build_table, MeasuredMove};
        // Example 1 (all eight legs push back from standing): key ((4, 0), (4, 0)).
        let ex1: Command = "22222222".parse().unwrap();
        let key = move_key(stroke_counts(
            Execution::Simultaneous,
            &Command::STANDING,
            &ex1,
        ));
        assert_eq!(key, ((4, 0), (4, 0)));
        let table = build_table(&[MeasuredMove {
            key,
            dv_cm: 3.0,
            lateral_cm: 0.5,
            dtheta_deg: 1.0,
        }]);
        let params = BoatParams {
            table,
            ..BoatParams::default()
        };
        let mut b = BoatModel::new(RobotSpec::oct1b(), params.clone());
        b.place(Command::STANDING, Pose::default());
        let s = b.step(&ex1);
        assert_eq!((s.motion.dv_cm, s.motion.dtheta_deg), (3.0, 1.0));
        // Forward 3 cm along the old heading, 0.5 cm to its left.
        assert!((s.pose.x - 0.03).abs() < 1e-12 && (s.pose.y - 0.005).abs() < 1e-12);
        // A key the table lacks: the linear form, as without a table.
        let other: Command = "22221111".parse().unwrap();
        b.place(Command::STANDING, Pose::default());
        let linear = motion(&Command::STANDING, &other, &BoatParams::default());
        assert_eq!(b.step(&other).motion, linear);
    }
}
