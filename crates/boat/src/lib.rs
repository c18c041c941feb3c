//! The paper's minimal "virtual boat" model of OCT1-b (§4, eqs 16-25), a
//! [`gaitlab_core::body::Body`], with its parameters and optional noise.

pub mod boat;
pub mod noise;
