//! What the vetting units of one run share, and the inputs hash that marks each one
//! complete (`gaitlab_lab::units`); the protocol, the sweep and the family build on it.

use std::path::Path;

use crate::file::ExperimentFile;
use crate::part::Part;
use gaitlab_lab::provenance::sha256_hex;
use gaitlab_lab::ruleset::RuleSetText;
use gaitlab_lab::units::inputs_hash;

/// What the vetting units of one run share: the experiment, its [`crate::resume::experiment_hash`],
/// the learned rule sets in seed order, and the output directory.
pub(crate) struct Units<'a> {
    pub exp: &'a ExperimentFile,
    pub key: &'a str,
    pub rule_sets: &'a [RuleSetText],
    pub out: &'a Path,
    pub part: &'a Part,
}

impl Units<'_> {
    /// The inputs hash of a vetting unit: its kind and parameters, the experiment and
    /// the rule sets it vets.
    pub(crate) fn hash(&self, what: &str, rules: &[&RuleSetText]) -> String {
        vetting_hash(self.key, what, rules)
    }
}

/// The inputs hash of a vetting unit: its kind and parameters, the experiment and the
/// rule sets it vets.
pub(crate) fn vetting_hash(key: &str, what: &str, rules: &[&RuleSetText]) -> String {
    let shas: Vec<String> = rules
        .iter()
        .map(|r| sha256_hex(r.text.as_bytes()))
        .collect();
    let mut parts: Vec<&[u8]> = vec![what.as_bytes(), key.as_bytes()];
    parts.extend(shas.iter().map(|s| s.as_bytes()));
    inputs_hash(&parts)
}
