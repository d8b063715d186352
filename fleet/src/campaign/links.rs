//! [`LinkTally`]: one Stinger's link as a campaign sees it, kept from what arrives (pure: the
//! runner feeds it presence changes and events with the campaign clock's time). It is what shows
//! that a Stinger cut off the network and back lost no event and got none twice.

use std::collections::BTreeMap;

use super::report::{Outage, StingerLink};

/// What identifies an event beyond its number: a copy delivered twice is equal in both; the
/// same number from a restarted agent is not (its clock and words differ).
#[derive(Debug, Clone, PartialEq)]
struct Seen {
    time_s: f64,
    text: String,
}

/// One Stinger's outages and events, as received.
#[derive(Debug, Clone, Default)]
pub struct LinkTally {
    link: StingerLink,
    /// The latest run's events, by number.
    run: BTreeMap<u64, Seen>,
}

impl LinkTally {
    /// A tally for `stinger`.
    pub fn new(stinger: &str) -> Self {
        Self {
            link: StingerLink {
                stinger: stinger.to_string(),
                ..StingerLink::default()
            },
            run: BTreeMap::new(),
        }
    }

    /// Its token went at `t_s` (a second absence before it came back is the same outage).
    pub fn gone(&mut self, t_s: f64) {
        if self.link.outages.last().is_none_or(|o| o.back_s.is_some()) {
            self.link.outages.push(Outage {
                gone_s: t_s,
                back_s: None,
            });
        }
    }

    /// Its token came back at `t_s`.
    pub fn back(&mut self, t_s: f64) {
        if let Some(o) = self.link.outages.last_mut() {
            if o.back_s.is_none() {
                o.back_s = Some(t_s);
            }
        }
    }

    /// The campaign stopped waiting for it.
    pub fn lost(&mut self) {
        self.link.lost = true;
    }

    /// Zenoh reported `count` events lost for good.
    pub fn missed(&mut self, count: u64) {
        self.link.missed += count;
    }

    /// An event numbered `seq` arrived.
    pub fn event(&mut self, seq: u64, time_s: f64, text: &str) {
        let seen = Seen {
            time_s,
            text: text.to_string(),
        };
        if self.link.runs == 0 {
            self.link.runs = 1;
        }
        match self.run.get(&seq) {
            Some(earlier) if *earlier == seen => {
                self.link.duplicates += 1;
                return;
            }
            // Number 0 again with other content: only a restarted agent does that.
            Some(_) if seq == 0 => {
                self.run.clear();
                self.link.runs += 1;
            }
            _ => {}
        }
        self.run.insert(seq, seen);
        self.link.events += 1;
    }

    /// The link's report.
    pub fn report(&self) -> StingerLink {
        let mut link = self.link.clone();
        link.last_seq = self.run.keys().next_back().copied();
        link.gaps = match link.last_seq {
            Some(last) => last + 1 - self.run.len() as u64,
            None => 0,
        };
        link
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_in_order_late_or_twice_are_counted_once_and_gaps_show() {
        let mut t = LinkTally::new("s1");
        for seq in [0, 1, 3, 2, 2] {
            t.event(seq, seq as f64, "e");
        }
        let r = t.report();
        assert_eq!(
            (r.events, r.duplicates, r.gaps, r.last_seq),
            (4, 1, 0, Some(3))
        );
        t.event(6, 6.0, "e");
        assert_eq!(t.report().gaps, 2, "4 and 5 never came");
    }

    #[test]
    fn a_restarted_agent_begins_a_new_run_from_zero() {
        let mut t = LinkTally::new("s1");
        for seq in 0..5 {
            t.event(seq, seq as f64, "before");
        }
        t.event(0, 0.001, "started again");
        t.event(1, 0.5, "after");
        let r = t.report();
        assert_eq!(
            (r.runs, r.last_seq, r.gaps, r.duplicates),
            (2, Some(1), 0, 0)
        );
        assert_eq!(r.events, 7);
    }

    #[test]
    fn an_outage_is_gone_then_back_and_a_repeated_going_is_the_same_outage() {
        let mut t = LinkTally::new("s1");
        t.gone(10.0);
        t.gone(11.0);
        t.back(20.0);
        t.gone(30.0);
        let r = t.report();
        assert_eq!(r.outages.len(), 2);
        assert_eq!(r.outages[0].gone_s, 10.0);
        assert_eq!(r.outages[0].back_s, Some(20.0));
        assert_eq!(r.outages[1].back_s, None);
    }
}
