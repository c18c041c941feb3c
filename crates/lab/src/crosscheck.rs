//! Cross-check of the two stability judges: the boat model's geometric verdict
//! ([`gaitlab_core::stability::command_margin`]) against the rapier physics model
//! ([`gaitlab_physics::PhysicsModel`]) on a sample of commands.
//!
//! This module owns the sample ([`sample_commands`]), the per-command comparison
//! ([`CrossCheckRow`]), the summary ([`CrossCheck`]: the 2×2 table, the named kinds of
//! disagreement with example commands, the margin signs, the foot-contact check) and its
//! Markdown rendering. It drives the physics model only through [`Body`], so nothing of
//! rapier shows here. [`run_and_write`] is `gaitlab stability --physics`: it loads the
//! inputs, runs the check and writes its report.

use gaitlab_physics::PhysicsSpec;
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::files::{self, FileError, PlotWriteError};
use crate::markdown::{Align::*, Table};
use crate::outputs::{write_csv, write_json, OutputError};
use gaitlab_core::action::{Command, N_COMMANDS, N_LEGS};
use gaitlab_core::body::{Body, Pose};
use gaitlab_core::progress::{Phase, Progress};
use gaitlab_core::robot::RobotSpec;
use gaitlab_core::stability::{command_margin, is_stable};
use gaitlab_physics::overrides::Overrides;
use gaitlab_physics::{PhysicsError, PhysicsModel, PhysicsParams};
use rayon::prelude::*;

/// How many example commands each tally keeps (enough for the docs).
pub(crate) const MAX_EXAMPLES: usize = 20;

/// `n` distinct commands drawn uniformly without replacement from the 65 536, in the
/// order drawn, from `ChaCha8Rng::seed_from_u64(seed)`. The same `(n, seed)` always gives
/// the same list. `n` above 65 536 is clamped to 65 536 (every command, shuffled): a
/// sample cannot be larger than the population.
pub fn sample_commands(n: usize, seed: u64) -> Vec<Command> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rand::seq::index::sample(&mut rng, N_COMMANDS, n.min(N_COMMANDS))
        .into_iter()
        // Every index is below N_COMMANDS, so nothing is dropped.
        .filter_map(Command::from_index)
        .collect()
}

/// How the physics model is put into a command's configuration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// `reset(command)`: placed in the configuration on the ground and left to settle.
    /// This is static stability, what the boat model judges.
    #[default]
    Static,
    /// `reset(STANDING)` then `execute(command)`: the servos move there from standing.
    /// Adds the dynamics of the move (feet dragging, momentum) to the verdict.
    FromStanding,
}

/// Settings of a cross-check beyond the commands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossCheckOptions {
    /// The boat model's threshold: stable iff margin > `min_margin` (m).
    pub min_margin: f64,
    pub placement: Placement,
    /// Number of chunks the commands are split into, one physics model each; `None`:
    /// the pool's thread count (docs/architecture.md, "The thread pool"). The result does
    /// not depend on it (every reset builds a fresh world); it is here so that tests can
    /// show that.
    pub chunks: Option<usize>,
}

impl Default for CrossCheckOptions {
    fn default() -> Self {
        CrossCheckOptions {
            min_margin: gaitlab_boat::BoatParams::default().min_margin,
            placement: Placement::Static,
            chunks: None,
        }
    }
}

/// Why the two models disagree on a command's stability.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DisagreementKind {
    /// Boat stable; the physical body fell (body on the ground or tilted > fall_tilt).
    Tipped,
    /// Boat stable; the body stayed up but fewer than three feet (or collinear ones)
    /// touch the ground, so physics has no support polygon (a down foot lost contact).
    StoodUnsupported,
    /// Boat stable; the body stayed up but the centre of mass is on or outside the
    /// polygon of the feet actually in contact (margin ≤ 0).
    StoodOutside,
    /// Boat unstable; physics stable, with a lifted (code 3–4) foot on the ground
    /// among its supports.
    HeldByLiftedFoot,
    /// Boat unstable; physics stable on exactly the commanded feet: the settled feet or
    /// centre of mass moved enough to bring the margin above zero.
    SettledOnCommandedFeet,
    /// Boat unstable; physics stable on a subset of the commanded feet (a down foot off
    /// the ground, no lifted foot on it).
    SettledOnFewerFeet,
}

