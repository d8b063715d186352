//! [`TickClock`]: when the control loop wakes. At full rate it wakes for every tick; an agent at
//! rest wakes once per rest period and runs the ticks that fell due since in one go, so an idle
//! robot's thread sleeps instead of waking 250 times a second. The steps themselves are never
//! skipped: each tick that falls due still runs its `steps_per_tick` control steps, in order and
//! with the same setpoints, so the simulated world and the controller go through exactly the
//! states they would have at full rate (only when the results are published is coarser).
//!
//! A wake that comes late (the thread scheduled late on a busy machine) runs the ticks owed, up
//! to a bound: the simulator's world then keeps the wall clock's time and every tick publishes
//! its sample, as a late wake at rest already does ([`SIM_CATCH_UP`]). Beyond the bound the
//! loop has fallen behind for real (a time scale the machine cannot run): the owed ticks are
//! dropped and the clock starts afresh, so it never spirals. Hardware catches up one period
//! only: its frames bring their own time, and a burst of setpoints would queue on the link.
//! Pure (the caller reads the clock), so the rule is tested without waiting.

use std::time::{Duration, Instant};

/// How late a simulator's wake may be and still run every tick owed: the worst scheduling
/// delays seen on a loaded 2-core machine (docs/BENCHMARKS.md, the tick period's max) are
/// 13-42 ms; a loop later than this has fallen behind and drops what it owes.
pub const SIM_CATCH_UP: Duration = Duration::from_millis(50);

/// The ticks a wake found due.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Due {
    /// Ticks to run now (0 when the wake came before the next tick, e.g. for a request).
    pub ticks: u64,
    /// The wake came later than the clock catches up: the ticks owed are dropped (one runs)
    /// and the clock starts afresh, as a loop that has fallen behind never bursts without end.
    pub overrun: bool,
}

/// The loop's tick deadlines, at full rate or coarsened at rest.
#[derive(Debug, Clone)]
pub struct TickClock {
    period: Duration,
    /// Ticks per wake at rest (1: never coarsened).
    rest_ticks: u32,
    /// How late a wake at full rate may be and still run every tick owed.
    catch_up: Duration,
    /// The deadline of the next tick not yet run.
    next: Instant,
    /// Wakes taken at rest, for the idle cost.
    rest_wakes: u64,
}

impl TickClock {
    /// A clock whose first tick falls due at `start`, one tick every `period`, `rest_ticks`
    /// ticks per wake at rest (at least 1), catching up one period.
    pub fn new(start: Instant, period: Duration, rest_ticks: u32) -> Self {
        Self {
            period,
            rest_ticks: rest_ticks.max(1),
            catch_up: period,
            next: start,
            rest_wakes: 0,
        }
    }

    /// The same clock, running every tick owed by a wake up to `catch_up` late (at least one
    /// period).
    pub fn catching_up(mut self, catch_up: Duration) -> Self {
        self.catch_up = catch_up.max(self.period);
        self
    }

    /// The rest period for a loop ticking at `tick_hz` that wakes at `rest_hz` at rest: whole
    /// ticks, at least one.
    pub fn rest_ticks_for(tick_hz: f64, rest_hz: Option<f64>) -> u32 {
        match rest_hz {
            Some(hz) if hz > 0.0 && hz < tick_hz => (tick_hz / hz).floor().max(1.0) as u32,
            _ => 1,
        }
    }

    /// When the loop must wake next: the next tick at full rate; at rest, the last tick of the
    /// rest period that begins with it.
    pub fn wake_at(&self, resting: bool) -> Instant {
        if resting {
            self.next + self.period * (self.rest_ticks - 1)
        } else {
            self.next
        }
    }

    /// Takes the ticks due by `now` (every deadline up to `now`), moving past them. Later than
    /// what `resting` allows (the rest period at rest, the catch-up at full rate, whichever is
    /// longer): one tick runs and the clock restarts from `now`.
    pub fn take_due(&mut self, now: Instant, resting: bool) -> Due {
        if now < self.next {
            return Due {
                ticks: 0,
                overrun: false,
            };
        }
        if resting {
            self.rest_wakes += 1;
        }
        let window = self.period * if resting { self.rest_ticks } else { 1 };
        let allowed = window.max(self.catch_up);
        let late = now - self.next;
        if late > allowed {
            self.next = now + self.period;
            return Due {
                ticks: 1,
                overrun: true,
            };
        }
        let ticks = (late.as_nanos() / self.period.as_nanos().max(1)) as u64 + 1;
        self.next += self.period * ticks as u32;
        Due {
            ticks,
            overrun: false,
        }
    }

