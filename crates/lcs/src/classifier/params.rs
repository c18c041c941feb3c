//! The classifier system's parameters, named after the paper's symbols, and the options
//! for the readings the paper leaves open (docs/decisions.md §3).

use serde::{Deserialize, Serialize};

/// How the indefinite rule's utility evolves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum IndefiniteUtility {
    /// Updated like any rule's (payoff, bucket brigade, evaporation), tax-free. Default.
    #[default]
    Learned,
    /// Frozen at u0 (for comparison; a prototype rarely learned with it, docs/decisions.md §3).
    Frozen,
}

/// Who a punishment reaches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum PunishScope {
    /// Spread back along the winner chain like a reward (eq 6). Default.
    #[default]
    Chain,
    /// The current winner only.
    Winner,
}

/// When a definite winner reproduces a generalized child (eq 13).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Generalization {
    /// As printed: m_w < θ_r = exp(−T_r u_w). Default.
    #[default]
    Paper,
    /// The other reading of §2.4's prose: θ_r < m_w < 1 (a close but inexact match).
    Inverted,
}

/// Largest utility a rule may have (u0, and every rule of a rule set file): the paper's
/// u0 is 10 and a reward 5, so a utility near 1e9 would take some 10^8 rewards; larger
/// values can only come from an edited file (docs/limits.md).
pub(crate) const MAX_UTILITY: f64 = 1e9;

/// Deepest winner chain (chain_depth, N of eq 6); the default is 8.
pub(crate) const MAX_CHAIN_DEPTH: usize = 1_000;

/// Parameters of the classifier system, named after the paper's symbols. Defaults are
/// the paper's §5 values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClassifierParams {
    /// P for the global reward (reaching the goal). Default 5.
    pub global_reward: f64,
    /// P for the local reward (forward motion). Default 5.
    pub local_reward: f64,
    /// Punishment as a fraction of the punished rule's own utility: P = −f·u. Default 0.05.
    pub punishment_fraction: f64,
    /// u0: utility of the indefinite rule at the start. Default 10.
    pub u0: f64,
    /// u_min: definite rules whose utility falls below it are removed. Default 9.5.
    pub u_min: f64,
    /// c_f: tax rate of a definite winner (eq 9). Default 0.015.
    pub c_f: f64,
    /// γ: discount of the payoff along the winner chain (eq 6), 0 < γ < 1. Default 0.8.
    pub gamma: f64,
    /// κ: bucket brigade hand-over rate (eq 8), κ ∈ [0, 1]. Default 0.1.
    pub kappa: f64,
    /// η: evaporation rate on reaching the goal (eq 10), η < 1. Default 0.98.
    pub eta: f64,
    /// T: selection temperature (eq 5). Default 3.
    pub temperature: f64,
    /// T_m: matching constant (eq 4). Default 100.
    pub t_m: f64,
    /// T_r: reproduction threshold constant (eq 13). Default 0.5.
    pub t_r: f64,
    /// N: depth of the winner chain for profit sharing (eq 6); the payoff reaches the
    /// current winner and the N previous ones. Not given in the paper. Default 8: two
    /// cycles of the four Table 1 leg actions (back-down, lift, swing, lower), so a reward
    /// for a propulsive step reaches every rule of the cycles that set it up (γ⁸ = 0.17).
    /// In a sweep over 60 seeds (docs/interpretations.md) N = 8 learned in 59, N = 5 in 55.
    pub chain_depth: usize,
    /// λ used for the indefinite rule in eq (5) only (its W = 0 would give 0). Default 1.
    pub indefinite_lambda: f64,
    /// How the indefinite rule's utility evolves. Default `learned`.
    pub indefinite_utility: IndefiniteUtility,
    /// Who a punishment reaches. Default `chain`.
    pub punish: PunishScope,
    /// When a definite winner generalizes (eq 13). Default `paper` (m_w < θ_r).
    pub generalization: Generalization,
}