impl DisagreementKind {
    /// Every kind, in report order: boat-stable kinds first.
    pub const ALL: [DisagreementKind; 6] = [
        DisagreementKind::Tipped,
        DisagreementKind::StoodUnsupported,
        DisagreementKind::StoodOutside,
        DisagreementKind::HeldByLiftedFoot,
        DisagreementKind::SettledOnCommandedFeet,
        DisagreementKind::SettledOnFewerFeet,
    ];

    /// One line for the docs.
    pub(crate) fn description(self) -> &'static str {
        match self {
            DisagreementKind::Tipped => "boat stable, physics fell",
            DisagreementKind::StoodUnsupported => {
                "boat stable, physics upright on < 3 feet in contact"
            }
            DisagreementKind::StoodOutside => {
                "boat stable, physics upright with margin ≤ 0 over the feet in contact"
            }
            DisagreementKind::HeldByLiftedFoot => {
                "boat unstable, physics stable with a lifted foot on the ground"
            }
            DisagreementKind::SettledOnCommandedFeet => {
                "boat unstable, physics stable on exactly the commanded feet"
            }
            DisagreementKind::SettledOnFewerFeet => {
                "boat unstable, physics stable on fewer than the commanded feet"
            }
        }
    }

    /// Whether the boat called these commands stable.
    pub fn boat_stable(self) -> bool {
        matches!(
            self,
            DisagreementKind::Tipped
                | DisagreementKind::StoodUnsupported
                | DisagreementKind::StoodOutside
        )
    }
}

/// A count and the first commands (in sample order) that it counted.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Tally {
    pub count: usize,
    /// Up to [`MAX_EXAMPLES`] command strings.
    pub examples: Vec<String>,
}

impl Tally {
    fn add(&mut self, command: &str) {
        self.count += 1;
        if self.examples.len() < MAX_EXAMPLES {
            self.examples.push(command.to_string());
        }
    }
}

/// One kind of disagreement and its tally.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KindTally {
    pub kind: DisagreementKind,
    #[serde(flatten)]
    pub tally: Tally,
}

/// The 2×2 table, boat verdict first.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct StabilityTable {
    /// Boat stable, physics stable.
    pub both_stable: usize,
    /// Boat stable, physics unstable.
    pub boat_only: usize,
    /// Boat unstable, physics stable.
    pub physics_only: usize,
    /// Boat unstable, physics unstable.
    pub both_unstable: usize,
}

impl StabilityTable {
    pub fn total(&self) -> usize {
        self.both_stable + self.boat_only + self.physics_only + self.both_unstable
    }
}

/// The signs of the two margins, independent of falls and thresholds.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MarginSigns {
    /// Commands where both models have a margin.
    pub compared: usize,
    /// ... of which the signs (> 0 or not) differ.
    pub sign_differs: Tally,
    /// ... of those, the ones where the physical body did not fall. A fallen body lies
    /// on its lifted legs, whose feet then span a polygon around the centre of mass:
    /// most sign differences are those and say nothing about the margins.
    pub sign_differs_upright: Tally,
    /// Boat has a margin, physics none (< 3 feet in contact).
    pub physics_none: Tally,
    /// Physics has a margin, boat none (< 3 feet commanded down).
    pub boat_none: Tally,
}

/// Over the commands both models call stable: does each foot's real contact equal its
/// code's `is_down()`?
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FootContactCheck {
    /// Commands both models call stable.
    pub commands: usize,
    /// (command, leg) pairs looked at: 8 per command.
    pub pairs: usize,
    /// Pairs where the contact equals `is_down()`.
    pub matching_pairs: usize,
    /// Pairs with a foot coded down (1–2) that does not touch the ground.
    pub down_foot_off: usize,
    /// Pairs with a foot coded up (3–4) that touches the ground.
    pub lifted_foot_on: usize,
    /// Commands with at least one mismatching leg.
    pub mismatched: Tally,
}

