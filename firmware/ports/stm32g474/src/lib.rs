//! Glue between the STM32G474's peripherals and the project's sans-IO firmware: clocks, the robot
//! bus on FDCAN1, the joint's encoder and motor driver, the module id. Nothing here decides what a
//! joint or the brain does: `snake_joint::Node`, `snake_brain::Brain` and `snake_policy::Policy`,
//! the code the SIL and QEMU runs test, do (docs/mcu.md).
#![no_std]

pub mod board;
pub mod bus;
pub mod encoder;
pub mod motor;
pub mod node_id;
