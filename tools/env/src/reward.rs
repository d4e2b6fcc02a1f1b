//! The reward of thesis eq. 4.24 with the weights of table 4.4, term by term, so that each can be
//! logged on its own.
//!
//! Interpretations (DESIGN section 7), where the printed equations leave room:
//! - Z_r counts zero crossings of the lateral positions `p_{i,y}` (crossings of the commanded line):
//!   the printed `p_{i,x}` cannot change sign on a straight run. The count is cumulative from the
//!   episode's start to now, as the sum over `t = T_i+1 .. T_f` reads, truncated at the present.
//! - T_p sums the squares of the N-1 yaw torques applied in the step just taken (N m).
//! - A_p uses the joint acceleration `(v_t - v_{t-1}) / T_s` per yaw joint (rad/s²), with `v_t` the
//!   mean joint speed over the period (what an encoder sampled at `T_s` measures).
//! - C_p: module 0 is the head; a module behind its successor along the commanded direction costs
//!   `w_C` every step.
//! - D_r: `T_s / T_f` with `T_f` the episode's time limit, so a full-length episode earns `w_D`.

use serde::{Deserialize, Serialize};

/// The weights of table 4.4.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// Torque penalty w_T.
    pub torque: f32,
    /// Velocity reward w_V.
    pub velocity: f32,
    /// Inconsecutive order punishment w_C.
    pub order: f32,
    /// Undulation penalty w_U.
    pub undulation: f32,
    /// Lateral deviation punishment w_L.
    pub lateral: f32,
    /// Zero-crossing reward w_Z.
    pub crossings: f32,
    /// Sharp velocity change punishment w_A.
    pub acceleration: f32,
    /// Duration reward w_D.
    pub duration: f32,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            torque: 0.01,
            velocity: 5.0,
            order: 50.0,
            undulation: 1.5,
            lateral: 0.5,
            crossings: 1.0,
            acceleration: 1e-4,
            duration: 5.0,
        }
    }
}

/// The eight terms of one step (or summed over an episode), signed as they enter the reward.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Terms {
    /// T_p, eq. 4.15.
    pub torque: f64,
    /// V_r, eq. 4.16.
    pub velocity: f64,
    /// C_p, eq. 4.17.
    pub order: f64,
    /// U_p, eq. 4.18.
    pub undulation: f64,
    /// L_p, eq. 4.19.
    pub lateral: f64,
    /// Z_r, eq. 4.20.
    pub crossings: f64,
    /// A_p, eq. 4.21.
    pub acceleration: f64,
    /// D_r, eq. 4.22.
    pub duration: f64,
}

impl Terms {
    /// Names in the order of [`Terms::values`], for logs.
    pub const NAMES: [&'static str; 8] =
        ["torque", "velocity", "order", "undulation", "lateral", "crossings", "acceleration", "duration"];

    /// The terms in the order of [`Terms::NAMES`].
    pub fn values(&self) -> [f64; 8] {
        [
            self.torque,
            self.velocity,
            self.order,
            self.undulation,
            self.lateral,
            self.crossings,
            self.acceleration,
            self.duration,
        ]
    }

    /// R, eq. 4.23.
    pub fn total(&self) -> f64 {
        self.values().iter().sum()
    }

    /// Adds `other` term by term.
    pub fn add(&mut self, other: &Terms) {
        self.torque += other.torque;
        self.velocity += other.velocity;
        self.order += other.order;
        self.undulation += other.undulation;
        self.lateral += other.lateral;
        self.crossings += other.crossings;
        self.acceleration += other.acceleration;
        self.duration += other.duration;
    }
}

/// What one step's reward is computed from, in the commanded frame.
#[derive(Clone, Copy, Debug)]
pub struct StepInputs<'a> {
    /// Module positions `(p_x, p_y)`, head first, m.
    pub positions: &'a [(f32, f32)],
    /// Module velocities along the commanded direction, m/s.
    pub vx: &'a [f32],
    /// Yaw torques applied in the step, N m.
    pub torques: &'a [f32],
    /// Yaw joint accelerations over the step, rad/s².
    pub accelerations: &'a [f32],
    /// Zero crossings of the lateral positions since the episode began.
    pub crossings: u32,
    /// Module diameter M_d, m.
    pub diameter: f32,
    /// `T_s / T_f`.
    pub duration_fraction: f32,
}

