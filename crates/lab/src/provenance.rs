//! Provenance: the SHA-256 hashes that tie a report to the exact rule set, URDF and
//! parameters that produced it (deploy checks them before anything moves).

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// A file with its SHA-256.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hashed {
    /// Path or label of the file.
    pub source: String,
    /// SHA-256 of its bytes, lowercase hex.
    pub sha256: String,
}

/// SHA-256 of bytes, lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
