//! The serpenoid gait as the brain computes it (micromath, so host and MCU agree).

use micromath::F32Ext;

/// Serpenoid gait parameters, in SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Serpenoid {
    /// Amplitude, rad.
    pub amplitude: f32,
    /// Angular frequency, rad/s.
    pub omega: f32,
    /// Phase lag between consecutive joints, rad.
    pub phase_lag: f32,
    /// Offset, rad.
    pub offset: f32,
}

impl Serpenoid {
    /// Joint `j`'s angle at `t` seconds.
    pub fn angle(&self, j: usize, t: f32) -> f32 {
        // Wrap the phase so f32 keeps its precision over long runs.
        let period = core::f32::consts::TAU;
        let mut phase = self.omega * t - j as f32 * self.phase_lag;
        phase -= period * F32Ext::floor(phase / period);
        self.amplitude * F32Ext::sin(phase) + self.offset
    }

    /// Peak joint speed, rad/s.
    pub fn peak_speed(&self) -> f32 {
        F32Ext::abs(self.amplitude * self.omega)
    }
}
