//! The learning task (paper §3, §5; docs/decisions.md §5): walk toward a light source on flat
//! ground. The robot senses only whether the light got brighter (local reward), dimmer
//! (local punishment) or stayed the same; entering the goal disc around the light is the
//! global reward and ends the episode, as does the command cap.

use serde::{Deserialize, Serialize};

use crate::action::Command;
use crate::body::{Observation, Pose};

/// The arena and episode rules. Lengths in metres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskParams {
    /// Start position x, y (m) and heading (rad) of every episode. Default origin, +x.
    pub start_x: f64,
    pub start_y: f64,
    pub start_theta: f64,
    /// Configuration at the start of every episode. Default `11111111` (standing).
    pub start_command: Command,
    /// Light source position (m). Default (1.0, 0.0).
    pub light_x: f64,
    pub light_y: f64,
    /// Radius of the goal disc around the light (m). Default 0.3.
    pub goal_radius: f64,
    /// N_max: commands per episode before it is cut off (§3). Default 500.
    pub max_steps: usize,
    /// The light sensor's resolution: the smallest relative change of intensity it
    /// senses, |ΔI| / I. A command that changes the intensity by less earns neither the
    /// local reward nor the local punishment, on every body. Default 0.001: a 10-bit
    /// reading near full scale, and 1 mm of distance 1 m from the light (1.8 mm at the
    /// goal's edge), well above the 10⁻⁹–10⁻⁷ m a move that does nothing makes on the
    /// physics model and below the boat's smallest stroke (docs/decisions.md §15). 0 is
    /// the strict comparison the paper prints.
    pub light_resolution: f64,
}

impl Default for TaskParams {
    fn default() -> Self {
        TaskParams {
            start_x: 0.0,
            start_y: 0.0,
            start_theta: 0.0,
            start_command: Command::STANDING,
            light_x: 1.0,
            light_y: 0.0,
            goal_radius: 0.3,
            max_steps: 500,
            light_resolution: 0.001,
        }
    }
}

/// What the task makes of one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Event {
    /// Entered the goal area: global reward, evaporation, end of episode.
    Goal,
    /// Light intensity rose: local reward.
    Forward,
    /// Light intensity fell (stepping back): local punishment.
    Backward,
    /// The command led to an unstable configuration (falling down): local punishment.
    Fall,
    /// Nothing changed that the robot can sense.
    Neutral,
}

impl TaskParams {
    pub fn start_pose(&self) -> Pose {
        Pose {
            x: self.start_x,
            y: self.start_y,
            theta: self.start_theta,
        }
    }

    /// Distance from a pose to the light (m).
    pub fn distance_to_light(&self, pose: &Pose) -> f64 {
        (pose.x - self.light_x).hypot(pose.y - self.light_y)
    }

    /// Light intensity at a pose: inverse-square with a 1 m reference, so it is finite at
    /// the source. Only the sign of its change is used, so the law does not matter as
    /// long as it falls with distance; heading does not enter it (§5).
    pub(crate) fn intensity(&self, pose: &Pose) -> f64 {
        let d = self.distance_to_light(pose);
        1.0 / (1.0 + d * d)
    }

    /// Whether the pose lies in the goal disc (boundary included).
    pub fn in_goal(&self, pose: &Pose) -> bool {
        self.distance_to_light(pose) <= self.goal_radius
    }

    /// Classify a step from the pose before it and the observation after it. A fall takes
    /// precedence, then the goal, then the change of intensity. A body that knows no pose
    /// gives no reward at all.
    pub fn judge(&self, before: Option<Pose>, after: &Observation) -> Event {
        if !after.stable {
            return Event::Fall;
        }
        let (Some(b), Some(a)) = (before, after.pose) else {
            return Event::Neutral;
        };
        if self.in_goal(&a) {
            return Event::Goal;
        }
        let (ib, ia) = (self.intensity(&b), self.intensity(&a));
        // Relative to the reading before, as a sensor with a resolution sees it; with a
        // resolution of 0 this is the strict comparison ia > ib, ia < ib.
        let change = (ia - ib) / ib;
        if change > self.light_resolution {
            Event::Forward
        } else if change < -self.light_resolution {
            Event::Backward
        } else {
            Event::Neutral
        }
    }