/// The summary of a cross-check.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CrossCheck {
    /// Seed of [`sample_commands`] when the commands came from it; the caller sets it
    /// ([`cross_check`] only sees the commands).
    pub seed: Option<u64>,
    pub placement: Placement,
    pub min_margin: f64,
    /// Number of commands checked.
    pub sampled: usize,
    pub table: StabilityTable,
    /// (both stable + both unstable) / sampled; 0 for an empty sample.
    pub agreement: f64,
    /// Every [`DisagreementKind`], in [`DisagreementKind::ALL`] order; the boat-stable
    /// kinds sum to `table.boat_only`, the others to `table.physics_only`.
    pub disagreements: Vec<KindTally>,
    pub margin_signs: MarginSigns,
    pub foot_contacts: FootContactCheck,
}

/// One command of a cross-check, for a CSV.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CrossCheckRow {
    pub command: String,
    pub boat_margin: Option<f64>,
    pub boat_stable: bool,
    pub physics_stable: bool,
    /// The physical body fell ([`PhysicsModel::fallen`]).
    pub physics_fell: bool,
    /// Margin over the feet actually in contact.
    pub physics_margin: Option<f64>,
    /// Every foot's contact equals its code's `is_down()`.
    pub contacts_match: bool,
    pub feet_in_contact: usize,
    /// Real foot contacts, one character per leg in command order: `1` on the ground.
    pub physics_contacts: String,
    /// Body height above the ground after settling, m.
    pub physics_height: f64,
    /// Largest of |roll| and |pitch| after settling, rad.
    pub physics_tilt: f64,
    /// The kind of disagreement, if the verdicts differ.
    pub disagreement: Option<DisagreementKind>,
}

impl CrossCheckRow {
    fn new(command: &Command, boat_margin: Option<f64>, min_margin: f64, physics: Physics) -> Self {
        let boat_stable = is_stable(boat_margin, min_margin);
        let contacts = physics.contacts;
        let down = command.0.map(|a| a.is_down());
        let lifted_on = (0..N_LEGS).any(|i| contacts[i] && !down[i]);
        let disagreement = match (boat_stable, physics.stable) {
            (true, false) if physics.fell => Some(DisagreementKind::Tipped),
            (true, false) if physics.margin.is_none() => Some(DisagreementKind::StoodUnsupported),
            (true, false) => Some(DisagreementKind::StoodOutside),
            (false, true) if lifted_on => Some(DisagreementKind::HeldByLiftedFoot),
            (false, true) if contacts == down => Some(DisagreementKind::SettledOnCommandedFeet),
            (false, true) => Some(DisagreementKind::SettledOnFewerFeet),
            _ => None,
        };
        CrossCheckRow {
            command: command.to_string(),
            boat_margin,
            boat_stable,
            physics_stable: physics.stable,
            physics_fell: physics.fell,
            physics_margin: physics.margin,
            contacts_match: contacts == down,
            feet_in_contact: contacts.iter().filter(|&&c| c).count(),
            physics_contacts: contacts
                .iter()
                .map(|&c| if c { '1' } else { '0' })
                .collect(),
            physics_height: physics.height,
            physics_tilt: physics.tilt,
            disagreement,
        }
    }
}

/// What the physics model reported for one command.
#[derive(Clone, Copy, Debug)]
struct Physics {
    stable: bool,
    fell: bool,
    margin: Option<f64>,
    contacts: [bool; N_LEGS],
    height: f64,
    tilt: f64,
}

