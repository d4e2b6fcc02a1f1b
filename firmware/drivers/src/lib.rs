//! Drivers of a joint module's hardware, for any board: the motor power stage and the position
//! sensor, written against embedded-hal 1.0 (`pwm::SetDutyCycle`, `digital::OutputPin`), so that
//! their logic is tested on the host against embedded-hal-mock and a port only hands them its
//! peripherals (`firmware/ports/stm32g474`).
//!
//! embedded-hal 1.0 has no ADC or quadrature-counter trait; the two small traits here
//! ([`CurrentSense`], [`QuadratureCounter`]) are what a port implements for its own.
#![no_std]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing))]
#![warn(missing_docs)]

mod hbridge;
mod quadrature;

pub use hbridge::{CurrentSense, HBridge, MotorDriver, MotorModel};
pub use quadrature::{COUNTS_PER_REV, Encoder, Quadrature, QuadratureCounter};
