//! [`RobotDeadline`]: a goal's time-out judged on the robot's own clock (its status' `time_s`),
//! not on the campaign's wall clock. A loaded machine runs the simulated robots slower than
//! their nominal time scale (a 100 mm hole took ~2,300 s of nominal campaign time under a load
//! of 20, docs/BENCHMARKS.md), so a wall-clock limit failed holes that were progressing. Here a
//! goal may take `limit_s` of the robot's time, however long that is on the wall; the wall
//! clock only judges a robot whose clock stands still (or that stops answering) while it is
//! on the network: a stuck control loop, which no robot time would ever end.
//!
//! Pure: the caller feeds observations with the wall time they were made at, so the rules are
//! tested without sleeping.

use std::fmt;

/// What the campaign saw of the robot at one moment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Seen {
    /// Its status answered with its clock (`time_s`, robot seconds).
    Clock(f64),
    /// It is on the network (its liveliness token is there) but its status did not answer.
    Unheard,
    /// It is off the network (its token is gone): the campaign's `lost_after` judges that,
    /// so the still-clock watch starts afresh when it is back.
    Away,
}

/// Why a goal was given up.
#[derive(Debug, Clone, PartialEq)]
pub enum Overrun {
    /// The goal took more than its limit of the robot's own time.
    RobotTime {
        /// The limit, robot seconds.
        limit_s: f64,
        /// Robot time that passed since the goal started.
        elapsed_s: f64,
        /// The robot's clock now.
        clock_s: f64,
    },
    /// The robot's clock did not move (or its status did not answer) for this long of wall
    /// time while it was on the network.
    Stalled {
        /// Wall seconds without a clock that moved.
        wall_s: f64,
        /// The clock it last showed (`None`: never answered).
        clock_s: Option<f64>,
    },
}

impl fmt::Display for Overrun {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Overrun::RobotTime {
                limit_s,
                elapsed_s,
                clock_s,
            } => write!(
                f,
                "ran past its time-out of {limit_s:.0} s of the robot's own time \
                 ({elapsed_s:.0} s passed on its clock, now at {clock_s:.1} s)"
            ),
            Overrun::Stalled {
                wall_s,
                clock_s: Some(c),
            } => write!(
                f,
                "the robot's clock stood at {c:.1} s for {wall_s:.0} s of wall clock while it \
                 was on the network: its control loop is stuck"
            ),
            Overrun::Stalled {
                wall_s,
                clock_s: None,
            } => write!(
                f,
                "the robot's status did not answer for {wall_s:.0} s of wall clock while it \
                 was on the network"
            ),
        }
    }
}

/// A goal's time-out on the robot's clock, with a wall-clock watch for a clock that stands
/// still.
#[derive(Debug, Clone)]
pub struct RobotDeadline {
    limit_s: f64,
    stall_s: f64,
    /// Robot time passed since the goal started: the sum of the clock's forward steps (a
    /// restarted robot's clock starts from 0 again; its steps back are not time passed).
    elapsed_s: f64,
    /// The clock last seen.
    last_clock_s: Option<f64>,
    /// Wall time the clock last moved (or the watch started afresh).
    moved_at_wall_s: f64,
}

impl RobotDeadline {
    /// A goal that may take `limit_s` of the robot's time, given up when the robot's clock
    /// stands still for `stall_s` of wall time; started at wall time `now_wall_s`.
    pub fn new(limit_s: f64, stall_s: f64, now_wall_s: f64) -> Self {
        Self {
            limit_s,
            stall_s,
            elapsed_s: 0.0,
            last_clock_s: None,
            moved_at_wall_s: now_wall_s,
        }
    }

    /// Robot time passed since the goal started.
    pub fn elapsed_s(&self) -> f64 {
        self.elapsed_s
    }

