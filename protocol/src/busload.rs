//! Bus-load arithmetic for classic CAN 2.0A frames.
//!
//! A data frame with an 11-bit id and `n` data bytes has 34 + 8n bits from start-of-frame to the end
//! of the CRC, where the transmitter inserts a stuff bit after five equal bits, then 13 bits that are
//! never stuffed (CRC delimiter, ACK slot and delimiter, 7 bits end-of-frame, 3 bits intermission).
//! The worst case adds `floor((34 + 8n - 1) / 4)` stuff bits (Davis et al., "Controller Area Network
//! (CAN) schedulability analysis: Refuted, revisited and revised", 2007), so an 8-byte frame takes
//! at most 135 bit times.

use crate::enums::{Axis, Mode, NodeState};
use crate::fault::{FaultSet, LimitSet};
use crate::frame::ClassicFrame;
use crate::id::{ModuleId, Source};
use crate::message::{BodyState, GROUP_SIZE, GroupIndex, GroupTorque, Heartbeat, JointState, Message, Sync};
use crate::units::{Fixed16, Roll};

/// Bits from start-of-frame to the end of the CRC without data: the part that is stuffed.
const STUFFED_HEADER_BITS: u32 = 34;
/// CRC delimiter, ACK slot, ACK delimiter, end-of-frame and intermission: never stuffed.
const TRAILER_BITS: u32 = 13;

/// Bit times of a frame with `data_len` bytes under worst-case stuffing.
pub const fn worst_case_bits(data_len: usize) -> u32 {
    let stuffed = STUFFED_HEADER_BITS + 8 * data_len as u32;
    stuffed + (stuffed - 1) / 4 + TRAILER_BITS
}

/// CRC-15/CAN of the first `n` bits of `bits` (most significant first).
pub(crate) fn crc15(bits: u128, n: u32) -> u16 {
    (0..n).rev().fold(0u16, |crc, i| {
        let next = ((bits >> i) as u16 & 1) ^ (crc >> 14 & 1);
        let crc = (crc << 1) & 0x7FFF;
        if next == 1 { crc ^ 0x4599 } else { crc }
    })
}

/// The bits of `frame` from start-of-frame to the end of the CRC, and how many there are.
pub fn unstuffed_bits(frame: &ClassicFrame) -> (u128, u32) {
    let data = frame.data();
    // Start-of-frame (dominant 0), the id, then RTR, IDE and r0 (dominant for a standard data frame).
    let mut bits = u128::from(frame.id().raw()) << 3;
    let mut n = 1 + 11 + 3;
    bits = bits << 4 | data.len() as u128;
    n += 4;
    for &b in data {
        bits = bits << 8 | u128::from(b);
        n += 8;
    }
    let crc = crc15(bits, n);
    (bits << 15 | u128::from(crc), n + 15)
}

/// How many stuff bits a transmitter inserts into the first `n` bits of `bits`.
pub fn stuff_bits(bits: u128, n: u32) -> u32 {
    let mut run_bit = 2u8; // matches no bit, so the first bit starts a run
    let mut run = 0;
    let mut stuffed = 0;
    for i in (0..n).rev() {
        let bit = (bits >> i) as u8 & 1;
        if bit == run_bit {
            run += 1;
        } else {
            run_bit = bit;
            run = 1;
        }
        if run == 5 {
            // The stuff bit is the complement, and it starts the next run.
            stuffed += 1;
            run_bit ^= 1;
            run = 1;
        }
    }
    stuffed
}

/// Bit times `frame` takes on the bus with its actual stuffing.
pub fn frame_bits(frame: &ClassicFrame) -> u32 {
    let (bits, n) = unstuffed_bits(frame);
    n + stuff_bits(bits, n) + TRAILER_BITS
}

/// A periodic robot-bus schedule: what one control period of a running snake needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Schedule {
    /// Modules in the robot; modules 1..N-1 carry the joint pairs.
    pub modules: u8,
    /// Control periods per second.
    pub control_hz: u32,
    /// Heartbeats per second of each node, the brain included.
    pub heartbeat_hz: u32,
    /// Bus bit rate.
    pub bitrate: u32,
}

/// One kind of frame in a [`Schedule`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Line {
    /// What the frames carry.
    pub what: &'static str,
    /// Frames of this kind per second.
    pub frames_per_s: u32,
    /// Worst-case bit times of one frame.
    pub bits_per_frame: u32,
}

impl Line {
    /// Bit times per second.
    pub fn bits_per_s(&self) -> u64 {
        u64::from(self.frames_per_s) * u64::from(self.bits_per_frame)
    }
}

impl Schedule {
    /// The frames of the schedule. Frame lengths come from encoding each message, so they follow
    /// the layouts.
    pub fn lines(&self) -> [Line; 6] {
        let joints = u32::from(self.modules.saturating_sub(1));
        let modules = u32::from(self.modules);
        let hz = self.control_hz;
        let bits = |m: Message| worst_case_bits(m.encode().data().len());
        let state = |axis| JointState {
            source: ModuleId::HEAD,
            axis,
            angle: Fixed16::ZERO,
            speed: Fixed16::ZERO,
            torque: Fixed16::ZERO,
            faults: FaultSet::EMPTY,
            limits: LimitSet::EMPTY,
        };
        [
            Line { what: "sync", frames_per_s: hz, bits_per_frame: bits(Message::Sync(Sync { counter: 0 })) },
            Line {
                what: "group torque commands",
                frames_per_s: hz * joints.div_ceil(GROUP_SIZE as u32),
                bits_per_frame: bits(Message::GroupTorque(GroupTorque {
                    group: GroupIndex::FIRST,
                    torques: [None; GROUP_SIZE],
                })),
            },
            Line {
                what: "yaw joint states",
                frames_per_s: hz * joints,
                bits_per_frame: bits(Message::JointState(state(Axis::Yaw))),
            },
            Line {
                what: "pitch joint states",
                frames_per_s: hz * joints,
                bits_per_frame: bits(Message::JointState(state(Axis::Pitch))),
            },
            Line {
                what: "body states",
                frames_per_s: hz * modules,
                bits_per_frame: bits(Message::BodyState(BodyState {
                    module: ModuleId::HEAD,
                    lateral: Fixed16::ZERO,
                    vx: Fixed16::ZERO,
                    vy: Fixed16::ZERO,
                    contact: false,
                    roll: Roll::ZERO,
                })),
            },
            Line {
                what: "heartbeats",
                frames_per_s: self.heartbeat_hz * (joints + 1),
                bits_per_frame: bits(Message::Heartbeat(Heartbeat {
                    source: Source::Brain,
                    state: NodeState::Operational,
                    modes: [Mode::Off; 2],
                    uptime_s: 0,
                    rejected: 0,
                    bus_errors: 0,
                })),
            },
        ]
    }

    /// Bit times per second of the whole schedule.
    pub fn bits_per_s(&self) -> u64 {
        self.lines().iter().map(Line::bits_per_s).sum()
    }

    /// Fraction of the bus the schedule occupies, 0 to 1 (above 1: it does not fit).
    pub fn load(&self) -> f64 {
        self.bits_per_s() as f64 / f64::from(self.bitrate)
    }
}