impl Default for ClassifierParams {
    fn default() -> Self {
        ClassifierParams {
            global_reward: 5.0,
            local_reward: 5.0,
            punishment_fraction: 0.05,
            u0: 10.0,
            u_min: 9.5,
            c_f: 0.015,
            gamma: 0.8,
            kappa: 0.1,
            eta: 0.98,
            temperature: 3.0,
            t_m: 100.0,
            t_r: 0.5,
            chain_depth: 8,
            indefinite_lambda: 1.0,
            indefinite_utility: IndefiniteUtility::Learned,
            punish: PunishScope::Chain,
            generalization: Generalization::Paper,
        }
    }
}

impl ClassifierParams {
    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        let finite = [
            ("global_reward", self.global_reward),
            ("local_reward", self.local_reward),
            ("punishment_fraction", self.punishment_fraction),
            ("u0", self.u0),
            ("u_min", self.u_min),
            ("c_f", self.c_f),
            ("gamma", self.gamma),
            ("kappa", self.kappa),
            ("eta", self.eta),
            ("temperature", self.temperature),
            ("t_m", self.t_m),
            ("t_r", self.t_r),
            ("indefinite_lambda", self.indefinite_lambda),
        ];
        for (name, v) in finite {
            if !v.is_finite() {
                return Err(format!("classifier.{name} must be finite, got {v}"));
            }
        }
        let check = |ok: bool, name: &str, rule: &str, v: f64| {
            if ok {
                Ok(())
            } else {
                Err(format!("classifier.{name} must be {rule}, got {v}"))
            }
        };
        check(
            self.u0 > 0.0 && self.u0 <= MAX_UTILITY,
            "u0",
            "in (0, 1e9]",
            self.u0,
        )?;
        check(self.u_min >= 0.0, "u_min", ">= 0", self.u_min)?;
        // A new rule starts at u0 (memorized) or near it: with u_min above u0 every new
        // rule would be removed at once, and nothing could be learned.
        if self.u_min > self.u0 {
            return Err(format!(
                "classifier.u_min ({}) must not be above classifier.u0 ({})",
                self.u_min, self.u0
            ));
        }
        if !(1..=MAX_CHAIN_DEPTH).contains(&self.chain_depth) {
            return Err(format!(
                "classifier.chain_depth must be in 1..={MAX_CHAIN_DEPTH} (0 would leave credit to no rule), got {}",
                self.chain_depth
            ));
        }
        check((0.0..1.0).contains(&self.c_f), "c_f", "in [0, 1)", self.c_f)?;
        check(
            self.gamma > 0.0 && self.gamma < 1.0,
            "gamma",
            "in (0, 1)",
            self.gamma,
        )?;
        check(
            (0.0..=1.0).contains(&self.kappa),
            "kappa",
            "in [0, 1]",
            self.kappa,
        )?;
        check(
            self.eta > 0.0 && self.eta < 1.0,
            "eta",
            "in (0, 1)",
            self.eta,
        )?;
        check(
            self.temperature > 0.0,
            "temperature",
            "> 0",
            self.temperature,
        )?;
        check(self.t_m >= 0.0, "t_m", ">= 0", self.t_m)?;
        check(self.t_r >= 0.0, "t_r", ">= 0", self.t_r)?;
        check(
            (0.0..1.0).contains(&self.punishment_fraction),
            "punishment_fraction",
            "in [0, 1)",
            self.punishment_fraction,
        )?;
        check(
            self.indefinite_lambda > 0.0 && self.indefinite_lambda <= 1.0,
            "indefinite_lambda",
            "in (0, 1]",
            self.indefinite_lambda,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nonsensical_values_are_refused_by_field() {
        let bad = |edit: fn(&mut ClassifierParams)| {
            let mut p = ClassifierParams::default();
            edit(&mut p);
            p.validate().unwrap_err()
        };
        assert!(ClassifierParams::default().validate().is_ok());
        let e = bad(|p| p.chain_depth = 0);
        assert!(
            e.starts_with("classifier.chain_depth must be in 1..=1000"),
            "{e}"
        );
        let e = bad(|p| p.u_min = 11.0);
        assert_eq!(
            e,
            "classifier.u_min (11) must not be above classifier.u0 (10)"
        );
        let e = bad(|p| p.u0 = 1e308);
        assert!(e.starts_with("classifier.u0 must be in (0, 1e9]"), "{e}");
        let e = bad(|p| p.gamma = f64::NAN);
        assert!(e.starts_with("classifier.gamma must be finite"), "{e}");
    }
}
