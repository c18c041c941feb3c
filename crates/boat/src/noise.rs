//! The envelope of noise on the boat model (Jakobi's minimal simulations; the paper's
//! closing "problem of correct modeling of noise"): per-step Gaussian noise on the
//! displacement and rotation the boat computes, and per-episode randomization of its
//! parameters p, q, c_v, c_θ and of the stability margin. A controller that learns to
//! reach the goal under every draw cannot rely on what the model gets wrong.
//!
//! The draws come from the boat's own ChaCha8 stream, never from the learning stream, so
//! noise that is off changes nothing, bit for bit.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// Noise and randomization settings (`[boat.noise]` of an experiment file). All zero by
/// default: the paper's deterministic boat.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct BoatNoise {
    /// Standard deviation of Gaussian noise added to Δv every step the body moves or
    /// stands (not on a fall), cm. Default 0.
    pub dv_sd_cm: f64,
    /// The same for Δθ, degrees. Default 0.
    pub dtheta_sd_deg: f64,
    /// The same for a sideways displacement the boat otherwise never makes, cm (positive
    /// to the left). Default 0.
    pub lateral_sd_cm: f64,
    /// Per-episode randomization of p: each episode multiplies it by a factor drawn
    /// uniformly from [1 − s, 1 + s]; s in [0, 1). Default 0.
    pub p_spread: f64,
    /// The same for q. Default 0.
    pub q_spread: f64,
    /// The same for c_v. Default 0.
    pub c_v_spread: f64,
    /// The same for c_θ. Default 0.
    pub c_theta_spread: f64,
    /// Per-episode stability margin: each episode draws `min_margin` uniformly from
    /// [lo, hi] metres. Default: none (the boat's `min_margin` holds).
    pub min_margin_range: Option<[f64; 2]>,
    /// Seed of the noise stream. Default: the run's seed (stream 1 of it; learning uses
    /// stream 0).
    pub seed: Option<u64>,
    /// Per-step noise on a move the measured table (`[[boat.table]]`) holds: Gaussian,
    /// with that entry's own measured spread times this (0: none, 1: as measured), on
    /// forward, sideways and rotation. The `*_sd_*` values above then apply only to the
    /// moves the table does not hold: noise only on what the model cannot predict.
    /// Default 0.
    pub table_spread: f64,
}

/// One episode's draw of the randomized parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct EpisodeDraw {
    pub p_factor: f64,
    pub q_factor: f64,
    pub c_v_factor: f64,
    pub c_theta_factor: f64,
    pub min_margin: Option<f64>,
}

/// One step's draw of the motion noise: (Δv cm, lateral cm, Δθ degrees).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub(crate) struct StepNoise {
    pub dv_cm: f64,
    pub lateral_cm: f64,
    pub dtheta_deg: f64,
}

impl BoatNoise {
    /// Nothing is drawn: the boat is the paper's.
    pub fn is_off(&self) -> bool {
        !self.has_step_noise() && !self.has_randomization()
    }

    /// Some per-step noise is on.
    pub(crate) fn has_step_noise(&self) -> bool {
        self.dv_sd_cm != 0.0
            || self.dtheta_sd_deg != 0.0
            || self.lateral_sd_cm != 0.0
            || self.table_spread != 0.0
    }

    /// Some per-episode randomization is on.
    pub(crate) fn has_randomization(&self) -> bool {
        self.p_spread != 0.0
            || self.q_spread != 0.0
            || self.c_v_spread != 0.0
            || self.c_theta_spread != 0.0
            || self.min_margin_range.is_some()
    }

