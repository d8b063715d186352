//! Refusals on the wire: [`RejectCode`] for programs and [`Rejected`] with a reason for people.
//! A leaf module (it needs only the controller's [`Rejection`]), so every message module can
//! refuse without importing the others.

use serde::{Deserialize, Serialize};

use crate::mission::{Rejection, RejectionCode};

/// Why a command or query was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum RejectCode {
    /// The payload could not be decoded (syntax, wrong type, missing field).
    MalformedPayload,
    /// The payload names a field the command does not have.
    UnknownField,
    /// The payload is larger than the agent reads (`codec::MAX_REQUEST_PAYLOAD_BYTES`).
    PayloadTooLarge,
    /// The key's last chunk is not a verb.
    UnknownVerb,
    /// A command was addressed with a wildcard key.
    WildcardKey,
    /// A field's value is outside its allowed range.
    OutOfRange,
    /// The command is not valid in the robot's current phase.
    WrongPhase,
    /// `reset` was sent while the fault's cause is still present.
    FaultPersists,
    /// No active goal has the given id.
    UnknownGoal,
    /// The agent is shutting down or its control loop does not answer, or the service asked
    /// for is not offered by this agent (`cmd/holder` where the simulated world is the holder).
    Unavailable,
    /// `release` while a leg is out or loaded and no holder reports a full grip (the robot
    /// would fall).
    NotHeld,
    /// A deployment robot's `lift` while the Stinger it holds has a leg loaded or its drill
    /// turning (reserved for the deployment robot's interface).
    StingerLoaded,
    /// A `request_id` this robot already took for another command (another verb or other
    /// arguments): a new request needs a new id.
    RequestIdReused,
    /// A holder report or a deployment robot's `grip` for a Stinger that another live holder
    /// holds (a Stinger has one holder): the reason names the holder.
    HeldByOther,
    /// A holder report from a deployment robot whose session token (`{ns}/deployer/{id}/session/*`)
    /// is not on the network: only a live deployment robot may say it grips.
    HolderOffline,
    /// A query (`status`, `config`, `workspace`, `events`) shed under load: more came on its
    /// key than the robot answers per second (commands are never shed); ask again later.
    Busy,
    /// A zone stop holds the robot (`{ns}/zone/{zone}/stop`): nothing moves it, `reset`
    /// included, until the zone is cleared.
    ZoneStopped,
}

impl RejectCode {
    /// The `snake_case` name used on the wire.
    pub const fn name(self) -> &'static str {
        match self {
            RejectCode::MalformedPayload => "malformed_payload",
            RejectCode::UnknownField => "unknown_field",
            RejectCode::PayloadTooLarge => "payload_too_large",
            RejectCode::UnknownVerb => "unknown_verb",
            RejectCode::WildcardKey => "wildcard_key",
            RejectCode::OutOfRange => "out_of_range",
            RejectCode::WrongPhase => "wrong_phase",
            RejectCode::FaultPersists => "fault_persists",
            RejectCode::UnknownGoal => "unknown_goal",
            RejectCode::Unavailable => "unavailable",
            RejectCode::NotHeld => "not_held",
            RejectCode::StingerLoaded => "stinger_loaded",
            RejectCode::RequestIdReused => "request_id_reused",
            RejectCode::HeldByOther => "held_by_other",
            RejectCode::HolderOffline => "holder_offline",
            RejectCode::ZoneStopped => "zone_stopped",
            RejectCode::Busy => "busy",
        }
    }
}

/// A refusal: a code for programs and a reason for people.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[error("{}: {reason}", code.name())]
pub struct Rejected {
    /// What kind of refusal.
    pub code: RejectCode,
    /// What exactly was wrong, naming the field or phase.
    pub reason: String,
}

impl From<Rejection> for Rejected {
    fn from(r: Rejection) -> Self {
        let code = match r.code {
            RejectionCode::WrongPhase => RejectCode::WrongPhase,
            RejectionCode::InvalidArgument => RejectCode::OutOfRange,
            RejectionCode::FaultPersists => RejectCode::FaultPersists,
            RejectionCode::UnknownGoal => RejectCode::UnknownGoal,
            RejectionCode::NotHeld => RejectCode::NotHeld,
            RejectionCode::ZoneStopped => RejectCode::ZoneStopped,
        };
        Rejected {
            code,
            reason: r.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::Phase;

    #[test]
    fn controller_rejections_keep_their_class_and_phase() {
        let r: Rejected = Rejection {
            code: RejectionCode::WrongPhase,
            phase: Phase::Stowed,
            reason: "drill needs braced".into(),
        }
        .into();
        assert_eq!(r.code, RejectCode::WrongPhase);
        assert!(r.reason.contains("stowed"), "{}", r.reason);
    }
}
