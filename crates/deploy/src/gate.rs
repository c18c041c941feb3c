//! The gate a rule set passes before the robot moves (docs/hardware.md, "The gate"): the
//! report's hashes match what is deployed, the report was made the way deploy runs, and
//! the recorded vetting, re-run now with the lab's own vetting code, reproduces the
//! report bit for bit and passes. The fields of a report can be edited by anyone; a
//! re-run cannot be argued with.

use gaitlab_physics::PhysicsSpec;
use serde::Serialize;
use serde_json::Value;

use gaitlab_core::execution::Controller;
use gaitlab_core::progress::Progress;
use gaitlab_lab::provenance::sha256_hex;
use gaitlab_lab::ruleset::RuleSetFile;
use gaitlab_lab::vetting::{self, VetReport, VetSettings};
use gaitlab_lcs::episode::Mode;
use gaitlab_physics::{Overrides, PhysicsParams};

/// Why a deployment was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("{report}: the rule set failed vetting ({reason}); deploy only what passed")]
    Failed { report: String, reason: String },
    #[error("{rules}: SHA-256 {found} is not the vetted {expected} (the rule set changed since vetting)")]
    RulesChanged {
        rules: String,
        expected: String,
        found: String,
    },
    #[error("{urdf}: SHA-256 {found} is not the vetted {expected} (the robot description changed since vetting)")]
    UrdfChanged {
        urdf: String,
        expected: String,
        found: String,
    },
    #[error("{report}: its parameters do not match its parameters_sha256 (the report was edited)")]
    ParametersChanged { report: String },
    #[error("{report}: parameters.controller ({vetted}) is not the controller of {rules} (params.controller: {found}); the robot must execute commands as they were vetted")]
    ControllerChanged {
        report: String,
        rules: String,
        vetted: String,
        found: String,
    },
    /// The report was made otherwise than deploy runs (learning, `--set`, other physics).
    #[error("{report}: {what}; deploy runs the rule set frozen on the robot's own description with the built-in physics, so only such a vetting vouches for it (`gaitlab vet --rules RULES --frozen`), or --force-unvetted")]
    NotAsDeployed { report: String, what: String },
    /// The re-run vetting differs from the report.
    #[error("{report}: the re-run vetting does not reproduce the report (the report was edited, or the vetting code changed): {differences}")]
    NotReproduced { report: String, differences: String },
    /// The recorded vetting could not be re-run at all.
    #[error("{report}: its vetting could not be re-run: {message}")]
    Rerun { report: String, message: String },
}

/// The rule set deployed, as the gate checks it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RuleSet<'a> {
    /// Names it in refusals and in the re-run's report.
    pub label: &'a str,
    pub file: &'a RuleSetFile,
    /// Its exact bytes: what the report's `rules.sha256` is of.
    pub bytes: &'a [u8],
}

/// The robot description deployed on. Named fields because two positional `&str`s
/// (text and label) compile in either order.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Urdf<'a> {
    /// Its text: what the report's `urdf.sha256` is of, and what the re-run simulates.
    pub xml: &'a str,
    /// Names it in refusals and in the re-run's report.
    pub label: &'a str,
}

/// What the gate is asked: may `rules` run on `urdf` on the word of `report`?
#[derive(Clone, Copy, Debug)]
pub(crate) struct Deployment<'a> {
    pub rules: RuleSet<'a>,
    pub urdf: Urdf<'a>,
    /// Names the report in refusals.
    pub report_label: &'a str,
    pub report: &'a VetReport,
}

/// A controller as one line, for messages: `land-sweep-lift, stroke_speed 1`.
fn describe(c: &Controller) -> String {
    format!("{}, stroke_speed {}", c.execution, c.stroke_speed)
}