    /// Check ranges; the message names the field.
    pub(crate) fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("dv_sd_cm", self.dv_sd_cm),
            ("dtheta_sd_deg", self.dtheta_sd_deg),
            ("lateral_sd_cm", self.lateral_sd_cm),
            ("table_spread", self.table_spread),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!(
                    "boat.noise.{name} must be a finite number >= 0, got {v}"
                ));
            }
        }
        for (name, v) in [
            ("p_spread", self.p_spread),
            ("q_spread", self.q_spread),
            ("c_v_spread", self.c_v_spread),
            ("c_theta_spread", self.c_theta_spread),
        ] {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                return Err(format!(
                    "boat.noise.{name} must be in [0, 1) (a factor in [1 - s, 1 + s]), got {v}"
                ));
            }
        }
        if let Some([lo, hi]) = self.min_margin_range {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(format!(
                    "boat.noise.min_margin_range must be [lo, hi] with lo <= hi, finite, got [{lo}, {hi}]"
                ));
            }
        }
        Ok(())
    }

    /// Draw one episode's parameters. Draws nothing when randomization is off.
    pub(crate) fn draw_episode(&self, rng: &mut ChaCha8Rng) -> EpisodeDraw {
        let mut factor = |s: f64| {
            if s == 0.0 {
                1.0
            } else {
                rng.random_range(1.0 - s..=1.0 + s)
            }
        };
        let p_factor = factor(self.p_spread);
        let q_factor = factor(self.q_spread);
        let c_v_factor = factor(self.c_v_spread);
        let c_theta_factor = factor(self.c_theta_spread);
        let min_margin = self.min_margin_range.map(|[lo, hi]| {
            if lo == hi {
                lo
            } else {
                rng.random_range(lo..=hi)
            }
        });
        EpisodeDraw {
            p_factor,
            q_factor,
            c_v_factor,
            c_theta_factor,
            min_margin,
        }
    }

    /// Draw one step's motion noise. Draws nothing when per-step noise is off.
    pub(crate) fn draw_step(&self, rng: &mut ChaCha8Rng) -> StepNoise {
        draw(rng, self.dv_sd_cm, self.lateral_sd_cm, self.dtheta_sd_deg)
    }
}

/// Gaussian noise with these standard deviations (cm, cm, degrees; each finite, ≥ 0);
/// a zero draws nothing from the stream.
pub(crate) fn draw(
    rng: &mut ChaCha8Rng,
    dv_sd_cm: f64,
    lateral_sd_cm: f64,
    dtheta_sd_deg: f64,
) -> StepNoise {
    let mut gauss = |sd: f64| {
        if sd == 0.0 {
            0.0
        } else {
            Normal::new(0.0, sd)
                .expect("validated: sd finite and >= 0")
                .sample(rng)
        }
    };
    StepNoise {
        dv_cm: gauss(dv_sd_cm),
        lateral_cm: gauss(lateral_sd_cm),
        dtheta_deg: gauss(dtheta_sd_deg),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn off_by_default_and_draws_nothing() {
        let n = BoatNoise::default();
        assert!(n.is_off());
        let mut a = ChaCha8Rng::seed_from_u64(1);
        let b = a.clone();
        assert_eq!(n.draw_step(&mut a), StepNoise::default());
        assert_eq!(n.draw_episode(&mut a).p_factor, 1.0);
        assert_eq!(a, b, "no draw consumed the stream");
    }

    #[test]
    fn draws_have_the_configured_spread() {
        let n = BoatNoise {
            dv_sd_cm: 0.5,
            dtheta_sd_deg: 2.0,
            p_spread: 0.2,
            min_margin_range: Some([0.0, 0.01]),
            ..BoatNoise::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let steps: Vec<StepNoise> = (0..20_000).map(|_| n.draw_step(&mut rng)).collect();
        let sd = |f: &dyn Fn(&StepNoise) -> f64| {
            (steps.iter().map(|s| f(s).powi(2)).sum::<f64>() / steps.len() as f64).sqrt()
        };
        assert!((sd(&|s| s.dv_cm) - 0.5).abs() < 0.02);
        assert!((sd(&|s| s.dtheta_deg) - 2.0).abs() < 0.06);
        assert_eq!(sd(&|s| s.lateral_cm), 0.0);
        let draws: Vec<EpisodeDraw> = (0..5_000).map(|_| n.draw_episode(&mut rng)).collect();
        let (lo, hi) = draws.iter().fold((f64::MAX, f64::MIN), |(a, b), d| {
            (a.min(d.p_factor), b.max(d.p_factor))
        });
        assert!(
            (0.8..0.81).contains(&lo) && hi <= 1.2 && hi > 1.19,
            "{lo} {hi}"
        );
        assert!(draws.iter().all(|d| d.q_factor == 1.0));
        assert!(draws
            .iter()
            .all(|d| d.min_margin.is_some_and(|m| (0.0..=0.01).contains(&m))));
    }

    #[test]
    fn bad_values_are_named() {
        let bad = [
            BoatNoise {
                dv_sd_cm: -1.0,
                ..BoatNoise::default()
            },
            BoatNoise {
                c_theta_spread: 1.0,
                ..BoatNoise::default()
            },
            BoatNoise {
                min_margin_range: Some([0.02, 0.01]),
                ..BoatNoise::default()
            },
        ];
        for (b, field) in bad
            .iter()
            .zip(["dv_sd_cm", "c_theta_spread", "min_margin_range"])
        {
            let e = b.validate().unwrap_err();
            assert!(e.contains(field), "{e}");
        }
    }
}
