//! The transmit queue both node kinds keep: bounded, and counting every message it had no room
//! for, so that nothing is lost without a count (the count goes out in the heartbeat's
//! `bus_errors`).

use heapless::Deque;

use crate::{ClassicFrame, Message};

/// A bounded queue of frames to send, with the count of messages dropped because it was full.
#[derive(Debug)]
pub struct TxQueue<const N: usize> {
    frames: Deque<ClassicFrame, N>,
    dropped: u32,
}

impl<const N: usize> Default for TxQueue<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> TxQueue<N> {
    /// An empty queue.
    pub const fn new() -> Self {
        Self { frames: Deque::new(), dropped: 0 }
    }

    /// Queues `msg`, or counts it as dropped when the queue is full.
    pub fn push(&mut self, msg: &Message) {
        if self.frames.push_back(msg.encode()).is_err() {
            self.dropped = self.dropped.saturating_add(1);
        }
    }

    /// The oldest frame, to send next.
    pub fn pop(&mut self) -> Option<ClassicFrame> {
        self.frames.pop_front()
    }

    /// Messages dropped so far because the queue was full.
    pub fn dropped(&self) -> u32 {
        self.dropped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EStop, Source, StopCause};

    #[test]
    fn a_full_queue_counts_what_it_drops_and_keeps_the_order() {
        let mut q = TxQueue::<2>::new();
        let cause = [StopCause::Commanded, StopCause::Fault, StopCause::Commanded];
        let msgs = cause.map(|cause| Message::EStop(EStop { source: Source::Brain, cause }));
        for m in &msgs {
            q.push(m);
        }
        assert_eq!(q.dropped(), 1);
        assert_eq!(q.pop(), Some(msgs[0].encode()));
        assert_eq!(q.pop(), Some(msgs[1].encode()));
        assert_eq!(q.pop(), None);
    }
}
