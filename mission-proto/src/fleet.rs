//! The fleet's shared language beyond one Stinger (issue 11, `docs/fleet.md`): the keys of the
//! deployment and support robots, the simulation-only keys of the simulated world, and the
//! messages the robots exchange about holding and resupplying a Stinger.
//!
//! Two kinds of keys are kept apart on purpose:
//! - a robot's **interface** (`{ns}/{role}/{id}/...`), what a real robot also has: the Stinger's
//!   `cmd/holder` (its holder says how much of its weight it carries) and `cmd/resupply`;
//! - the **simulated world** (`{ns}/sim/stinger/{id}/...`): placing the body in a section,
//!   gripping and easing it, refilling its consumables. A real robot has none of these: in a mine
//!   the deployment robot's arm and the support robot's hands do it.

use serde::{Deserialize, Serialize};

mod check;

use crate::keys::{validate_id, validate_namespace, KeyError};
use crate::kinematics::BodyPose;
use crate::mission::GoalId;
use crate::reject::RejectCode;
use crate::Consumables;

/// The kinds of robot in the fleet, as their keys name them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The drilling robot (`stinger-agent`).
    Stinger,
    /// The robot that carries, places and holds a Stinger (`deployment-robot`).
    Deployer,
    /// The robot that brings batteries, bits and drilling fluid (`support-robot`).
    Support,
}

impl Role {
    /// The key chunk of the role.
    pub const fn name(self) -> &'static str {
        match self {
            Role::Stinger => "stinger",
            Role::Deployer => "deployer",
            Role::Support => "support",
        }
    }
}

/// The keys of one fleet robot of any role: `{ns}/{role}/{id}/...`, the same layout as a
/// Stinger's ([`crate::keys::RobotKeys`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RoleKeys {
    ns: String,
    role: Role,
    id: String,
}

impl RoleKeys {
    /// Keys of robot `id` of `role` in namespace `ns`; both names are validated.
    pub fn new(ns: &str, role: Role, id: &str) -> Result<Self, KeyError> {
        validate_namespace(ns)?;
        validate_id(id)?;
        Ok(Self {
            ns: ns.to_string(),
            role,
            id: id.to_string(),
        })
    }

    /// The robot's id.
    pub fn id(&self) -> &str {
        &self.id
    }

    /// The robot's role.
    pub fn role(&self) -> Role {
        self.role
    }

    /// The namespace.
    pub fn namespace(&self) -> &str {
        &self.ns
    }

    /// The liveliness token: `{ns}/{role}/{id}`.
    pub fn liveliness(&self) -> String {
        format!("{}/{}/{}", self.ns, self.role.name(), self.id)
    }

    fn key(&self, leaf: &str) -> String {
        format!("{}/{leaf}", self.liveliness())
    }

    /// Status publication and queryable.
    pub fn status(&self) -> String {
        self.key("status")
    }

    /// Events publication (advanced publisher, as a Stinger's) and queryable.
    pub fn events(&self) -> String {
        self.key("events")
    }

    /// The command queryable of one verb (by its wire name).
    pub fn cmd(&self, verb: &str) -> String {
        self.key(&format!("cmd/{verb}"))
    }

    /// Every command of this robot (what its queryable is declared on).
    pub fn cmd_all(&self) -> String {
        self.key("cmd/**")
    }

    /// The verb named by a command key of this robot, or `None` for another key.
    pub fn verb_of<'k>(&self, key: &'k str) -> Option<&'k str> {
        key.strip_prefix(&self.key("cmd/"))
    }
}

/// Every robot's liveliness token of `role` in namespace `ns`.
pub fn liveliness_of_role(ns: &str, role: Role) -> String {
    format!("{ns}/{}/*", role.name())
}

/// Every Stinger's status in namespace `ns` (what the support robot watches).
pub fn every_stinger_status(ns: &str) -> String {
    format!("{ns}/stinger/*/status")
}

/// The simulation-only keys of one simulated Stinger's world: `{ns}/sim/stinger/{id}/...`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SimKeys {
    base: String,
}

impl SimKeys {
    /// The world keys of Stinger `id` in namespace `ns`.
    pub fn new(ns: &str, id: &str) -> Result<Self, KeyError> {
        validate_namespace(ns)?;
        validate_id(id)?;
        Ok(Self {
            base: format!("{ns}/sim/stinger/{id}"),
        })
    }

    /// Queryable: put the body in a section at a pose, gripped ([`SimPlace`]).
    pub fn place(&self) -> String {
        format!("{}/place", self.base)
    }

    /// Queryable: grip, ease or release the body ([`SimGrip`]); answers a [`SimGripReport`].
    pub fn grip(&self) -> String {
        format!("{}/grip", self.base)
    }

    /// Queryable: refill consumables in the world ([`SimRefill`]).
    pub fn refill(&self) -> String {
        format!("{}/refill", self.base)
    }

    /// Every world key of this Stinger (what the agent declares its queryable on).
    pub fn all(&self) -> String {
        format!("{}/**", self.base)
    }

