//! gaitlab: emergent gaits for the eight-legged OCT1-b robot.
//!
//! A learning classifier system (Svinin, Yamada & Ueda 2001, §2) learns gaits on the
//! paper's "virtual boat" model (§4). One episode loop drives any [`body::Body`].

pub mod action;
pub mod boat;
pub mod boat_params;
pub mod body;
pub mod calibration;
pub mod classifier;
pub mod comparison;
pub mod crosscheck;
pub mod deploy;
pub mod dynamixel;
pub mod episode;
pub mod experiment;
pub mod family;
pub mod files;
pub mod hardware;
pub mod history;
pub mod learning;
pub mod noise;
pub mod outputs;
pub mod overrides;
pub mod physics;
pub mod plot;
pub mod robot;
pub mod ruleset;
pub mod sampling;
pub mod serial_robot;
pub mod stability;
pub mod task;
pub mod trial;
pub mod urdf;
pub mod vetting;
pub mod virtual_robot;
pub mod virtual_servos;
