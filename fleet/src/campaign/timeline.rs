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
}

impl ActivityKind {
    /// Every kind, in legend order.
    pub const ALL: [ActivityKind; 9] = [
        ActivityKind::Travel,
        ActivityKind::Grip,
        ActivityKind::Place,
        ActivityKind::Brace,
        ActivityKind::Drill,
        ActivityKind::Release,
        ActivityKind::Resupply,
        ActivityKind::Recover,
        ActivityKind::ZoneStop,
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

/// Collects activities; the robots' rows in the order they first appear.
#[derive(Debug, Clone, Default)]
pub struct Timeline {
    activities: Vec<Activity>,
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

    /// Every activity, sorted by start.
    pub fn into_activities(mut self) -> Vec<Activity> {
        self.activities
            .sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
        self.activities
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
}
