//! [`Lanes`]: the lane zones a mobile robot holds to drive (`docs/fleet.md`, "Zone leases").
//! Before it moves it holds, in one claim, every zone from where it stands to where it goes;
//! as it leaves a zone behind it lets it go; standing in a lane it keeps that zone, in a refuge
//! none. The shell holds them on the network ([`LeaseRequest`]); this is the rule alone.

use std::collections::BTreeSet;

use stinger_proto::zone::lease::{LeaseAnswer, LeaseRequest};

use super::zones::Drift;

/// A claim asked and not yet answered.
#[derive(Debug, Clone, PartialEq)]
struct Asked {
    token: u64,
    zones: Vec<usize>,
    target_m: f64,
}

/// The zones a robot holds and the claims it asks, by its mine's drift.
#[derive(Debug, Clone, PartialEq)]
pub struct Lanes {
    drift: Drift,
    wait_s: f64,
    held: BTreeSet<usize>,
    asked: Option<Asked>,
    next_token: u64,
    requests: Vec<LeaseRequest>,
    /// Claims given up before their answer (token, zones): a grant that comes late is let go.
    given_up: Vec<(u64, Vec<usize>)>,
}

/// What an answer to a claim means for the drive.
#[derive(Debug, Clone, PartialEq)]
pub enum Granted {
    /// The way is held: drive to this station.
    Drive(f64),
    /// The way is not: the drive ends here, for this reason.
    Refused(String),
}

impl Lanes {
    /// Lanes of `drift`, a claim waiting up to `wait_s` of model time.
    pub fn new(drift: Drift, wait_s: f64) -> Self {
        Self {
            drift,
            wait_s,
            held: BTreeSet::new(),
            asked: None,
            next_token: 0,
            requests: Vec::new(),
            given_up: Vec::new(),
        }
    }

    /// A drive from `from_m` to `to_m`: true when it may start now (every zone of its way is
    /// held); false when a claim for the rest has been asked (answered by [`Lanes::answer`]).
    pub fn want(&mut self, from_m: f64, to_m: f64) -> bool {
        let missing: Vec<usize> = self
            .drift
            .zones_between(from_m, to_m)
            .into_iter()
            .filter(|z| !self.held.contains(z))
            .collect();
        // A claim still asked is given up for this one (its grant, should one come, let go).
        if let Some(a) = self.asked.take() {
            self.given_up.push((a.token, a.zones));
        }
        if missing.is_empty() {
            return true;
        }
        self.next_token += 1;
        let token = self.next_token;
        self.requests.push(LeaseRequest::Claim {
            token,
            zones: self.names(&missing),
            wait_s: self.wait_s,
        });
        self.asked = Some(Asked {
            token,
            zones: missing,
            target_m: to_m,
        });
        false
    }

    /// True while a claim is asked and not answered.
    pub fn waiting(&self) -> bool {
        self.asked.is_some()
    }

    /// The shell's answer to a claim: what the drive does now (`None`: not the claim asked,
    /// an answer to one given up).
    pub fn answer(&mut self, answer: &LeaseAnswer) -> Option<Granted> {
        if self.asked.as_ref().map(|a| a.token) != Some(answer.token) {
            // A late grant for a claim given up is let go at once.
            let zones = self.given_up_zones(answer.token);
            if let (Ok(()), Some(zones)) = (&answer.result, zones) {
                if !zones.is_empty() {
                    self.requests.push(LeaseRequest::Release { zones });
                }
            }
            return None;
        }
        let asked = self.asked.take()?;
        match &answer.result {
            Ok(()) => {
                self.held.extend(asked.zones);
                Some(Granted::Drive(asked.target_m))
            }
            Err(why) => Some(Granted::Refused(why.clone())),
        }
    }