fn run_physics(
    model: &mut PhysicsModel,
    command: &Command,
    placement: Placement,
) -> Result<Physics, PhysicsError> {
    let o = match placement {
        Placement::Static => model.reset(command, Pose::default())?,
        Placement::FromStanding => {
            model.reset(&Command::STANDING, Pose::default())?;
            // Without the set-back after a fall: the verdict is about where the move ends.
            model.move_to(command)?
        }
    };
    let (roll, pitch, height) = model.roll_pitch_height();
    Ok(Physics {
        stable: o.stable,
        fell: model.fallen(),
        margin: o.margin,
        contacts: o.contacts,
        height,
        tilt: roll.abs().max(pitch.abs()),
    })
}

/// Judge every command with both models, reset placement ([`Placement::Static`]), on
/// all available cores. See [`cross_check_with`].
pub fn cross_check(
    robot: &RobotSpec,
    make_model: &(dyn Fn() -> Result<PhysicsModel, PhysicsError> + Sync),
    commands: &[Command],
    min_margin: f64,
    progress: &dyn Progress,
) -> Result<(CrossCheck, Vec<CrossCheckRow>), PhysicsError> {
    let options = CrossCheckOptions {
        min_margin,
        ..CrossCheckOptions::default()
    };
    cross_check_with(robot, make_model, commands, &options, progress)
}

/// Judge every command with both models: the boat margin from `robot`, the physics
/// verdict from a model built by `make_model` once per chunk of commands. Rows come in
/// the order of `commands` and, since every reset builds a fresh world, are
/// bit-identical whatever the number of chunks or threads. `progress` ticks once per
/// command. The first physics error, in command order, is returned.
pub fn cross_check_with(
    robot: &RobotSpec,
    make_model: &(dyn Fn() -> Result<PhysicsModel, PhysicsError> + Sync),
    commands: &[Command],
    options: &CrossCheckOptions,
    progress: &dyn Progress,
) -> Result<(CrossCheck, Vec<CrossCheckRow>), PhysicsError> {
    let chunks = options
        .chunks
        .unwrap_or_else(rayon::current_num_threads)
        .clamp(1, commands.len().max(1));
    let size = commands.len().div_ceil(chunks).max(1);
    let parts: Vec<&[Command]> = commands.chunks(size).collect();
    let done: Vec<_> = parts
        .par_iter()
        .map(|part: &&[Command]| {
            // One model per chunk: building it parses the URDF, a reset only clones a world.
            let mut model = make_model()?;
            part.iter()
                .map(|c| {
                    let physics = run_physics(&mut model, c, options.placement)?;
                    progress.tick();
                    Ok(CrossCheckRow::new(
                        c,
                        command_margin(robot, c),
                        options.min_margin,
                        physics,
                    ))
                })
                .collect::<Result<Vec<_>, PhysicsError>>()
        })
        .collect();
    let mut rows = Vec::with_capacity(commands.len());
    for part in done {
        rows.extend(part?);
    }
    Ok((CrossCheck::from_rows(&rows, options), rows))
}

