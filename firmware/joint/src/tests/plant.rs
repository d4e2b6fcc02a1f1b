//! A simple joint plant: inertia, viscous damping 1.1 N m s/rad (thesis table 3.2), a motor that
//! applies last period's torque, and faults of the plant.

use crate::Sensor;

/// What is wrong with the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlantFault {
    None,
    /// Locked at its angle.
    Stuck,
    /// No torque, no current.
    Unpowered,
}

/// A rigid joint: `J dω/dt = τ - b ω`, integrated with 20 substeps per control period.
pub struct Plant {
    pub inertia: f32,
    pub damping: f32,
    pub torque_constant: f32,
    pub angle: f32,
    pub speed: f32,
    pub current: f32,
    pub fault: PlantFault,
}

impl Plant {
    pub fn new(inertia: f32) -> Self {
        Self {
            inertia,
            damping: 1.1,
            torque_constant: 0.5,
            angle: 0.0,
            speed: 0.0,
            current: 0.0,
            fault: PlantFault::None,
        }
    }

    pub fn sensor(&self) -> Sensor {
        Sensor { angle: self.angle, speed: self.speed, current: self.current }
    }

    pub fn apply(&mut self, torque: f32, dt: f32) {
        let torque = if self.fault == PlantFault::Unpowered { 0.0 } else { torque };
        self.current = torque / self.torque_constant;
        if self.fault == PlantFault::Stuck {
            self.speed = 0.0;
            return;
        }
        let n = 20;
        let h = dt / n as f32;
        for _ in 0..n {
            self.speed += h * (torque - self.damping * self.speed) / self.inertia;
            self.angle += h * self.speed;
        }
    }
}
