//! [`EventLog`]: the controller's outbox of time-stamped, numbered events.

use stinger_proto::mission::{Event, EventKind};

/// Events produced since the caller last drained them, numbered from 0 for the controller's life.
#[derive(Debug, Clone, Default)]
pub struct EventLog {
    pending: Vec<Event>,
    next_seq: u64,
}

impl EventLog {
    /// Record one event at `time_s`.
    pub fn push(&mut self, time_s: f64, kind: EventKind) {
        self.pending.push(Event {
            time_s,
            seq: self.next_seq,
            kind,
        });
        self.next_seq += 1;
    }

    /// Events not yet drained, oldest first.
    pub fn pending(&self) -> &[Event] {
        &self.pending
    }

    /// Take every pending event, oldest first (the buffer keeps its capacity).
    pub fn drain(&mut self) -> std::vec::Drain<'_, Event> {
        self.pending.drain(..)
    }
}