impl CrossCheck {
    /// Summarise rows (in their order, which decides the examples kept).
    pub(crate) fn from_rows(rows: &[CrossCheckRow], options: &CrossCheckOptions) -> Self {
        let mut table = StabilityTable::default();
        let mut kinds: Vec<KindTally> = DisagreementKind::ALL
            .iter()
            .map(|&kind| KindTally {
                kind,
                tally: Tally::default(),
            })
            .collect();
        let mut signs = MarginSigns::default();
        let mut feet = FootContactCheck::default();
        for r in rows {
            match (r.boat_stable, r.physics_stable) {
                (true, true) => table.both_stable += 1,
                (true, false) => table.boat_only += 1,
                (false, true) => table.physics_only += 1,
                (false, false) => table.both_unstable += 1,
            }
            if let Some(k) = r.disagreement {
                if let Some(t) = kinds.iter_mut().find(|t| t.kind == k) {
                    t.tally.add(&r.command);
                }
            }
            match (r.boat_margin, r.physics_margin) {
                (Some(b), Some(p)) => {
                    signs.compared += 1;
                    if (b > 0.0) != (p > 0.0) {
                        signs.sign_differs.add(&r.command);
                        if !r.physics_fell {
                            signs.sign_differs_upright.add(&r.command);
                        }
                    }
                }
                (Some(_), None) => signs.physics_none.add(&r.command),
                (None, Some(_)) => signs.boat_none.add(&r.command),
                (None, None) => {}
            }
            if r.boat_stable && r.physics_stable {
                feet.commands += 1;
                feet.pairs += N_LEGS;
                let codes = r.command.bytes();
                for (code, on) in codes.zip(r.physics_contacts.bytes()) {
                    let down = matches!(code, b'1' | b'2');
                    let on = on == b'1';
                    if down == on {
                        feet.matching_pairs += 1;
                    } else if down {
                        feet.down_foot_off += 1;
                    } else {
                        feet.lifted_foot_on += 1;
                    }
                }
                if !r.contacts_match {
                    feet.mismatched.add(&r.command);
                }
            }
        }
        let agreement = if rows.is_empty() {
            0.0
        } else {
            (table.both_stable + table.both_unstable) as f64 / rows.len() as f64
        };
        CrossCheck {
            seed: None,
            placement: options.placement,
            min_margin: options.min_margin,
            sampled: rows.len(),
            table,
            agreement,
            disagreements: kinds,
            margin_signs: signs,
            foot_contacts: feet,
        }
    }

    /// A short Markdown summary: the 2×2 table, the kinds of disagreement with a few
    /// examples, the foot-contact check.
    pub fn markdown(&self) -> String {
        let placement = match self.placement {
            Placement::Static => "placed by reset (static)",
            Placement::FromStanding => "executed from standing",
        };
        let seed = self.seed.map_or(String::new(), |s| format!(", seed {s}"));
        let t = &self.table;
        let mut s = format!(
            "Boat verdict vs physics ({placement}) on {} commands{seed}; agreement {:.1} %.\n\n",
            self.sampled,
            100.0 * self.agreement
        );
        let mut verdicts =
            Table::new(&["boat \\ physics", "stable", "unstable"]).align(&[Plain, Right, Right]);
        verdicts
            .row(vec![
                "stable".into(),
                t.both_stable.to_string(),
                t.boat_only.to_string(),
            ])
            .row(vec![
                "unstable".into(),
                t.physics_only.to_string(),
                t.both_unstable.to_string(),
            ]);
        s.push_str(&format!("{verdicts}\n"));
        let mut kinds =
            Table::new(&["disagreement", "count", "examples"]).align(&[Plain, Right, Plain]);
        for k in &self.disagreements {
            let ex: Vec<&str> = k
                .tally
                .examples
                .iter()
                .take(5)
                .map(String::as_str)
                .collect();
            kinds.row(vec![
                k.kind.description().to_string(),
                k.tally.count.to_string(),
                ex.join(", "),
            ]);
        }
        s.push_str(&kinds.to_string());
        let m = &self.margin_signs;
        s.push_str(&format!(
            "\nMargin signs differ on {} of {} commands with both margins ({} with the body \
             upright).\n",
            m.sign_differs.count, m.compared, m.sign_differs_upright.count
        ));
        let f = &self.foot_contacts;
        s.push_str(&format!(
            "Foot contacts of the {} commands both call stable: {} of {} (command, leg) pairs \
             match the codes ({} down feet off the ground, {} lifted feet on it; {} commands \
             with a mismatch).\n",
            f.commands,
            f.matching_pairs,
            f.pairs,
            f.down_foot_off,
            f.lifted_foot_on,
            f.mismatched.count
        ));
        s
    }
}

/// A cross-check as `gaitlab stability --physics` runs it: a sample of commands, both
/// judges on the same robot, the report written to a directory.
#[derive(Clone, Copy, Debug)]
pub struct CrossCheckRequest<'a> {
    /// The robot, the overrides and the physics parameters: the robot's overrides apply
    /// to both judges, friction and gains to physics only.
    pub robot: PhysicsSpec<'a>,
    /// The boat model's threshold (m); must be finite.
    pub min_margin: f64,
    /// Commands in the sample, 1 to 65 536, drawn by [`sample_commands`] from `seed`.
    pub samples: usize,
    pub seed: u64,
    pub placement: Placement,
    /// Output directory; `None`: `results/stability`.
    pub out: Option<&'a Path>,
}

