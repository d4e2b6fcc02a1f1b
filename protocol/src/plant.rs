//! The plant link: the simulator standing in for a module's encoders and motor driver.
//!
//! On a real robot these are wires inside the module, so this traffic never counts against the robot
//! bus. It uses CAN FD frames (vcan carries them) with 32-bit fields, finer than the robot bus, so the
//! encoder resolution is the simulator's choice, not the link's. Every frame carries the simulator's
//! step sequence number; the actuator frame echoes it (lockstep, DESIGN section 3).

use crate::DecodeError;
use crate::frame::FdFrame;
use crate::id::{CanId, Function, ModuleId};
use crate::units::{Ampere, Fixed32, NewtonMeter, Rad, RadPerSec};
use crate::wire::{Reader, Writer};

/// One joint's sensor readings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointSensor {
    /// Encoder angle.
    pub angle: Fixed32<Rad>,
    /// Speed from the encoder.
    pub speed: Fixed32<RadPerSec>,
    /// Motor current.
    pub current: Fixed32<Ampere>,
}

/// Sensor frame to a module. Layout (32 bytes): `[seq: u32, valid: u8, 0, 0, 0,
/// yaw angle: i32, yaw speed: i32, yaw current: i32, pitch angle: i32, pitch speed: i32,
/// pitch current: i32]`; `valid` bit 0 is yaw, bit 1 pitch; an invalid joint's fields are zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SensorFrame {
    /// Addressee.
    pub module: ModuleId,
    /// Simulator step number.
    pub seq: u32,
    /// Yaw and pitch readings; `None` where the encoder gave no valid reading.
    pub joints: [Option<JointSensor>; 2],
}

/// Actuator frame from a module. Layout (12 bytes): `[seq: u32, yaw torque: i32, pitch torque: i32]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ActuatorFrame {
    /// Sender.
    pub module: ModuleId,
    /// The sequence number of the sensor frame this answers.
    pub seq: u32,
    /// Yaw and pitch motor torques.
    pub torques: [Fixed32<NewtonMeter>; 2],
}

/// Every message of the plant link.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum PlantMessage {
    Sensor(SensorFrame),
    Actuator(ActuatorFrame),
}

impl PlantMessage {
    /// Decodes a plant-link frame; total, like [`Message::decode`](crate::Message::decode).
    pub fn decode(id: u16, data: &[u8]) -> Result<Self, DecodeError> {
        let id = CanId::from_raw(id)?;
        let module = ModuleId::from_node_field(id.node());
        match Function::from_code(id.function_code())? {
            Function::PlantSensor => {
                let mut r = Reader::new(data, 32, 32)?;
                let seq = r.u32()?;
                let valid = r.u8()?;
                if valid > 0b11 {
                    return Err(DecodeError::BadValue { field: "valid", value: valid.into() });
                }
                (0..3).try_for_each(|_| r.reserved())?;
                let mut joints = [None; 2];
                for (i, j) in joints.iter_mut().enumerate() {
                    let s = JointSensor {
                        angle: Fixed32::from_raw(r.i32()?),
                        speed: Fixed32::from_raw(r.i32()?),
                        current: Fixed32::from_raw(r.i32()?),
                    };
                    if valid & (1 << i) != 0 {
                        *j = Some(s);
                    } else if s != JointSensor::ZERO {
                        return Err(DecodeError::Reserved);
                    }
                }
                Ok(PlantMessage::Sensor(SensorFrame { module: module?, seq, joints }))
            }
            Function::PlantActuator => {
                let mut r = Reader::new(data, 12, 12)?;
                let seq = r.u32()?;
                let torques = [Fixed32::from_raw(r.i32()?), Fixed32::from_raw(r.i32()?)];
                Ok(PlantMessage::Actuator(ActuatorFrame { module: module?, seq, torques }))
            }
            _ => Err(DecodeError::WrongBus),
        }
    }

    /// The frame that carries this message.
    pub fn encode(&self) -> FdFrame {
        let mut w = Writer::<64>::new();
        let (function, module) = match self {
            PlantMessage::Sensor(m) => {
                let valid = m.joints.iter().enumerate().fold(0u8, |v, (i, j)| v | u8::from(j.is_some()) << i);
                w.u32(m.seq).u8(valid).bytes(&[0; 3]);
                for j in m.joints {
                    let j = j.unwrap_or(JointSensor::ZERO);
                    w.i32(j.angle.raw()).i32(j.speed.raw()).i32(j.current.raw());
                }
                (Function::PlantSensor, m.module)
            }
            PlantMessage::Actuator(m) => {
                w.u32(m.seq).i32(m.torques[0].raw()).i32(m.torques[1].raw());
                (Function::PlantActuator, m.module)
            }
        };
        w.into_frame(CanId::masked(function, module.get()))
    }
}

impl JointSensor {
    const ZERO: Self = Self { angle: Fixed32::ZERO, speed: Fixed32::ZERO, current: Fixed32::ZERO };
}