/// Check that the report vouches for deploying the rule set's bytes (with its
/// controller) on the URDF, as far as its fields go: its parameters hash, the
/// controller, the rule set's and the URDF's hashes, its verdict. Cheap; the re-run
/// ([`reverify`]) comes after.
pub(crate) fn check(d: &Deployment) -> Result<(), Refusal> {
    let (report_path, report) = (d.report_label, d.report);
    let rules_path = d.rules.label;
    let rules_controller = &d.rules.file.params.controller;
    if report.parameters.sha256() != report.parameters_sha256 {
        return Err(Refusal::ParametersChanged {
            report: report_path.into(),
        });
    }
    // Before the rule set's hash: an edited controller is the likelier change, and this
    // names it.
    if report.parameters.controller != *rules_controller {
        return Err(Refusal::ControllerChanged {
            report: report_path.into(),
            rules: rules_path.into(),
            vetted: describe(&report.parameters.controller),
            found: describe(rules_controller),
        });
    }
    let found = sha256_hex(d.rules.bytes);
    if found != report.rules.sha256 {
        return Err(Refusal::RulesChanged {
            rules: rules_path.into(),
            expected: report.rules.sha256.clone(),
            found,
        });
    }
    let found = sha256_hex(d.urdf.xml.as_bytes());
    if found != report.urdf.sha256 {
        return Err(Refusal::UrdfChanged {
            urdf: d.urdf.label.into(),
            expected: report.urdf.sha256.clone(),
            found,
        });
    }
    if !report.verdict.passed {
        return Err(Refusal::Failed {
            report: report_path.into(),
            reason: report.verdict.reason.clone(),
        });
    }
    Ok(())
}

/// Check that the report was made the way deploy runs the rule set (before [`check`],
/// so that such a report is refused for that whatever its verdict): frozen (deploy does
/// not learn), without `--set` overrides (the robot is the URDF's), with the built-in
/// physics parameters (lenient physics is no evidence about the robot). The controller
/// is checked by [`check`]; `trials`, `seed` and `stop_at_fall` may be anything (they
/// change how much evidence, not what it is about; a trial stopped at its fall fails
/// all the same).
pub(crate) fn check_as_deployed(report_path: &str, report: &VetReport) -> Result<(), Refusal> {
    let p = &report.parameters;
    // Parameters that do not match their hash say nothing reliable about how the
    // report was made.
    if p.sha256() != report.parameters_sha256 {
        return Err(Refusal::ParametersChanged {
            report: report_path.into(),
        });
    }
    let refuse = |what: String| {
        Err(Refusal::NotAsDeployed {
            report: report_path.into(),
            what,
        })
    };
    if p.mode != Mode::Frozen {
        return refuse("it was vetted in learning mode (parameters.mode = \"learning\")".into());
    }
    if p.overrides != Overrides::default() {
        let set: Vec<String> = match to_value(&p.overrides) {
            Value::Object(m) => m
                .iter()
                .filter(|(_, v)| !v.is_null())
                .map(|(k, v)| format!("{k}={}", short(v)))
                .collect(),
            other => vec![short(&other)],
        };
        return refuse(format!(
            "it was vetted with --set overrides (parameters.overrides: {})",
            set.join(", ")
        ));
    }
    if p.physics != PhysicsParams::default() {
        let d = differences(
            &to_value(&PhysicsParams::default()),
            &to_value(&p.physics),
            "parameters.physics",
            ("built in", "vetted"),
        );
        return refuse(format!(
            "it was vetted with physics parameters other than the built-in ones ({d})"
        ));
    }
    Ok(())
}

/// Re-run the vetting the report records (the rule set, from its bytes, on the URDF,
/// with the report's physics, overrides, mode, trials, seed and stop_at_fall) and
/// refuse unless it reproduces the report bit for bit and passes.
/// Compared: `parameters`, `verdict` and every trial, as serialized (so every float
/// bit for bit; the JSON reader round-trips floats exactly). Not compared: the paths
/// the report names its files by (`rules.source`, `urdf.source`: where `vet` ran from,
/// the hashes are checked by [`check`]), `gaitlab_version`, and `boat_prediction`
/// (not part of the verdict, and made with a boat file deploy is not given).
pub(crate) fn reverify(d: &Deployment, progress: &dyn Progress) -> Result<(), Refusal> {
    let (report_path, report) = (d.report_label, d.report);
    let p = &report.parameters;
    // A report whose trial list does not fit its own counts is not re-run: its claimed
    // trial count could be anything.
    if report.trials.len() != p.trials || report.verdict.trials != p.trials {
        return Err(Refusal::NotReproduced {
            report: report_path.into(),
            differences: format!(
                "parameters.trials is {}, but the report lists {} trials and its verdict counts {}",
                p.trials,
                report.trials.len(),
                report.verdict.trials
            ),
        });
    }
    let target = PhysicsSpec {
        urdf_xml: d.urdf.xml,
        urdf_label: d.urdf.label,
        overrides: &p.overrides,
        // The physics in effect: the overrides set absolute values, so applying them
        // again gives the same parameters.
        physics: &p.physics,
    };
    let settings = VetSettings {
        enabled: true,
        trials: p.trials,
        mode: p.mode,
        seed: Some(p.seed),
        stop_at_fall: p.stop_at_fall,
        // The gate compares reports; frames would only cost time.
        ..VetSettings::default()
    };
    let rerun = vetting::vet(
        d.rules.file,
        d.rules.bytes,
        d.rules.label,
        &target,
        &settings,
        progress,
    )
    .map_err(|e| Refusal::Rerun {
        report: report_path.into(),
        message: e.to_string(),
    })?
    .report;
    let d = differences(
        &compared(report),
        &compared(&rerun),
        "",
        ("in the report", "in the re-run"),
    );
    if !d.is_empty() {
        return Err(Refusal::NotReproduced {
            report: report_path.into(),
            differences: d,
        });
    }
    if !rerun.verdict.passed {
        return Err(Refusal::Failed {
            report: report_path.into(),
            reason: rerun.verdict.reason,
        });
    }
    Ok(())
}