    /// Check ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("start_x", self.start_x),
            ("start_y", self.start_y),
            ("start_theta", self.start_theta),
            ("light_x", self.light_x),
            ("light_y", self.light_y),
        ] {
            if !v.is_finite() {
                return Err(format!("task.{name} must be finite, got {v}"));
            }
        }
        if !(self.goal_radius.is_finite() && self.goal_radius > 0.0) {
            return Err(format!(
                "task.goal_radius must be a finite number > 0, got {}",
                self.goal_radius
            ));
        }
        crate::limits::check_count("task.max_steps", self.max_steps, crate::limits::MAX_STEPS)?;
        if !(self.light_resolution.is_finite() && (0.0..1.0).contains(&self.light_resolution)) {
            return Err(format!(
                "task.light_resolution must be a relative change in [0, 1), got {}",
                self.light_resolution
            ));
        }
        if self.in_goal(&self.start_pose()) {
            return Err("task: the start lies inside the goal area".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(x: f64, y: f64, stable: bool) -> Observation {
        Observation {
            joints_deg: [0.0; 16],
            pose: Some(Pose { x, y, theta: 0.0 }),
            contacts: [true; 8],
            stable,
            margin: None,
        }
    }

    #[test]
    fn events_follow_intensity_and_priority() {
        let t = TaskParams::default();
        let start = Some(Pose::default());
        assert_eq!(t.judge(start, &obs(0.05, 0.0, true)), Event::Forward);
        assert_eq!(t.judge(start, &obs(-0.05, 0.0, true)), Event::Backward);
        assert_eq!(t.judge(start, &obs(0.0, 0.0, true)), Event::Neutral);
        assert_eq!(t.judge(start, &obs(0.75, 0.0, true)), Event::Goal);
        assert_eq!(t.judge(start, &obs(0.75, 0.0, false)), Event::Fall);
        // Moving sideways around the light at constant distance is neutral.
        let on_circle = Some(Pose {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        });
        assert_eq!(t.judge(on_circle, &obs(2.0, 0.0, true)), Event::Neutral);
        assert_eq!(t.judge(None, &obs(0.5, 0.0, true)), Event::Neutral);
    }

    #[test]
    fn changes_below_the_sensors_resolution_earn_nothing() {
        let t = TaskParams::default();
        assert_eq!(t.light_resolution, 0.001);
        let start = Some(Pose::default());
        // 1 m from the light, |ΔI|/I = 2 d δ / (1 + d²) = δ per metre: 1 mm is the edge.
        for (dx, event) in [
            (1e-7, Event::Neutral),
            (-1e-7, Event::Neutral),
            (0.0009, Event::Neutral),
            (-0.0009, Event::Neutral),
            (0.0011, Event::Forward),
            (-0.0011, Event::Backward),
        ] {
            assert_eq!(t.judge(start, &obs(dx, 0.0, true)), event, "dx {dx}");
        }
        // Resolution 0 is the strict comparison: any change counts.
        let strict = TaskParams {
            light_resolution: 0.0,
            ..TaskParams::default()
        };
        assert_eq!(strict.judge(start, &obs(1e-9, 0.0, true)), Event::Forward);
        assert_eq!(strict.judge(start, &obs(-1e-9, 0.0, true)), Event::Backward);
        assert_eq!(strict.judge(start, &obs(0.0, 0.0, true)), Event::Neutral);
        // A fall is punished however small the move.
        assert_eq!(t.judge(start, &obs(0.0, 0.0, false)), Event::Fall);
    }

    #[test]
    fn goal_is_the_disc_around_the_light() {
        let t = TaskParams::default();
        assert!(t.in_goal(&Pose {
            x: 0.71,
            y: 0.0,
            theta: 0.0
        }));
        assert!(t.in_goal(&Pose {
            x: 1.0,
            y: 0.29,
            theta: 0.0
        }));
        assert!(!t.in_goal(&Pose {
            x: 1.0,
            y: 0.31,
            theta: 0.0
        }));
        assert!(!t.in_goal(&Pose {
            x: 0.69,
            y: 0.0,
            theta: 0.0
        }));
    }

    #[test]
    fn validation_names_the_field() {
        let t = TaskParams {
            goal_radius: -1.0,
            ..TaskParams::default()
        };
        assert!(t.validate().unwrap_err().contains("goal_radius"));
        let t = TaskParams {
            light_x: 0.1,
            ..TaskParams::default()
        };
        assert!(t.validate().unwrap_err().contains("start"));
        for bad in [-0.001, 1.0, f64::NAN, f64::INFINITY] {
            let t = TaskParams {
                light_resolution: bad,
                ..TaskParams::default()
            };
            assert!(
                t.validate().unwrap_err().contains("task.light_resolution"),
                "{bad}"
            );
        }
        assert!(TaskParams::default().validate().is_ok());
    }
}
