//! The campaign's timeline: what each robot did and when, as bars (robots against campaign
//! time), for the report and the SVG (`stingerctl campaign --svg`).

use serde::{Deserialize, Serialize};

/// What a robot was doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ActivityKind {
    /// Travelling (a deployer to a Stinger, a support robot to a need).
    Travel,
    /// Gripping a Stinger (deployer) or being gripped and retracting (Stinger).
    Grip,
    /// Lifting and placing a Stinger at a site, planning included.
    Place,
    /// Bracing, through the hand-over.
    Brace,
    /// Drilling.
    Drill,
    /// Retracting the legs while held.
    Release,
    /// Bringing or receiving supplies.
    Resupply,
    /// Recovering a faulted Stinger.
    Recover,
    /// Stopped by a zone stop until it was cleared and the robot reset.
    ZoneStop,
    /// Waiting for the way (a braced Stinger in it) or for a deployment robot
    /// ([`Wait`] says why).
    Wait,
}

impl ActivityKind {
    /// Every kind, in legend order.
    pub const ALL: [ActivityKind; 10] = [
        ActivityKind::Travel,
        ActivityKind::Grip,
        ActivityKind::Place,
        ActivityKind::Brace,
        ActivityKind::Drill,
        ActivityKind::Release,
        ActivityKind::Resupply,
        ActivityKind::Recover,
        ActivityKind::ZoneStop,
        ActivityKind::Wait,
    ];

    /// The wire and legend name.
    pub const fn name(self) -> &'static str {
        match self {
            ActivityKind::Travel => "travel",
            ActivityKind::Grip => "grip",
            ActivityKind::Place => "place",
            ActivityKind::Brace => "brace",
            ActivityKind::Drill => "drill",
            ActivityKind::Release => "release",
            ActivityKind::Resupply => "resupply",
            ActivityKind::Recover => "recover",
            ActivityKind::ZoneStop => "zone_stop",
            ActivityKind::Wait => "wait",
        }
    }
}

/// One bar: a robot doing something from `start_s` to `end_s` (campaign seconds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Activity {
    /// The robot's id.
    pub robot: String,
    /// What it did.
    pub kind: ActivityKind,
    /// The site concerned, if any.
    pub site: Option<String>,
    /// Start, campaign seconds.
    pub start_s: f64,
    /// End, campaign seconds (at least the start).
    pub end_s: f64,
    /// False when the activity did not end well (refused, faulted).
    pub ok: bool,
}

/// A span a robot waited, and why (the campaign's own words: a braced Stinger in the way, no
/// deployment robot free).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Wait {
    /// The robot that waited.
    pub robot: String,
    /// Start, campaign seconds.
    pub start_s: f64,
    /// End, campaign seconds.
    pub end_s: f64,
    /// Why it waited.
    pub why: String,
}

/// Collects activities; the robots' rows in the order they first appear.
#[derive(Debug, Clone, Default)]
pub struct Timeline {
    activities: Vec<Activity>,
    waits: Vec<Wait>,
}

impl Timeline {
    /// An empty timeline.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records a finished activity (an end before the start is taken as the start).
    pub fn record(
        &mut self,
        robot: &str,
        kind: ActivityKind,
        site: Option<&str>,
        start_s: f64,
        end_s: f64,
        ok: bool,
    ) {
        self.activities.push(Activity {
            robot: robot.into(),
            kind,
            site: site.map(str::to_string),
            start_s,
            end_s: end_s.max(start_s),
            ok,
        });
    }

    /// Records a wait, as a [`ActivityKind::Wait`] bar and with its reason (a wait that took
    /// no time is no wait).
    pub fn wait(&mut self, robot: &str, start_s: f64, end_s: f64, why: &str) {
        if end_s <= start_s {
            return;
        }
        self.record(robot, ActivityKind::Wait, None, start_s, end_s, true);
        self.waits.push(Wait {
            robot: robot.into(),
            start_s,
            end_s,
            why: why.into(),
        });
    }

    /// Every activity and every wait, each sorted by start.
    pub fn finish(mut self) -> (Vec<Activity>, Vec<Wait>) {
        self.activities
            .sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
        self.waits.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
        (self.activities, self.waits)
    }

    /// Every activity, sorted by start.
    pub fn into_activities(self) -> Vec<Activity> {
        self.finish().0
    }
}

/// The robots of a list of activities, in the order they first appear (rows of the chart).
pub fn robots(activities: &[Activity]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for a in activities {
        if !out.contains(&a.robot) {
            out.push(a.robot.clone());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn activities_sort_by_start_and_rows_keep_first_appearance() {
        let mut t = Timeline::new();
        t.record("d1", ActivityKind::Place, Some("A"), 5.0, 9.0, true);
        t.record("s1", ActivityKind::Brace, Some("A"), 9.0, 3.0, true);
        t.record("d1", ActivityKind::Travel, None, 0.0, 5.0, true);
        let a = t.into_activities();
        assert_eq!(a[0].kind, ActivityKind::Travel);
        assert_eq!(a[2].end_s, 9.0, "an end before the start is the start");
        assert_eq!(robots(&a), ["d1", "s1"]);
    }

    #[test]
    fn a_wait_is_a_bar_and_a_reason_and_one_of_no_time_is_none() {
        let mut t = Timeline::new();
        t.wait("s2", 40.0, 95.5, "behind s1, braced at 30.0 m");
        t.wait("s1", 10.0, 10.0, "nothing");
        t.wait("s1", 5.0, 8.0, "no deployment robot free");
        let (bars, waits) = t.finish();
        assert_eq!(bars.len(), 2);
        assert!(bars.iter().all(|b| b.kind == ActivityKind::Wait));
        assert_eq!(waits.len(), 2);
        assert_eq!(waits[0].robot, "s1", "sorted by start");
        assert_eq!(
            (waits[1].start_s, waits[1].end_s, waits[1].why.as_str()),
            (40.0, 95.5, "behind s1, braced at 30.0 m")
        );
    }
}
