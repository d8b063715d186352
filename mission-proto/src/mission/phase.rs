//! The controller's phases and goal ids.

use serde::{Deserialize, Serialize};

use super::Verb;

/// The controller's phase: where the robot is in its mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Idle, side legs folded, legs retracted: the deployment robot may carry it.
    Stowed,
    /// Started (or restarted) with a leg out or loaded, short of a full hard brace: every motor
    /// stopped, the worm gears hold what the legs have; `brace` finishes bracing, `release`
    /// lets go.
    Held,
    /// Side legs rotating to their target angles under position control.
    Opening,
    /// Side legs open, legs not yet braced: waiting for a brace command.
    Open,
    /// All legs extending until each touches rock (contact threshold).
    InitialBracing,
    /// All legs pushing on slowly until each holds the hard threshold for the sustain time.
    HardBracing,
    /// Braced while the deployment robot holds the body: it eases its grip in steps and every
    /// step is checked (forces, slip, attitude) before the next; refused, it grips again.
    HandingOver,
    /// Firmly braced: ready to drill.
    Braced,
    /// Drill unit rotating to its alignment angle.
    DrillAligning,
    /// Drill extending until the bit touches rock.
    DrillApproaching,
    /// Bit rotating and advancing into the rock.
    Drilling,
    /// Bit stopped, drill retracting to its home.
    DrillRetracting,
    /// Legs retracting and side legs folding so the deployment robot can take the robot away.
    Releasing,
    /// A goal was aborted: everything stops, then the robot settles in a safe phase.
    Aborting,
    /// Emergency stop: every motor stopped until reset.
    EStop,
    /// A fault stopped every motor; `reset` leaves only once the cause is gone.
    Fault,
}

impl Phase {
    /// Every phase, in mission order.
    pub const ALL: [Phase; 16] = [
        Phase::Stowed,
        Phase::Held,
        Phase::Opening,
        Phase::Open,
        Phase::InitialBracing,
        Phase::HardBracing,
        Phase::HandingOver,
        Phase::Braced,
        Phase::DrillAligning,
        Phase::DrillApproaching,
        Phase::Drilling,
        Phase::DrillRetracting,
        Phase::Releasing,
        Phase::Aborting,
        Phase::EStop,
        Phase::Fault,
    ];

    /// The snake_case name used on the wire and in files.
    pub const fn name(self) -> &'static str {
        match self {
            Phase::Stowed => "stowed",
            Phase::Held => "held",
            Phase::Opening => "opening",
            Phase::Open => "open",
            Phase::InitialBracing => "initial_bracing",
            Phase::HardBracing => "hard_bracing",
            Phase::HandingOver => "handing_over",
            Phase::Braced => "braced",
            Phase::DrillAligning => "drill_aligning",
            Phase::DrillApproaching => "drill_approaching",
            Phase::Drilling => "drilling",
            Phase::DrillRetracting => "drill_retracting",
            Phase::Releasing => "releasing",
            Phase::Aborting => "aborting",
            Phase::EStop => "e_stop",
            Phase::Fault => "fault",
        }
    }

    /// True where the robot rests with no motion commanded and a new goal may start.
    pub const fn is_at_rest(self) -> bool {
        matches!(
            self,
            Phase::Stowed | Phase::Held | Phase::Open | Phase::Braced
        )
    }

    /// True where every motor is held stopped until `reset`.
    pub const fn is_stopped_until_reset(self) -> bool {
        matches!(self, Phase::EStop | Phase::Fault)
    }

    /// True where the controller may command motion: neither at rest nor stopped.
    pub const fn is_moving(self) -> bool {
        !self.is_at_rest() && !self.is_stopped_until_reset()
    }

    /// True for the phases where all three legs are braced against rock (drilling allowed).
    pub const fn is_braced_family(self) -> bool {
        matches!(
            self,
            Phase::Braced
                | Phase::DrillAligning
                | Phase::DrillApproaching
                | Phase::Drilling
                | Phase::DrillRetracting
        )
    }

    /// The phases a goal of `verb` passes through while it runs, in order, ending in the phase
    /// it rests in when it succeeds (`brace` from `stowed` opens first); empty for the verbs that
    /// act at once. Progress bars and tests read the controller's mission order here.
    pub const fn path(verb: Verb) -> &'static [Phase] {
        use Phase::*;
        match verb {
            Verb::Open => &[Opening, Open],
            Verb::Brace => &[
                Opening,
                Open,
                InitialBracing,
                HardBracing,
                HandingOver,
                Braced,
            ],
            Verb::Drill => &[
                DrillAligning,
                DrillApproaching,
                Drilling,
                DrillRetracting,
                Braced,
            ],
            Verb::Release => &[Releasing, Stowed],
            Verb::Abort
            | Verb::Estop
            | Verb::Reset
            | Verb::Cancel
            | Verb::Holder
            | Verb::Resupply => &[],
        }
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Identifier of an accepted goal (a command that runs over time), unique per agent run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(transparent)]
pub struct GoalId(pub u64);

impl std::fmt::Display for GoalId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "goal-{}", self.0)
    }
}
