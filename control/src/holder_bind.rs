//! [`HolderBinding`]: a Stinger has one holder. The first holder that reports a grip while none
//! is bound becomes the holder; a report from any other id is refused (naming the holder) until
//! the bound one lets go (reports load 0 outside a hand-over) or leaves the network (its token
//! goes). A bound report older than the stale age counts as no grip until a fresh one comes.
//!
//! Pure: the caller gives the time (`now_s`, any clock that only goes forward; the agent uses
//! wall-clock seconds, since a link's freshness does not scale with the simulator's time scale)
//! and carries the outcome to the controller.

use stinger_proto::HolderReport;

/// The holder bound to the robot and what it last said.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// Its id.
    pub holder_id: String,
    /// Its last report.
    pub report: HolderReport,
    /// When that report came (the caller's clock).
    pub received_s: f64,
    /// True once the report is older than the stale age (until a fresh one comes).
    pub stale: bool,
}

/// A report taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Taken {
    /// The first grip while none was bound: this holder is bound from now on.
    Bound,
    /// The bound holder again; `changed` when its load fraction changed or it was stale.
    Updated {
        /// Worth an event (a new fraction, or a stale holder heard again).
        changed: bool,
    },
    /// Load 0 while nobody is bound: nothing held, nothing to bind.
    NotHolding,
}

/// A report refused: another holder is bound.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refused {
    /// The holder that is bound.
    pub bound_id: String,
}

/// What a moment's check found.
#[derive(Debug, Clone, PartialEq)]
pub enum Lapse {
    /// The bound holder's grip report just went stale (the binding stays: only it may speak).
    Stale {
        /// Who.
        holder_id: String,
        /// How old its last report is.
        age_s: f64,
    },
    /// The bound holder let go (its report is load 0 and no hand-over waits on it): unbound.
    LetGo {
        /// Who.
        holder_id: String,
    },
}

/// The robot's one holder.
#[derive(Debug, Clone, PartialEq)]
pub struct HolderBinding {
    stale_after_s: f64,
    bound: Option<Bound>,
}

impl HolderBinding {
    /// No holder bound; a grip report older than `stale_after_s` will count as no grip.
    pub fn new(stale_after_s: f64) -> Self {
        Self {
            stale_after_s,
            bound: None,
        }
    }

    /// The holder bound, if one is.
    pub fn bound(&self) -> Option<&Bound> {
        self.bound.as_ref()
    }

    /// How old the bound holder's report is at `now_s`.
    pub fn age_s(&self, now_s: f64) -> Option<f64> {
        self.bound.as_ref().map(|b| (now_s - b.received_s).max(0.0))
    }

    /// A report from `holder_id` at `now_s`: taken (binding the holder if none was), or refused
    /// because another is bound. A refusal changes nothing.
    pub fn report(
        &mut self,
        holder_id: &str,
        report: HolderReport,
        now_s: f64,
    ) -> Result<Taken, Refused> {
        match &mut self.bound {
            Some(b) if b.holder_id != holder_id => Err(Refused {
                bound_id: b.holder_id.clone(),
            }),
            Some(b) => {
                let changed = b.stale || b.report.load_fraction != report.load_fraction;
                b.report = report;
                b.received_s = now_s;
                b.stale = false;
                Ok(Taken::Updated { changed })
            }
            None if report.load_fraction <= 0.0 => Ok(Taken::NotHolding),
            None => {
                self.bound = Some(Bound {
                    holder_id: holder_id.to_string(),
                    report,
                    received_s: now_s,
                    stale: false,
                });
                Ok(Taken::Bound)
            }
        }
    }

    /// The check of a moment: a grip report that just went stale, or a holder at load 0 that
    /// no hand-over waits on (`handing_over`: the controller eases it now, and its 0 is the
    /// step the last dwell checks). A report at load 0 never goes stale: it already says "no
    /// grip".
    pub fn tick(&mut self, now_s: f64, handing_over: bool) -> Option<Lapse> {
        let stale_after_s = self.stale_after_s;
        let b = self.bound.as_mut()?;
        if b.report.load_fraction <= 0.0 {
            if handing_over {
                return None;
            }
            let holder_id = b.holder_id.clone();
            self.bound = None;
            return Some(Lapse::LetGo { holder_id });
        }
        let age_s = now_s - b.received_s;
        if !b.stale && age_s > stale_after_s {
            b.stale = true;
            return Some(Lapse::Stale {
                holder_id: b.holder_id.clone(),
                age_s,
            });
        }
        None
    }