/// A cross-check done and written.
#[derive(Clone, Debug)]
pub struct CrossCheckOutcome {
    pub check: CrossCheck,
    /// Where crosscheck.json, crosscheck.csv and margins.svg are.
    pub dir: PathBuf,
}

/// Why a cross-check could not be run or written.
#[derive(Debug, thiserror::Error)]
pub enum CrossCheckError {
    #[error("--min-margin must be a finite number, got {0}")]
    MinMargin(f64),
    #[error("--samples must be between 1 and 65536, got {0}")]
    Samples(usize),
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    #[error(transparent)]
    File(#[from] FileError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Plot(#[from] PlotWriteError),
}

/// Run the cross-check of `request` and write, to its directory, crosscheck.json (the
/// URDF, overrides and physics parameters used, then the summary), crosscheck.csv (one
/// row per command) and margins.svg (the two margins of every upright command). Inputs
/// are checked, in flag order, before any physics runs; then `progress` hears the phase
/// "boat vs physics" start and a tick per command.
pub fn run_and_write(
    request: &CrossCheckRequest,
    progress: &dyn Progress,
) -> Result<CrossCheckOutcome, CrossCheckError> {
    let r = request;
    if !r.min_margin.is_finite() {
        return Err(CrossCheckError::MinMargin(r.min_margin));
    }
    if r.samples == 0 || r.samples > N_COMMANDS {
        return Err(CrossCheckError::Samples(r.samples));
    }
    let target = r.robot;
    // Both judges see the same (overridden) robot.
    let (robot, _) = target.robot_and_model()?;
    let make = || target.model();
    let commands = sample_commands(r.samples, r.seed);
    let options = CrossCheckOptions {
        min_margin: r.min_margin,
        placement: r.placement,
        chunks: None,
    };
    // Once the inputs are loaded, so that an error in them comes before any progress.
    progress.start(Phase::Named("boat vs physics"), commands.len() as u64);
    let (mut check, rows) = cross_check_with(&robot, &make, &commands, &options, progress)?;
    check.seed = Some(r.seed);
    let dir = r
        .out
        .map_or_else(|| Path::new("results").join("stability"), Path::to_path_buf);
    let report = Report {
        urdf: target.urdf_label,
        overrides: target.overrides,
        physics: target.physics,
        check: &check,
    };
    write_report(&dir, &report, &rows, r.seed)?;
    Ok(CrossCheckOutcome { check, dir })
}

/// crosscheck.json: what was checked, then the summary.
#[derive(Serialize)]
struct Report<'a> {
    urdf: &'a str,
    overrides: &'a Overrides,
    physics: &'a PhysicsParams,
    #[serde(flatten)]
    check: &'a CrossCheck,
}

/// The three files of a cross-check in `dir`; `seed` is the sample's.
fn write_report(
    dir: &Path,
    report: &Report,
    rows: &[CrossCheckRow],
    seed: u64,
) -> Result<(), CrossCheckError> {
    write_json(&dir.join("crosscheck.json"), report)?;
    write_csv(&dir.join("crosscheck.csv"), rows)?;
    // A robot lying on its lifted legs has a support polygon of other feet and a
    // margin that says nothing about the commanded stance: compare upright robots only.
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| !r.physics_fell)
        .filter_map(|r| Some((r.boat_margin? * 1000.0, r.physics_margin? * 1000.0)))
        .collect();
    files::write_plot(
        &dir.join("margins.svg"),
        gaitlab_plot::margin_scatter(
            &format!(
                "Stability margin, boat vs physics: {} upright commands (seed {seed})",
                points.len(),
            ),
            &points,
        ),
    )?;
    Ok(())
}
