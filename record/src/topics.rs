//! What a recorded key is: which robot it belongs to, which message it carries, and that
//! message's schema (generated from the Rust type with `schemars`, so the file describes itself).

use stinger_fleet::campaign::CampaignReport;
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::robot::RobotEventMessage;
use stinger_fleet::support::SupportStatus;
use stinger_proto::wire::{EventMessage, StatusReport, TelemetrySample};

use crate::section::SectionOutline;

/// The message a recorded key carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MessageKind {
    /// A Stinger's `status`.
    StingerStatus,
    /// A Stinger's `telemetry`.
    Telemetry,
    /// A Stinger's `events`.
    StingerEvents,
    /// A deployment robot's `status`.
    DeployerStatus,
    /// A support robot's `status`.
    SupportStatus,
    /// A deployment or support robot's `events`.
    RobotEvents,
    /// A campaign's report (written by `stingerctl fleet --mcap`).
    CampaignReport,
    /// A Stinger's section and its body's place in it (written by the program that knows it).
    Section,
    /// Anything else published under the namespace: recorded as JSON without a schema.
    Other,
}

impl MessageKind {
    /// The schema's name in the file (`""` for none).
    pub fn schema_name(self) -> &'static str {
        match self {
            MessageKind::StingerStatus => "stinger.StatusReport",
            MessageKind::Telemetry => "stinger.TelemetrySample",
            MessageKind::StingerEvents => "stinger.EventMessage",
            MessageKind::DeployerStatus => "stinger.DeployerStatus",
            MessageKind::SupportStatus => "stinger.SupportStatus",
            MessageKind::RobotEvents => "stinger.RobotEventMessage",
            MessageKind::CampaignReport => "stinger.CampaignReport",
            MessageKind::Section => "stinger.SectionOutline",
            MessageKind::Other => "",
        }
    }

    /// The JSON schema of the message, from its Rust type (`None` for [`MessageKind::Other`]).
    pub fn schema(self) -> Option<serde_json::Value> {
        let schema = match self {
            MessageKind::StingerStatus => schemars::schema_for!(StatusReport),
            MessageKind::Telemetry => schemars::schema_for!(TelemetrySample),
            MessageKind::StingerEvents => schemars::schema_for!(EventMessage),
            MessageKind::DeployerStatus => schemars::schema_for!(DeployerStatus),
            MessageKind::SupportStatus => schemars::schema_for!(SupportStatus),
            MessageKind::RobotEvents => schemars::schema_for!(RobotEventMessage),
            MessageKind::CampaignReport => schemars::schema_for!(CampaignReport),
            MessageKind::Section => schemars::schema_for!(SectionOutline),
            MessageKind::Other => return None,
        };
        Some(schema.to_value())
    }

    /// Whether the robot publishes it reliably with a history (zenoh-ext's advanced publisher),
    /// so the recorder and replay use the advanced subscriber and publisher for it.
    pub fn is_events(self) -> bool {
        matches!(self, MessageKind::StingerEvents | MessageKind::RobotEvents)
    }
}

/// The robot roles whose keys are `{ns}/{role}/{id}/...`.
pub const ROLES: [&str; 3] = ["stinger", "deployer", "support"];

/// A key under the recorded namespace, taken apart.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topic {
    /// The key relative to the namespace (`stinger/s1/status`).
    pub relative: String,
    /// The robot's role and id, when the key is a robot's.
    pub robot: Option<(String, String)>,
    /// What it carries.
    pub kind: MessageKind,
}

impl Topic {
    /// Classifies `key` (a full key expression) of namespace `ns`; `None` when it is outside it.
    pub fn of(ns: &str, key: &str) -> Option<Self> {
        let relative = key.strip_prefix(ns)?.strip_prefix('/')?.to_string();
        let chunks: Vec<&str> = relative.split('/').collect();
        let robot = match chunks.as_slice() {
            [role, id, ..] if ROLES.contains(role) => Some((role.to_string(), id.to_string())),
            _ => None,
        };
        let kind = match chunks.as_slice() {
            ["stinger", _, "status"] => MessageKind::StingerStatus,
            ["stinger", _, "telemetry"] => MessageKind::Telemetry,
            ["stinger", _, "events"] => MessageKind::StingerEvents,
            ["stinger", _, "section"] => MessageKind::Section,
            ["deployer", _, "status"] => MessageKind::DeployerStatus,
            ["support", _, "status"] => MessageKind::SupportStatus,
            ["deployer" | "support", _, "events"] => MessageKind::RobotEvents,
            ["campaign", "report"] => MessageKind::CampaignReport,
            _ => MessageKind::Other,
        };
        Some(Self {
            relative,
            robot,
            kind,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_classified_by_role_and_leaf() {
        let t = Topic::of("fleet", "fleet/stinger/s1/telemetry").unwrap();
        assert_eq!(t.kind, MessageKind::Telemetry);
        assert_eq!(t.robot, Some(("stinger".into(), "s1".into())));
        assert_eq!(t.relative, "stinger/s1/telemetry");
        let d = Topic::of("mine/a", "mine/a/deployer/d1/events").unwrap();
        assert_eq!(d.kind, MessageKind::RobotEvents);
        assert!(d.kind.is_events());
        let other = Topic::of("fleet", "fleet/stinger/s1/cmd/brace").unwrap();
        assert_eq!(other.kind, MessageKind::Other);
        assert!(Topic::of("fleet", "fleetx/stinger/s1/status").is_none());
        assert!(Topic::of("fleet", "other/stinger/s1/status").is_none());
    }

    #[test]
    fn every_robot_message_has_a_schema_naming_its_fields() {
        let status = MessageKind::StingerStatus.schema().unwrap().to_string();
        for field in ["robot_id", "phase", "leg_force_n", "drill_depth_m"] {
            assert!(status.contains(field), "{field} missing from {status}");
        }
        let telemetry = MessageKind::Telemetry.schema().unwrap().to_string();
        assert!(telemetry.contains("\"step\""), "{telemetry}");
        for kind in [
            MessageKind::StingerEvents,
            MessageKind::DeployerStatus,
            MessageKind::SupportStatus,
            MessageKind::RobotEvents,
            MessageKind::CampaignReport,
            MessageKind::Section,
        ] {
            assert!(kind.schema().is_some(), "{kind:?}");
        }
        assert!(MessageKind::Other.schema().is_none());
    }
}
