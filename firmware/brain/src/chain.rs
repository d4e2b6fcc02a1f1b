//! The chain the brain drives, as it finds it on the bus.
//!
//! With [`BrainConfig::discover`](crate::BrainConfig::discover), the brain does not take the number
//! of modules on trust: it listens for [`DISCOVERY_S`] at boot, sending only its Sync and heartbeat,
//! and forms the chain from the joint modules it heard (heartbeats and joint states), the tail being
//! the highest module number. A module that speaks later from beyond the tail re-forms the chain: the
//! brain grows it to that module and carries on. Without it, the chain is the configured one.
//!
//! Either way, a joint module whose node has been silent for `lost_after` periods (or never spoke)
//! is a **passive link**: still bolted in the chain, its joints unpowered. The brain stops
//! commanding it, and a policy runs on the others with that joint's angle, speed and torque at 0,
//! the values of an unpowered joint at rest, instead of falling back to the serpenoid. A passive
//! node that speaks again rejoins: it takes commands from the next period.
//!
//! Heartbeats are not authenticated (docs/security.md covers configuration, not presence): a forged
//! one from beyond the tail grows the chain. Its phantom joints stay passive links, never commanded,
//! but the chain no longer fits a dense policy (nor a shared one past 16 modules), and the serpenoid
//! runs, counted as `Fallback::WrongModules`.

/// How long the brain listens at boot before it forms the chain, s: two of the joint nodes'
/// heartbeat periods (0.1 s), so that a node whose first heartbeat was lost is still heard.
pub const DISCOVERY_S: f32 = 0.25;

/// What the brain found on the bus and did about it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChainReport {
    /// Modules in the chain the brain drives, the head's included; 0 while it listens at boot.
    pub modules: u8,
    /// Modules it found when it formed the chain at boot (0 without discovery).
    pub found_at_boot: u8,
    /// Times the chain grew after boot: a module beyond its tail spoke.
    pub reforms: u32,
    /// Times a passive link's node spoke again and rejoined.
    pub rejoins: u32,
    /// The joint modules that are passive links now: bit `j - 1` for module `j`.
    pub passive: u64,
}

impl ChainReport {
    /// The passive links' module numbers, lowest first.
    pub fn passive_modules(&self) -> impl Iterator<Item = u8> + use<> {
        let passive = self.passive;
        (1..=64u8).filter(move |m| passive >> (m - 1) & 1 == 1)
    }
}

/// One line: the modules, how they were found, the passive links, re-formings and rejoins.
impl core::fmt::Display for ChainReport {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} modules (", self.modules)?;
        match self.found_at_boot {
            0 => write!(f, "as configured")?,
            n => write!(f, "found {n} at boot from the nodes' heartbeats")?,
        }
        let mut passive = self.passive_modules().peekable();
        match (passive.next(), passive.peek()) {
            (None, _) => write!(f, "), no passive link")?,
            (Some(m), None) => write!(f, "), module {m} a passive link (node lost, joints unpowered)")?,
            (Some(m), Some(_)) => {
                write!(f, "), modules {m}")?;
                for m in passive {
                    write!(f, ", {m}")?;
                }
                write!(f, " passive links (nodes lost, joints unpowered)")?;
            }
        }
        let times = if self.reforms == 1 { "time" } else { "times" };
        let nodes = if self.rejoins == 1 { "node" } else { "nodes" };
        write!(f, ", re-formed {} {times}, {} {nodes} rejoined", self.reforms, self.rejoins)
    }
}

/// Where the brain is in forming its chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Forming {
    /// Listening since this time, s (`None` before the first period).
    Listening(Option<f32>),
    /// Formed: the chain is driven, and grows if a module beyond it speaks (when discovering).
    Formed,
}

impl Forming {
    /// Whether the listening window is still open at `t` (and notes its start).
    pub(crate) fn listening(&mut self, t: f32) -> bool {
        match self {
            Forming::Listening(since) => t - *since.get_or_insert(t) < DISCOVERY_S,
            Forming::Formed => false,
        }
    }
}