    /// The act a world key of this Stinger names (`place`, `grip`, `refill`, or whatever
    /// follows the base), or `None` for another key.
    pub fn act_of<'k>(&self, key: &'k str) -> Option<&'k str> {
        key.strip_prefix(self.base.as_str())?.strip_prefix('/')
    }
}

/// The acts of a simulated world, as its keys name them.
pub const SIM_ACTS: [&str; 3] = ["place", "grip", "refill"];

/// How often a deployment robot repeats its holder report while it holds a Stinger, wall-clock
/// seconds: the report says what its grip carries *now*, so it must keep saying it.
pub const HOLDER_REPORT_PERIOD_S: f64 = 0.5;

/// A holder report older than this (wall-clock seconds) is stale and counts as no grip: four
/// report periods, so a report lost or held up for up to three periods (a link that drops and
/// reconnects is back in a fraction of a second) still keeps the grip, and a silent holder is
/// taken for none within two seconds. Wall time, not mission time: network delays do not
/// scale with the simulator's time scale.
pub const HOLDER_STALE_AFTER_S: f64 = 4.0 * HOLDER_REPORT_PERIOD_S;

/// Arguments of a Stinger's `cmd/holder/{holder_id}`: its holder (the deployment robot) says how much of the
/// robot's weight it carries and how far it felt the body move. The Stinger's controller reads
/// this as its holder report (`HolderReport`): `load_fraction` 1 is a full grip, 0 let go.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct HolderArgs {
    /// The holder's robot id.
    pub holder_id: String,
    /// Share of the load the holder carries, 0 (let go) to 1 (full grip).
    pub load_fraction: f64,
    /// How far the holder felt the body move since it began easing, metres (0 or more).
    #[serde(default)]
    pub moved_m: f64,
    /// Where along the tunnel the holder placed the robot, metres (it reports it in `status`).
    #[serde(default)]
    pub station_m: Option<f64>,
}

/// What a Stinger may need from the fleet: a consumable a support robot brings, or a hold (a
/// deployment robot's grip).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Supply {
    /// A charged battery (power unit).
    Battery,
    /// Drilling fluid.
    Fluid,
    /// A new drill bit.
    Bit,
    /// A deployment robot's grip: raised when a slip starts while nobody holds the body (the
    /// robot has stopped, its brace kept); met when a holder reports a full grip. Not a
    /// consumable: no support robot brings it, and `resupply` refuses it.
    Hold,
}

impl Supply {
    /// The consumables a support robot brings (every supply but `Hold`).
    pub const CONSUMABLES: [Supply; 3] = [Supply::Battery, Supply::Fluid, Supply::Bit];

    /// The wire name.
    pub const fn name(self) -> &'static str {
        match self {
            Supply::Battery => "battery",
            Supply::Fluid => "fluid",
            Supply::Bit => "bit",
            Supply::Hold => "hold",
        }
    }

    /// Whether a support robot brings it (a battery, fluid or a bit; not a hold).
    pub const fn is_consumable(self) -> bool {
        !matches!(self, Supply::Hold)
    }
}

/// Arguments of a Stinger's `cmd/resupply`: a support robot announces that it refills or swaps
/// these (refused while the robot moves or drills).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ResupplyArgs {
    /// The support robot's id.
    pub by: String,
    /// What it refills or swaps (at least one).
    pub supplies: Vec<Supply>,
}

/// What a Stinger lacks: in its `status.needs` and as a `need_raised` event. A consumable
/// running low, or a `hold` (level: the share of a full grip a holder reports, 0 when none;
/// threshold 1: met by a full grip).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Need {
    /// What is low.
    pub supply: Supply,
    /// Its level, as a share of full (bit: of life left; hold: of a full grip).
    pub level: f64,
    /// The share below which the robot asks for it.
    pub threshold: f64,
}

/// `sim/.../place`: the simulated world puts the body in a new section at a pose, held by the
/// deployment robot's grip (load fraction 1), legs stowed. Refused unless the Stinger is stowed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SimPlace {
    /// The section's outline, anticlockwise, metres, in the section's frame (as the shared Koutzi
    /// files give it, the floor under the body near y = 0).
    pub section_m: Vec<[f64; 2]>,
    /// The body's pose in that frame.
    pub pose: BodyPose,
    /// Gravity in the section's frame, m/s^2 (the planner's and the simulator's).
    pub gravity_mps2: [f64; 2],
    /// Rock friction coefficient.
    pub friction_mu: f64,
    /// Where along the tunnel the section is, metres (for status and logs).
    pub station_m: f64,
}

/// What the grip of the simulated world is asked to do.
///
/// On the wire a map tagged by `action` (`{"action": "ease", "load_fraction": 0.5}`); a field
/// the action does not have is refused as unknown (serde's tagged enums would let it pass on
/// the actions without fields).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "action", try_from = "SimGripFields")]
pub enum SimGrip {
    /// Take the whole load (load fraction 1).
    Grip,
    /// Carry this share of the load present when easing began (0..1).
    Ease {
        /// Share kept, 0 to 1.
        load_fraction: f64,
    },
    /// Let go entirely.
    Release,
    /// Only report.
    Report,
}