/// The parts of a report a re-run must reproduce.
fn compared(r: &VetReport) -> Value {
    serde_json::json!({
        "parameters": to_value(&r.parameters),
        "verdict": to_value(&r.verdict),
        "trials": to_value(&r.trials),
    })
}

fn to_value<T: Serialize>(v: &T) -> Value {
    serde_json::to_value(v).expect("report parts serialize")
}

/// At most this many differences are listed.
const MAX_LISTED: usize = 3;

/// The fields where `a` and `b` differ, as `path: A (label a), B (label b)`, the first
/// [`MAX_LISTED`] of them, values shortened; empty when none.
fn differences(a: &Value, b: &Value, root: &str, labels: (&str, &str)) -> String {
    let mut found = Vec::new();
    walk(a, b, root.to_string(), &mut found);
    let mut listed: Vec<String> = found
        .iter()
        .take(MAX_LISTED)
        .map(|(path, x, y)| {
            format!(
                "{path}: {} {}, {} {}",
                short(x),
                labels.0,
                short(y),
                labels.1
            )
        })
        .collect();
    if found.len() > MAX_LISTED {
        listed.push(format!("and {} more", found.len() - MAX_LISTED));
    }
    listed.join("; ")
}

fn walk(a: &Value, b: &Value, path: String, out: &mut Vec<(String, Value, Value)>) {
    let join = |key: &str| {
        if path.is_empty() {
            key.to_string()
        } else {
            format!("{path}.{key}")
        }
    };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let (u, v) = (
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                );
                walk(u, v, join(k), out);
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                walk(u, v, format!("{path}[{i}]"), out);
            }
        }
        _ if a != b => out.push((path, a.clone(), b.clone())),
        _ => {}
    }
}

/// A value for a message: at most 40 characters of its JSON.
fn short(v: &Value) -> String {
    let s = match v {
        Value::Array(a) => format!("{} entries", a.len()),
        _ => v.to_string(),
    };
    if s.chars().count() > 40 {
        format!("{}…", s.chars().take(40).collect::<String>())
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_name_the_field_and_both_values() {
        let a = serde_json::json!({"verdict": {"passed": false}, "trials": [{"steps": 3}]});
        let b = serde_json::json!({"verdict": {"passed": true}, "trials": [{"steps": 4}]});
        let d = differences(&a, &b, "", ("in the report", "in the re-run"));
        assert_eq!(
            d,
            "trials[0].steps: 3 in the report, 4 in the re-run; verdict.passed: false in the report, true in the re-run"
        );
        assert!(differences(&a, &a, "", ("x", "y")).is_empty());
        // Floats compare bit for bit: the next float up is a difference.
        let x = serde_json::json!({"m": 0.1});
        let y = serde_json::json!({"m": f64::from_bits(0.1f64.to_bits() + 1)});
        assert!(differences(&x, &y, "", ("a", "b")).starts_with("m: 0.1 a"));
    }

    #[test]
    fn long_lists_are_cut_short() {
        let a = serde_json::json!({"a": 1, "b": 2, "c": 3, "d": 4, "e": "x".repeat(100)});
        let b = serde_json::json!({"a": 2, "b": 3, "c": 4, "d": 5, "e": "y"});
        let d = differences(&a, &b, "p", ("u", "v"));
        assert!(d.ends_with("and 2 more"), "{d}");
        assert!(d.len() < 200, "{d}");
    }
}
