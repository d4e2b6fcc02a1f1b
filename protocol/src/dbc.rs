//! The robot bus as a DBC database, written from the [`layout`](crate::layout) table, for cantools,
//! python-can, SavvyCAN, Wireshark and the vendors' CAN tools.
//!
//! One DBC message per identifier: every node's frames of a function are a message of their own
//! (`JointStateYaw_M3`), because a DBC has no notion of a node field. Messages whose layout depends
//! on a field are multiplexed on it. Frames shorter than their message (a parameter read, a
//! transfer's end or abort, a short segment) hold the signals that fit; a DBC tool has to be told to
//! accept them (cantools: `allow_truncated`), and the message attribute `MinLength` says how short
//! a frame may be.

use std::fmt::{self, Display, Formatter, Write as _};
use std::string::String;

use crate::id::{CanId, Function};
use crate::layout::{Kind, LAYOUTS, Layout, Mux, NodeField, PARAM, Sender, Signal};

/// A DBC database of the robot bus of a robot of `modules` modules.
#[derive(Clone, Copy, Debug)]
pub struct Dbc<'a> {
    /// Modules in the robot, 1..=63.
    pub modules: u8,
    /// Names of the parameter ids (the firmware's register table), for the `param` signals.
    pub params: &'a [(i32, &'a str)],
}

/// The DBC's name for `node` as a sender or receiver.
fn node_name(node: u8) -> String {
    if node == 0 { "Brain".into() } else { std::format!("M{node}") }
}

impl Dbc<'_> {
    fn sender(&self, layout: &Layout, node: u8) -> String {
        match layout.sender {
            Sender::Node => node_name(node),
            Sender::Brain => "Brain".into(),
            Sender::Estimator => "Estimator".into(),
            Sender::Tool => "Tool".into(),
            Sender::BrainOrNode => "Brain".into(),
        }
    }

    fn receivers(&self, layout: &Layout, node: u8) -> String {
        let modules = |range: core::ops::RangeInclusive<u8>| {
            range.map(node_name).collect::<std::vec::Vec<_>>().join(",")
        };
        let all = 1..=self.modules;
        match (layout.node, node) {
            // Everyone stops on anyone's emergency stop.
            (NodeField::Source, n) if layout.function == Function::EStop => {
                (0..=self.modules).filter(|&m| m != n).map(node_name).collect::<std::vec::Vec<_>>().join(",")
            }
            (NodeField::Module, n) if layout.sender == Sender::BrainOrNode => {
                std::format!("Brain,{}", node_name(n))
            }
            // A module's reports, and the estimator's, are for the brain; the brain's for everyone.
            (NodeField::Source | NodeField::Module, n) if n != 0 => "Brain".into(),
            (NodeField::Destination, n) if n != 0 => node_name(n),
            (NodeField::Group, g) => {
                let first = g * crate::GROUP_SIZE as u8 + 1;
                modules(first..=(first + crate::GROUP_SIZE as u8 - 1).min(self.modules))
            }
            // Node field 0 of a transfer is the brain and every module.
            (NodeField::Destination, _) if layout.sender == Sender::Tool => {
                std::format!("Brain,{}", modules(all))
            }
            _ => modules(all),
        }
    }

    fn values<'s>(&'s self, s: &'s Signal) -> &'s [(i32, &'s str)] {
        if s.values.is_empty() && s.name == PARAM { self.params } else { s.values }
    }
}

fn mux(s: &Signal) -> String {
    match s.mux {
        Mux::Always => String::new(),
        Mux::Selector => " M".into(),
        Mux::When(v) => std::format!(" m{v}"),
    }
}

/// DBC strings are double-quoted; the comments hold none, and a stray one would end the string.
fn quoted(text: &str) -> String {
    std::format!("\"{}\"", text.replace('"', "'"))
}

impl Display for Dbc<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        let frames = || {
            LAYOUTS.iter().flat_map(|l| {
                l.nodes(self.modules).filter_map(move |n| Some((l, n, CanId::new(l.function, n)?.raw())))
            })
        };
        writeln!(f, "VERSION \"snake-protocol {}\"\n", env!("CARGO_PKG_VERSION"))?;
        writeln!(f, "NS_ :\n\tCM_\n\tBA_DEF_\n\tBA_\n\tBA_DEF_DEF_\n\tVAL_\n\tSIG_VALTYPE_\n\tBO_TX_BU_\n")?;
        writeln!(f, "BS_:\n")?;
        let nodes: std::vec::Vec<_> = (0..=self.modules).map(node_name).collect();
        writeln!(f, "BU_: {} Estimator Tool\n", nodes.join(" "))?;

        for (l, n, id) in frames() {
            writeln!(f, "BO_ {id} {}: {} {}", l.frame_name(n), l.len, self.sender(l, n))?;
            let receivers = self.receivers(l, n);
            for s in l.signals {
                let sign = if s.kind == Kind::Unsigned { '+' } else { '-' };
                let (lo, hi) = s.range();
                writeln!(
                    f,
                    " SG_ {}{} : {}|{}@1{sign} ({},0) [{lo}|{hi}] {} {receivers}",
                    s.name,
                    mux(s),
                    s.start,
                    s.bits,
                    s.scale,
                    quoted(s.unit)
                )?;
            }
            writeln!(f)?;
        }

        writeln!(
            f,
            "CM_ \"The robot bus of the modular snake robot, {} modules: classic CAN 2.0A at 1 Mbit/s, \
             id = function << 6 | node, little-endian fields. Generated by snake dbc from \
             snake-protocol's layout table; the plant link (CAN FD, functions 30 and 31) is the \
             simulator's and not described here.\";",
            self.modules
        )?;
        writeln!(f, "CM_ BU_ Brain \"The brain: the gait, the policy, the planner; node 0.\";")?;
        writeln!(f, "CM_ BU_ Estimator \"The body-state estimator: motion capture, or host-sim.\";")?;
        writeln!(f, "CM_ BU_ Tool \"A tool on the bus: the laptop that uploads a policy or parameters.\";")?;
        for (l, _, id) in frames() {
            writeln!(f, "CM_ BO_ {id} {};", quoted(l.comment))?;
            for s in l.signals {
                writeln!(f, "CM_ SG_ {id} {} {};", s.name, quoted(s.comment))?;
            }
        }
        writeln!(f, "BA_DEF_ BO_ \"MinLength\" INT 0 8;")?;
        writeln!(f, "BA_DEF_DEF_ \"MinLength\" 0;")?;
        for (l, _, id) in frames().filter(|(l, ..)| l.min_len < l.len) {
            writeln!(f, "BA_ \"MinLength\" BO_ {id} {};", l.min_len)?;
        }
        for (l, _, id) in frames() {
            for s in l.signals {
                let values = self.values(s);
                if !values.is_empty() {
                    let mut line = std::format!("VAL_ {id} {}", s.name);
                    for (code, name) in values {
                        write!(line, " {code} {}", quoted(name))?;
                    }
                    writeln!(f, "{line} ;")?;
                }
            }
        }
        for (_, n, id) in frames().filter(|(l, ..)| l.sender == Sender::BrainOrNode) {
            writeln!(f, "BO_TX_BU_ {id} : Brain,{};", node_name(n))?;
        }
        for (l, _, id) in frames() {
            for s in l.signals.iter().filter(|s| s.kind == Kind::Float) {
                writeln!(f, "SIG_VALTYPE_ {id} {} : 1;", s.name)?;
            }
        }
        Ok(())
    }
}