    /// The robot is at `station_m`, driving to `target_m` (`None`: standing): the zones
    /// neither on its way nor where it stands are let go.
    pub fn at(&mut self, station_m: f64, target_m: Option<f64>) {
        let keep: BTreeSet<usize> = self
            .drift
            .zones_between(station_m, target_m.unwrap_or(station_m))
            .into_iter()
            .collect();
        let gone: Vec<usize> = self.held.difference(&keep).copied().collect();
        if gone.is_empty() {
            return;
        }
        for z in &gone {
            self.held.remove(z);
        }
        self.requests.push(LeaseRequest::Release {
            zones: self.names(&gone),
        });
    }

    /// The drive is given up (a halt, a stop) at `station_m`: the claim asked, if any, is
    /// forgotten (its grant, should one come, let go) and the zones behind let go.
    pub fn give_up(&mut self, station_m: f64) {
        if let Some(a) = self.asked.take() {
            self.given_up.push((a.token, a.zones));
        }
        self.at(station_m, None);
    }

    /// The zones held now, by name.
    pub fn held(&self) -> Vec<String> {
        let held: Vec<usize> = self.held.iter().copied().collect();
        self.names(&held)
    }

    /// The requests for the shell (taken).
    pub fn take_requests(&mut self) -> Vec<LeaseRequest> {
        std::mem::take(&mut self.requests)
    }

    fn names(&self, zones: &[usize]) -> Vec<String> {
        zones
            .iter()
            .filter_map(|z| self.drift.zones.get(*z).map(|z| z.name.clone()))
            .collect()
    }