    /// Wakes that found ticks due while at rest.
    pub fn rest_wakes(&self) -> u64 {
        self.rest_wakes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TICK: Duration = Duration::from_millis(4);

    /// Drives a clock over `wall` of simulated wall time as the loop does (wake at
    /// `wake_at`, take what is due), returning (wakes, ticks run).
    fn drive(clock: &mut TickClock, start: Instant, wall: Duration, resting: bool) -> (u64, u64) {
        let (mut wakes, mut ticks) = (0, 0);
        let mut now = start;
        while now < start + wall {
            let due = clock.take_due(now, resting);
            assert!(!due.overrun, "an on-time wake is no overrun");
            wakes += 1;
            ticks += due.ticks;
            now = clock.wake_at(resting);
        }
        // The ticks due at the window's end (a request then, say) run before anything else.
        ticks += clock.take_due(start + wall, resting).ticks;
        (wakes, ticks)
    }

    #[test]
    fn at_rest_the_loop_wakes_at_the_rest_rate_and_runs_every_tick() {
        let start = Instant::now();
        let rest_ticks = TickClock::rest_ticks_for(250.0, Some(10.0));
        assert_eq!(rest_ticks, 25);
        let mut full = TickClock::new(start, TICK, 1);
        let mut rest = TickClock::new(start, TICK, rest_ticks);
        let ten_s = Duration::from_secs(10);
        let (full_wakes, full_ticks) = drive(&mut full, start, ten_s, false);
        let (rest_wakes, rest_ticks_run) = drive(&mut rest, start, ten_s, true);
        // The same ticks (so the same control steps), a 25th of the wakes: 10 s at 10 Hz.
        assert_eq!(full_ticks, 2501);
        assert_eq!(rest_ticks_run, full_ticks);
        assert_eq!(full_wakes, 2500);
        assert!(
            rest_wakes <= 10 * 10 + 1,
            "{rest_wakes} wakes in 10 s at rest"
        );
        assert_eq!(rest.rest_wakes(), rest_wakes + 1);
    }

    #[test]
    fn a_request_at_rest_first_runs_the_ticks_already_due_and_no_more() {
        let start = Instant::now();
        let mut clock = TickClock::new(start, TICK, 25);
        assert_eq!(clock.take_due(start, true).ticks, 1);
        // A command 10.5 ticks later: the ticks at 4, 8, ... 40 ms have fallen due.
        let at = start + TICK * 10 + TICK / 2;
        assert_eq!(clock.take_due(at, true).ticks, 10);
        // Nothing more is due until the next tick's deadline; at full rate it wakes there.
        assert_eq!(clock.take_due(at, false).ticks, 0);
        assert_eq!(clock.wake_at(false), start + TICK * 11);
        assert_eq!(clock.wake_at(true), start + TICK * 35);
    }

    #[test]
    fn a_wake_later_than_its_period_drops_the_owed_ticks() {
        let start = Instant::now();
        let mut full = TickClock::new(start, TICK, 25);
        full.take_due(start, false);
        // Two periods late at full rate: an overrun, one tick, the clock from now.
        let late = start + TICK * 3;
        assert_eq!(
            full.take_due(late, false),
            Due {
                ticks: 1,
                overrun: true
            }
        );
        assert_eq!(full.wake_at(false), late + TICK);
        // At rest the same lateness is on time: the rest period allows it.
        let mut rest = TickClock::new(start, TICK, 25);
        rest.take_due(start, true);
        assert_eq!(rest.take_due(late, true).ticks, 3);
        assert!(rest.take_due(late + TICK * 30, true).overrun);
    }

    #[test]
    fn a_simulator_late_within_its_catch_up_runs_every_tick_owed() {
        let start = Instant::now();
        let mut sim = TickClock::new(start, TICK, 25).catching_up(SIM_CATCH_UP);
        let mut ticks = sim.take_due(start, false).ticks;
        // Scheduled 30 ms late: the 7 ticks owed and the one due now run, none dropped.
        let late = start + TICK + Duration::from_millis(30);
        let due = sim.take_due(late, false);
        assert!(!due.overrun);
        assert_eq!(due.ticks, 8);
        ticks += due.ticks;
        // Back on the grid: the next deadline is the one after the last tick run.
        assert_eq!(sim.wake_at(false), start + TICK * 9);
        ticks += sim.take_due(start + TICK * 9, false).ticks;
        assert_eq!(ticks, 10, "one tick per period since the start");
        // Later than the catch-up: fallen behind, the owed ticks dropped.
        let behind = start + TICK * 9 + SIM_CATCH_UP + TICK * 2;
        assert_eq!(
            sim.take_due(behind, false),
            Due {
                ticks: 1,
                overrun: true
            }
        );
        assert_eq!(sim.wake_at(false), behind + TICK);
        // A catch-up below one period is one period.
        let hw = TickClock::new(start, TICK, 1).catching_up(Duration::ZERO);
        assert_eq!(hw.catch_up, TICK);
    }

    #[test]
    fn a_rest_rate_at_or_above_the_tick_rate_never_coarsens() {
        assert_eq!(TickClock::rest_ticks_for(250.0, None), 1);
        assert_eq!(TickClock::rest_ticks_for(250.0, Some(250.0)), 1);
        assert_eq!(TickClock::rest_ticks_for(250.0, Some(400.0)), 1);
        assert_eq!(TickClock::rest_ticks_for(100.0, Some(30.0)), 3);
    }
}