    /// Holder `holder_id` left the network: unbound if it was the holder (`true`).
    pub fn gone(&mut self, holder_id: &str) -> bool {
        if self
            .bound
            .as_ref()
            .is_some_and(|b| b.holder_id == holder_id)
        {
            self.bound = None;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STALE_S: f64 = 2.0;

    fn at(load_fraction: f64) -> HolderReport {
        HolderReport {
            load_fraction,
            moved_m: 0.0,
        }
    }

    #[test]
    fn the_first_grip_binds_and_a_second_id_is_refused_naming_the_holder() {
        let mut b = HolderBinding::new(STALE_S);
        assert_eq!(b.report("evil", at(0.0), 0.0), Ok(Taken::NotHolding));
        assert_eq!(b.bound(), None, "load 0 binds nobody");
        assert_eq!(b.report("d1", at(1.0), 0.1), Ok(Taken::Bound));
        let refused = b.report("d2", at(1.0), 0.2).unwrap_err();
        assert_eq!(refused.bound_id, "d1");
        assert_eq!(b.report("d2", at(0.0), 0.2).unwrap_err().bound_id, "d1");
        // The refusal changed nothing: still d1's full grip, received when d1 said it.
        let bound = b.bound().unwrap();
        assert_eq!(
            (bound.holder_id.as_str(), bound.report, bound.received_s),
            ("d1", at(1.0), 0.1)
        );
        assert_eq!(
            b.report("d1", at(0.75), 0.3),
            Ok(Taken::Updated { changed: true })
        );
        assert_eq!(
            b.report("d1", at(0.75), 0.4),
            Ok(Taken::Updated { changed: false })
        );
    }

    #[test]
    fn a_grip_report_goes_stale_once_and_a_fresh_one_revives_it() {
        let mut b = HolderBinding::new(STALE_S);
        b.report("d1", at(1.0), 10.0).unwrap();
        assert_eq!(b.tick(10.0 + STALE_S, false), None, "at the age, not yet");
        match b.tick(10.0 + STALE_S + 0.01, false) {
            Some(Lapse::Stale { holder_id, age_s }) => {
                assert_eq!(holder_id, "d1");
                assert!(age_s > STALE_S);
            }
            other => panic!("expected stale, got {other:?}"),
        }
        assert!(b.bound().unwrap().stale);
        assert_eq!(b.tick(100.0, false), None, "said once");
        // Stale keeps the binding: another id still may not take over.
        assert_eq!(b.report("d2", at(1.0), 100.0).unwrap_err().bound_id, "d1");
        assert_eq!(
            b.report("d1", at(1.0), 100.0),
            Ok(Taken::Updated { changed: true })
        );
        assert!(!b.bound().unwrap().stale);
        assert_eq!(b.age_s(101.5), Some(1.5));
    }

    #[test]
    fn letting_go_unbinds_only_outside_a_hand_over_and_never_goes_stale() {
        let mut b = HolderBinding::new(STALE_S);
        b.report("d1", at(1.0), 0.0).unwrap();
        b.report("d1", at(0.0), 1.0).unwrap();
        // The hand-over's last step is load 0: the dwell still needs this holder bound.
        assert_eq!(b.tick(1.0 + 10.0 * STALE_S, true), None);
        assert_eq!(b.report("d2", at(1.0), 1.0).unwrap_err().bound_id, "d1");
        assert_eq!(
            b.tick(1.0 + 10.0 * STALE_S, false),
            Some(Lapse::LetGo {
                holder_id: "d1".into()
            })
        );
        assert_eq!(b.bound(), None);
        // Free: the next deployment robot may grip it.
        assert_eq!(b.report("d2", at(1.0), 30.0), Ok(Taken::Bound));
    }

    #[test]
    fn the_holder_leaving_the_network_unbinds_it_and_nobody_else() {
        let mut b = HolderBinding::new(STALE_S);
        b.report("d1", at(1.0), 0.0).unwrap();
        assert!(!b.gone("d2"));
        assert_eq!(b.bound().unwrap().holder_id, "d1");
        assert!(b.gone("d1"));
        assert_eq!(b.bound(), None);
        assert!(!b.gone("d1"));
    }
}