/// The fields of a [`SimGrip`] as they come, checked against the action.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SimGripFields {
    action: SimGripAction,
    #[serde(default)]
    load_fraction: Option<f64>,
}

#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
enum SimGripAction {
    Grip,
    Ease,
    Release,
    Report,
}

impl TryFrom<SimGripFields> for SimGrip {
    type Error = String;

    fn try_from(f: SimGripFields) -> Result<Self, String> {
        let no_fraction = |grip: SimGrip, action: &str| match f.load_fraction {
            None => Ok(grip),
            Some(_) => Err(format!(
                "unknown field `load_fraction` for action {action}: only ease takes it"
            )),
        };
        match f.action {
            SimGripAction::Ease => match f.load_fraction {
                Some(load_fraction) => Ok(SimGrip::Ease { load_fraction }),
                None => Err("missing field `load_fraction` for action ease".into()),
            },
            SimGripAction::Grip => no_fraction(SimGrip::Grip, "grip"),
            SimGripAction::Release => no_fraction(SimGrip::Release, "release"),
            SimGripAction::Report => no_fraction(SimGrip::Report, "report"),
        }
    }
}

/// The simulated grip's answer: what it carries now and how far it felt the body move.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SimGripReport {
    /// Share of the load carried, 0 to 1.
    pub load_fraction: f64,
    /// How far the body moved under the grip since easing began, metres.
    pub moved_m: f64,
}

/// `sim/.../refill`: the world refills or swaps these consumables.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SimRefill {
    /// What is refilled or swapped.
    pub supplies: Vec<Supply>,
}

/// The answer of `sim/.../place` and `sim/.../refill`: the world's grip and consumables after
/// the change.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SimWorldReport {
    /// The grip now.
    pub grip: SimGripReport,
    /// Battery, fluid and bit wear now.
    pub consumables: Consumables,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn role_keys_follow_the_stinger_layout() {
        let d = RoleKeys::new("fleet", Role::Deployer, "d1").unwrap();
        assert_eq!(d.liveliness(), "fleet/deployer/d1");
        assert_eq!(d.status(), "fleet/deployer/d1/status");
        assert_eq!(d.events(), "fleet/deployer/d1/events");
        assert_eq!(d.cmd("place"), "fleet/deployer/d1/cmd/place");
        assert_eq!(d.verb_of("fleet/deployer/d1/cmd/lift"), Some("lift"));
        assert_eq!(d.verb_of("fleet/support/d1/cmd/lift"), None);
        assert_eq!(
            liveliness_of_role("fleet", Role::Support),
            "fleet/support/*"
        );
        assert!(RoleKeys::new("fleet", Role::Support, "r*").is_err());
        let s = SimKeys::new("fleet", "s1").unwrap();
        assert_eq!(s.place(), "fleet/sim/stinger/s1/place");
        assert_eq!(s.grip(), "fleet/sim/stinger/s1/grip");
        assert_eq!(s.all(), "fleet/sim/stinger/s1/**");
        assert_eq!(s.act_of("fleet/sim/stinger/s1/refill"), Some("refill"));
        assert_eq!(s.act_of("fleet/sim/stinger/s10/refill"), None);
    }

    #[test]
    fn grip_actions_are_tagged() {
        let e: SimGrip = serde_json::from_str(r#"{"action":"ease","load_fraction":0.5}"#).unwrap();
        assert_eq!(e, SimGrip::Ease { load_fraction: 0.5 });
        for g in [SimGrip::Grip, SimGrip::Release, SimGrip::Report, e] {
            let j = serde_json::to_string(&g).unwrap();
            assert_eq!(serde_json::from_str::<SimGrip>(&j).unwrap(), g, "{j}");
        }
        for bad in [
            r#"{"action":"grip","force":3}"#,
            r#"{"action":"grip","load_fraction":0.5}"#,
            r#"{"action":"ease"}"#,
            r#"{"action":"squeeze"}"#,
        ] {
            let e = serde_json::from_str::<SimGrip>(bad)
                .unwrap_err()
                .to_string();
            assert!(!e.is_empty(), "{bad}");
        }
        let h: Result<HolderArgs, _> =
            serde_json::from_str(r#"{"holder_id":"d1","load_fraction":1,"typo":1}"#);
        assert!(h.is_err());
    }
}

/// The reply to a command: as a Stinger's (`{"result": "accepted", "goal_id", "verb"}`, or an
/// error reply `{"result": "rejected", "code", "reason"}`), with the robot's own verb names.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "result", rename_all = "snake_case")]
pub enum RobotReply {
    /// Accepted; `goal_id` is null for the verbs that act at once.
    Accepted {
        /// The new goal's id.
        goal_id: Option<GoalId>,
        /// The verb accepted.
        verb: String,
    },
    /// Refused; nothing changed.
    Rejected {
        /// What kind of refusal.
        code: RejectCode,
        /// What exactly was wrong.
        reason: String,
    },
}