    /// Takes what was seen at wall time `now_wall_s`: `Err` once the goal is over its time.
    pub fn observe(&mut self, now_wall_s: f64, seen: Seen) -> Result<(), Overrun> {
        match seen {
            Seen::Clock(t) if t.is_finite() => {
                let moved = match self.last_clock_s {
                    // The first clock seen anchors the goal's start.
                    None => true,
                    Some(last) => {
                        if t > last {
                            self.elapsed_s += t - last;
                        }
                        t != last
                    }
                };
                self.last_clock_s = Some(t);
                if moved {
                    self.moved_at_wall_s = now_wall_s;
                }
                if self.elapsed_s > self.limit_s {
                    return Err(Overrun::RobotTime {
                        limit_s: self.limit_s,
                        elapsed_s: self.elapsed_s,
                        clock_s: t,
                    });
                }
            }
            // A clock that is not a number tells nothing: as if unheard.
            Seen::Clock(_) | Seen::Unheard => {}
            Seen::Away => {
                self.moved_at_wall_s = now_wall_s;
                return Ok(());
            }
        }
        let still = now_wall_s - self.moved_at_wall_s;
        if still > self.stall_s {
            return Err(Overrun::Stalled {
                wall_s: still,
                clock_s: self.last_clock_s,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A robot at `rate` robot seconds per wall second, seen every `every` wall seconds, until
    /// the deadline ends it or `wall_end` passes: the wall time it ended at, and why.
    fn run(d: &mut RobotDeadline, rate: f64, every: f64, wall_end: f64) -> Option<(f64, Overrun)> {
        let mut wall = 0.0;
        while wall < wall_end {
            wall += every;
            if let Err(o) = d.observe(wall, Seen::Clock(100.0 + rate * wall)) {
                return Some((wall, o));
            }
        }
        None
    }

    #[test]
    fn a_slow_robot_is_judged_by_its_own_clock_not_the_wall() {
        // 1800 s of robot time; the robot runs at 50x nominally, at 2x on a loaded machine:
        // 900 s of wall clock, where the nominal scale's wall limit was 36 s.
        let mut d = RobotDeadline::new(1800.0, 60.0, 0.0);
        assert!(run(&mut d, 2.0, 0.3, 880.0).is_none(), "still in time");
        assert!((d.elapsed_s() - 1760.0).abs() < 1.0, "{}", d.elapsed_s());
        let mut d = RobotDeadline::new(1800.0, 60.0, 0.0);
        let (wall, why) = run(&mut d, 2.0, 0.3, 2000.0).expect("times out");
        assert!((wall - 900.0).abs() < 1.0, "at {wall} s of wall clock");
        assert!(
            matches!(why, Overrun::RobotTime { limit_s, elapsed_s, .. }
                if limit_s == 1800.0 && elapsed_s > 1800.0 && elapsed_s < 1801.0),
            "{why:?}"
        );
        assert!(
            why.to_string().contains("1800 s of the robot's own time"),
            "{why}"
        );
    }

    #[test]
    fn a_fast_robot_times_out_as_soon_as_its_clock_is_past_the_limit() {
        let mut d = RobotDeadline::new(100.0, 60.0, 0.0);
        // The first sight (0.1 s of wall) anchors the start: 100 s at 50x is 2 s of wall later.
        let (wall, _) = run(&mut d, 50.0, 0.1, 100.0).expect("times out");
        assert!((wall - 2.1).abs() < 0.15, "{wall}");
    }

    #[test]
    fn a_clock_that_stands_still_on_the_network_is_stuck() {
        let mut d = RobotDeadline::new(1.0e6, 30.0, 0.0);
        for k in 1..=10 {
            d.observe(k as f64, Seen::Clock(5.0)).unwrap();
        }
        // Still at 5.0 s (and then unheard) for 30 s of wall clock from the first sight.
        let mut out = Ok(());
        let mut wall = 10.0;
        while out.is_ok() && wall < 100.0 {
            wall += 1.0;
            let seen = if wall < 20.0 {
                Seen::Clock(5.0)
            } else {
                Seen::Unheard
            };
            out = d.observe(wall, seen);
        }
        let why = out.unwrap_err();
        assert_eq!(wall, 32.0);
        assert!(
            matches!(why, Overrun::Stalled { clock_s: Some(c), .. } if c == 5.0),
            "{why:?}"
        );
        assert!(why.to_string().contains("stood at 5.0 s"), "{why}");
        // A robot that never answers at all.
        let mut d = RobotDeadline::new(1.0e6, 30.0, 0.0);
        d.observe(29.0, Seen::Unheard).unwrap();
        let why = d.observe(31.0, Seen::Unheard).unwrap_err();
        assert!(why.to_string().contains("did not answer for 31 s"), "{why}");
    }

    #[test]
    fn a_robot_off_the_network_is_not_stalled_and_its_clock_counts_when_back() {
        let mut d = RobotDeadline::new(100.0, 30.0, 0.0);
        d.observe(1.0, Seen::Clock(10.0)).unwrap();
        // Away for a long while: the campaign's lost_after judges that, not this watch.
        for k in 2..200 {
            d.observe(k as f64, Seen::Away).unwrap();
        }
        // Back: its clock went on meanwhile (it is autonomous): that time counts.
        d.observe(200.0, Seen::Clock(60.0)).unwrap();
        assert_eq!(d.elapsed_s(), 50.0);
        // Standing still again from here, it is stuck 30 s of wall later, not before.
        d.observe(229.0, Seen::Clock(60.0)).unwrap();
        assert!(d.observe(231.0, Seen::Clock(60.0)).is_err());
    }

    #[test]
    fn a_restarted_robots_clock_from_zero_is_not_time_going_back() {
        let mut d = RobotDeadline::new(100.0, 30.0, 0.0);
        d.observe(1.0, Seen::Clock(500.0)).unwrap();
        d.observe(2.0, Seen::Clock(540.0)).unwrap();
        // Restarted: its clock starts again near 0; the steps after count.
        d.observe(3.0, Seen::Clock(0.5)).unwrap();
        d.observe(4.0, Seen::Clock(40.5)).unwrap();
        assert_eq!(d.elapsed_s(), 80.0);
        let why = d.observe(5.0, Seen::Clock(61.0)).unwrap_err();
        assert!(matches!(why, Overrun::RobotTime { .. }), "{why:?}");
        // A clock that is not a number is as if unheard (no time passes, none is lost).
        let mut d = RobotDeadline::new(100.0, 30.0, 0.0);
        d.observe(1.0, Seen::Clock(10.0)).unwrap();
        d.observe(2.0, Seen::Clock(f64::NAN)).unwrap();
        d.observe(3.0, Seen::Clock(20.0)).unwrap();
        assert_eq!(d.elapsed_s(), 10.0);
    }
}
