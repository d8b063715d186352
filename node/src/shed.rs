//! [`Shedder`]: how a robot's queryables shed load. Each key (`status`, `config`, `workspace`,
//! `events`) answers at most [`QUERIES_PER_S`] queries a second (a token bucket holding a
//! second's worth, so a burst is answered); the rest get the error reply `busy` at once, and
//! every one shed is counted (status `link.queries_shed`). A flood of queries then costs the
//! robot a short refusal each instead of its answer, and the control loop and its telemetry
//! keep their rate. Commands are never shed: an `estop` must always land.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use stinger_proto::wire::{RejectCode, Rejected};

/// Queries a second each queryable answers before it sheds (docs/zenoh-interface.md,
/// "Shedding"): a fleet asks a robot's status a few times a second, a bench in a tight loop a
/// few thousand.
pub const QUERIES_PER_S: f64 = 1000.0;

/// A token bucket per key, counting what it sheds into a counter shared by the robot's keys.
#[derive(Debug)]
pub struct Shedder {
    rate_per_s: f64,
    burst: f64,
    /// Tokens left and when they were counted.
    bucket: Mutex<(f64, Option<Instant>)>,
    shed: Arc<AtomicU64>,
}

impl Shedder {
    /// A shedder answering `rate_per_s` queries a second (a second's worth in a burst), its
    /// refusals counted in `shed`.
    pub fn new(rate_per_s: f64, shed: Arc<AtomicU64>) -> Self {
        let rate_per_s = rate_per_s.max(1.0);
        Self {
            rate_per_s,
            burst: rate_per_s,
            bucket: Mutex::new((rate_per_s, None)),
            shed,
        }
    }

    /// The default rate ([`QUERIES_PER_S`]).
    pub fn standard(shed: Arc<AtomicU64>) -> Self {
        Self::new(QUERIES_PER_S, shed)
    }

    /// True when a query arriving now is answered; false (and counted) when it is shed.
    pub fn admit(&self) -> bool {
        self.admit_at(Instant::now())
    }

    /// [`Shedder::admit`] at `now` (the rule without the clock, for tests).
    pub fn admit_at(&self, now: Instant) -> bool {
        let Ok(mut bucket) = self.bucket.lock() else {
            return true;
        };
        let (tokens, since) = &mut *bucket;
        if let Some(since) = *since {
            let refill = now.saturating_duration_since(since).as_secs_f64() * self.rate_per_s;
            *tokens = (*tokens + refill).min(self.burst);
        }
        *since = Some(now);
        if *tokens >= 1.0 {
            *tokens -= 1.0;
            true
        } else {
            self.shed.fetch_add(1, Ordering::Relaxed);
            false
        }
    }

    /// Queries shed so far, over every key sharing the counter.
    pub fn shed(&self) -> u64 {
        self.shed.load(Ordering::Relaxed)
    }

    /// The refusal a shed query gets.
    pub fn busy(&self, key: &str) -> Rejected {
        Rejected {
            code: RejectCode::Busy,
            reason: format!(
                "{key}: more than {:.0} queries a second, this one shed; ask again later",
                self.rate_per_s
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_flood_is_answered_at_the_rate_and_the_rest_counted() {
        let shed = Arc::new(AtomicU64::new(0));
        let s = Shedder::new(1000.0, shed.clone());
        let t0 = Instant::now();
        // 3000 queries a second for two seconds (one every 1/3 ms).
        let mut answered = 0u64;
        for i in 0..6000u64 {
            if s.admit_at(t0 + Duration::from_micros(i * 1000 / 3)) {
                answered += 1;
            }
        }
        // A second's burst, then the rate: about 1000 + 2000.
        assert!((2990..=3010).contains(&answered), "{answered} answered");
        assert_eq!(shed.load(Ordering::Relaxed), 6000 - answered);
        assert_eq!(s.shed(), 6000 - answered);
        assert_eq!(s.busy("fleet/stinger/s1/status").code, RejectCode::Busy);
    }

    #[test]
    fn queries_below_the_rate_are_never_shed() {
        let shed = Arc::new(AtomicU64::new(0));
        let s = Shedder::new(1000.0, shed.clone());
        let t0 = Instant::now();
        // 900 a second for ten seconds.
        for i in 0..9000u64 {
            assert!(s.admit_at(t0 + Duration::from_micros(i * 10_000 / 9)));
        }
        assert_eq!(shed.load(Ordering::Relaxed), 0);
    }
}