    fn given_up_zones(&mut self, token: u64) -> Option<Vec<String>> {
        let i = self.given_up.iter().position(|(t, _)| *t == token)?;
        let (_, zones) = self.given_up.remove(i);
        // Held since, or asked by the claim now pending: not let go (the keeper answers in
        // order, so the pending claim may count on a zone this grant declared).
        let asked: &[usize] = self.asked.as_ref().map_or(&[], |a| &a.zones);
        let zones: Vec<usize> = zones
            .into_iter()
            .filter(|z| !self.held.contains(z) && !asked.contains(z))
            .collect();
        Some(self.names(&zones))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::Bay;
    use crate::traffic::zones::Zone;

    /// Depot 0-5 m, zone-0 5-20 m, a bay 20-26 m, zone-1 26-40 m.
    fn drift() -> Drift {
        let bay = |name: &str, from_m: f64, to_m: f64, capacity| Bay {
            name: name.into(),
            station_m: (from_m + to_m) / 2.0,
            from_m,
            to_m,
            capacity,
        };
        let zone = |name: &str, from_m: f64, to_m: f64| Zone {
            name: name.into(),
            from_m,
            to_m,
        };
        Drift {
            length_m: 40.0,
            depot_m: 2.5,
            refuges: vec![
                bay("depot", 0.0, 5.0, None),
                bay("bay-23", 20.0, 26.0, Some(1)),
            ],
            zones: vec![zone("zone-0", 5.0, 20.0), zone("zone-1", 26.0, 40.0)],
            depot: 0,
        }
    }

    fn claim(r: &LeaseRequest) -> (u64, Vec<String>) {
        match r {
            LeaseRequest::Claim { token, zones, .. } => (*token, zones.clone()),
            other => panic!("{other:?} is no claim"),
        }
    }

    fn ok(token: u64) -> LeaseAnswer {
        LeaseAnswer {
            token,
            result: Ok(()),
        }
    }

    #[test]
    fn a_drive_claims_its_whole_way_and_lets_go_what_it_leaves_behind() {
        let mut l = Lanes::new(drift(), 60.0);
        // From the depot to 30 m: both zones, in one claim, before it moves.
        assert!(!l.want(2.5, 30.0));
        let reqs = l.take_requests();
        assert_eq!(reqs.len(), 1);
        let (token, zones) = claim(&reqs[0]);
        assert_eq!(zones, ["zone-0", "zone-1"]);
        assert!(l.waiting());
        assert_eq!(l.answer(&ok(token)), Some(Granted::Drive(30.0)));
        assert_eq!(l.held(), ["zone-0", "zone-1"]);
        // In zone-0 nothing is let go yet; in the bay beyond it, zone-0 is.
        l.at(10.0, Some(30.0));
        assert!(l.take_requests().is_empty());
        l.at(23.0, Some(30.0));
        assert_eq!(
            l.take_requests(),
            [LeaseRequest::Release {
                zones: vec!["zone-0".into()]
            }]
        );
        // Standing at 30 m it keeps zone-1; a move within it needs no claim.
        l.at(30.0, None);
        assert!(l.take_requests().is_empty());
        assert!(l.want(30.0, 35.0));
        assert!(l.take_requests().is_empty());
        // Back to the bay: zone-1 held, nothing to claim; in the bay it lets zone-1 go.
        assert!(l.want(35.0, 23.0));
        l.at(23.0, None);
        assert_eq!(
            l.take_requests(),
            [LeaseRequest::Release {
                zones: vec!["zone-1".into()]
            }]
        );
        assert!(l.held().is_empty());
    }

    #[test]
    fn a_refused_claim_ends_the_drive_and_a_late_grant_of_one_given_up_is_let_go() {
        let mut l = Lanes::new(drift(), 60.0);
        assert!(!l.want(2.5, 10.0));
        let (t1, _) = claim(&l.take_requests()[0]);
        let refused = LeaseAnswer {
            token: t1,
            result: Err("zone-0 held by support/u1 for 60 s".into()),
        };
        assert_eq!(
            l.answer(&refused),
            Some(Granted::Refused(
                "zone-0 held by support/u1 for 60 s".into()
            ))
        );
        assert!(l.held().is_empty() && !l.waiting());

        // Given up (an estop) while asked: the grant that comes later is let go, not held.
        assert!(!l.want(2.5, 10.0));
        let (t2, _) = claim(&l.take_requests()[0]);
        l.give_up(2.5);
        assert!(!l.waiting());
        assert_eq!(l.answer(&ok(t2)), None);
        assert_eq!(
            l.take_requests(),
            [LeaseRequest::Release {
                zones: vec!["zone-0".into()]
            }]
        );
        assert!(l.held().is_empty());
        // An answer to nothing asked changes nothing.
        assert_eq!(l.answer(&ok(99)), None);
        assert!(l.take_requests().is_empty());
    }

    #[test]
    fn a_robot_halted_in_a_lane_keeps_the_zone_it_stands_in() {
        let mut l = Lanes::new(drift(), 60.0);
        assert!(!l.want(2.5, 35.0));
        let (t, _) = claim(&l.take_requests()[0]);
        l.answer(&ok(t));
        l.give_up(12.0);
        assert_eq!(l.held(), ["zone-0"]);
        assert_eq!(
            l.take_requests(),
            [LeaseRequest::Release {
                zones: vec!["zone-1".into()]
            }]
        );
    }

    #[test]
    fn a_new_drive_while_a_claim_is_asked_gives_that_claim_up() {
        let mut l = Lanes::new(drift(), 60.0);
        assert!(!l.want(2.5, 30.0));
        let (first, _) = claim(&l.take_requests()[0]);
        // Sent elsewhere before the answer: a new claim, and the first one's grant let go but
        // for the zone the new claim counts on.
        assert!(!l.want(2.5, 10.0));
        let (second, zones) = claim(&l.take_requests()[0]);
        assert_eq!(zones, ["zone-0"]);
        assert_eq!(l.answer(&ok(first)), None);
        assert_eq!(
            l.take_requests(),
            [LeaseRequest::Release {
                zones: vec!["zone-1".into()]
            }]
        );
        assert_eq!(l.answer(&ok(second)), Some(Granted::Drive(10.0)));
        assert_eq!(l.held(), ["zone-0"]);
    }
}