impl Weights {
    /// The terms of one step.
    pub fn terms(&self, s: &StepInputs<'_>) -> Terms {
        let n = s.positions.len().max(1) as f64;
        let sum = |v: &mut dyn Iterator<Item = f32>| v.map(f64::from).sum::<f64>();
        let sum_vx = sum(&mut s.vx.iter().copied());
        let out_of_order = s.positions.windows(2).filter(|w| w[0].0 < w[1].0).count() as f64;
        let sum_py = sum(&mut s.positions.iter().map(|p| p.1));
        let dead_zone = 2.0 / 9.0 * n * f64::from(s.diameter);
        let lp = if sum_py.abs() <= dead_zone { 0.0 } else { sum_py.abs() };
        Terms {
            torque: -f64::from(self.torque) * sum(&mut s.torques.iter().map(|u| u * u)),
            velocity: f64::from(self.velocity) * sum_vx,
            order: -f64::from(self.order) * out_of_order,
            undulation: -f64::from(self.undulation) * sum(&mut s.positions.iter().map(|p| p.1.abs())),
            lateral: -f64::from(self.lateral) * lp,
            crossings: f64::from(self.crossings) * sum_vx / n * f64::from(s.crossings),
            acceleration: -f64::from(self.acceleration) * sum(&mut s.accelerations.iter().map(|a| a * a)),
            duration: f64::from(self.duration) * f64::from(s.duration_fraction),
        }
    }
}

/// Zero crossings of each module's lateral position: `n_zc(p_t, p_{t-1}) = 1` when `p_t p_{t-1} < 0`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CrossingCounter {
    last: Vec<f32>,
    count: u32,
}

impl CrossingCounter {
    /// Counts the crossings since the previous call and returns the total so far.
    pub fn update(&mut self, lateral: impl Iterator<Item = f32>) -> u32 {
        let now: Vec<f32> = lateral.collect();
        let crossed = self.last.iter().zip(&now).filter(|(a, b)| **a * **b < 0.0).count();
        self.count += crossed as u32;
        self.last = now;
        self.count
    }

    /// The total so far.
    pub fn count(&self) -> u32 {
        self.count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs<'a>(positions: &'a [(f32, f32)], vx: &'a [f32]) -> StepInputs<'a> {
        StepInputs {
            positions,
            vx,
            torques: &[1.0, -2.0],
            accelerations: &[10.0, 0.0],
            crossings: 4,
            diameter: 0.13,
            duration_fraction: 0.001,
        }
    }

    #[test]
    fn each_term_is_the_thesis_equation() {
        let positions = [(0.4, 0.1), (0.2, -0.05), (0.0, 0.02)];
        let vx = [0.2, 0.1, 0.3];
        let t = Weights::default().terms(&inputs(&positions, &vx));
        let close = |a: f64, b: f64| assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        close(t.torque, -0.01 * 5.0);
        close(t.velocity, 5.0 * 0.6);
        close(t.order, 0.0);
        close(t.undulation, -1.5 * 0.17);
        // |Σ p_y| = 0.07 is inside the dead zone 2/9 * 3 * 0.13 = 0.0867.
        close(t.lateral, 0.0);
        close(t.crossings, 0.6 / 3.0 * 4.0);
        close(t.acceleration, -1e-4 * 100.0);
        close(t.duration, 5.0 * 0.001);
        close(t.total(), t.values().iter().sum());
    }

    #[test]
    fn a_module_behind_its_successor_and_a_body_off_the_line_are_punished() {
        let positions = [(0.0, 0.2), (0.2, 0.2), (0.1, 0.2)];
        let t = Weights::default().terms(&inputs(&positions, &[0.0; 3]));
        assert_eq!(t.order, -50.0, "only the head is behind its successor");
        assert!((t.lateral + 0.5 * 0.6).abs() < 1e-6, "{}", t.lateral);
    }

    #[test]
    fn crossings_of_the_line_are_counted_per_module() {
        let mut c = CrossingCounter::default();
        assert_eq!(c.update([0.1, -0.1].into_iter()), 0);
        assert_eq!(c.update([-0.1, -0.2].into_iter()), 1);
        assert_eq!(c.update([0.1, 0.2].into_iter()), 3);
        assert_eq!(c.update([0.0, 0.2].into_iter()), 3, "touching the line is no crossing");
    }
}
