//! The mission vocabulary shared by the controller and the wire: phases, commands, events, fault
//! reasons, rejections and goal ids. Pure data with serde; field and variant names are
//! snake_case so MessagePack and JSON stay readable (Python's `msgpack` sees dicts).
//!
//! Compatibility: these types only grow additively (new variants, new optional fields).
//!
//! - [`phase`]: [`Phase`] and [`GoalId`].
//! - [`command`]: [`Command`], its arguments, [`Verb`], [`Rejection`].
//! - [`fault`]: [`FaultReason`], the sensors and problems it names, [`SafetyHalt`].
//! - [`event`]: [`Event`], [`EventKind`], [`GoalOutcome`].

mod command;
mod event;
mod fault;
mod phase;

pub use command::*;
pub use event::*;
pub use fault::*;
pub use phase::*;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::leg::Leg;

    #[test]
    fn command_json_is_readable_and_strict() {
        let c = Command::Drill(DrillArgs {
            depth_m: 0.05,
            thrust_n: 200.0,
            align_rad: None,
        });
        let j = serde_json::to_string(&c).unwrap();
        assert!(j.contains("\"verb\":\"drill\""), "{j}");
        assert!(j.contains("\"depth_m\":0.05"), "{j}");
        let back: Command = serde_json::from_str(&j).unwrap();
        assert_eq!(back, c);
        let bad = r#"{"verb":"drill","args":{"depth_m":0.1,"thrust_n":1,"speed":3}}"#;
        assert!(serde_json::from_str::<Command>(bad).is_err());
        let open: Command = serde_json::from_str(r#"{"verb":"open","args":{}}"#).unwrap();
        assert_eq!(open, Command::Open(OpenArgs::default()));
        let rel: Command = serde_json::from_str(r#"{"verb":"release"}"#).unwrap();
        assert_eq!(rel, Command::Release);
    }

    #[test]
    fn events_and_faults_round_trip_with_names() {
        let e = Event {
            time_s: 1.5,
            seq: 3,
            kind: EventKind::Fault {
                reason: FaultReason::SensorBad {
                    sensor: Sensor::LegForce(Leg::Left),
                    problem: SensorProblem::Frozen,
                    phase: Phase::HardBracing,
                },
            },
        };
        let j = serde_json::to_string(&e).unwrap();
        assert!(j.contains("\"kind\":\"fault\""), "{j}");
        assert!(j.contains("\"reason\":\"sensor_bad\""), "{j}");
        assert!(j.contains("\"phase\":\"hard_bracing\""), "{j}");
        assert_eq!(serde_json::from_str::<Event>(&j).unwrap(), e);
        let g = EventKind::GoalAccepted {
            goal_id: GoalId(7),
            verb: Verb::Brace,
        };
        let j = serde_json::to_string(&g).unwrap();
        assert_eq!(serde_json::from_str::<EventKind>(&j).unwrap(), g);
        assert!(serde_json::from_str::<EventKind>(&j.replace("brace", "fly")).is_err());
    }

    #[test]
    fn fault_display_names_leg_and_phase() {
        let f = FaultReason::NoContact {
            leg: Leg::Right,
            phase: Phase::InitialBracing,
        };
        let s = f.to_string();
        assert!(s.contains("right") && s.contains("initial_bracing"), "{s}");
    }

    #[test]
    fn goal_paths_run_through_moving_phases_to_a_rest() {
        for verb in Verb::ALL {
            let path = Phase::path(verb);
            let Some((rest, running)) = path.split_last() else {
                continue;
            };
            assert!(rest.is_at_rest(), "{verb} ends in {rest}");
            // `brace` from stowed passes through `open` without stopping there.
            for p in running.iter().filter(|p| **p != Phase::Open) {
                assert!(p.is_moving(), "{verb} runs through {p}");
            }
        }
        for p in Phase::ALL {
            assert!(!(p.is_moving() && p.is_at_rest()), "{p}");
        }
        assert!(!Phase::EStop.is_moving() && !Phase::Fault.is_moving());
    }

    #[test]
    fn phase_names_match_serde() {
        for p in Phase::ALL {
            let j = serde_json::to_string(&p).unwrap();
            assert_eq!(j, format!("\"{}\"", p.name()));
        }
    }
}
