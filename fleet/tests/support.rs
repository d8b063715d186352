//! The support robot's model: needs raised by Stingers' status are served in order of arrival,
//! one at a time, with announcements retried while a Stinger is busy; stock runs out and is
//! fetched from the depot; refusals change nothing.

use stinger_fleet::mine::koutzi_sample;
use stinger_fleet::robot::{RobotEvent, RobotOutcome};
use stinger_fleet::support::{
    ServeArgs, StingerNeeds, Stock, Support, SupportAction, SupportCommand, SupportConfig,
    SupportResult,
};
use stinger_proto::codec::Format;
use stinger_proto::fleet::{Need, Supply};
use stinger_proto::mission::{CancelArgs, GoalId};
use stinger_proto::wire::{GoalState, RejectCode, Rejected};

const DT: f64 = 0.1;

fn need(supply: Supply, level: f64) -> Need {
    Need {
        supply,
        level,
        threshold: 0.2,
    }
}

fn seen(stinger: &str, station_m: f64, needs: Vec<Need>) -> StingerNeeds {
    StingerNeeds {
        stinger: stinger.into(),
        station_m: Some(station_m),
        needs,
    }
}

/// Answers every action; `busy` Stingers refuse the first `n` announcements (`wrong_phase`).
#[derive(Default)]
struct World {
    refuse_first: u32,
    announced: Vec<String>,
    refilled: Vec<(String, Vec<Supply>)>,
}

impl World {
    /// Answers until the robot asks nothing more.
    fn answer(&mut self, s: &mut Support) {
        loop {
            let actions = s.take_actions();
            if actions.is_empty() {
                return;
            }
            self.answer_each(s, actions);
        }
    }

    fn answer_each(&mut self, s: &mut Support, actions: Vec<SupportAction>) {
        for a in actions {
            match a {
                SupportAction::Resupply {
                    token,
                    stinger,
                    args,
                } => {
                    assert_eq!(args.by, "r1");
                    self.announced.push(stinger);
                    if self.refuse_first > 0 {
                        self.refuse_first -= 1;
                        s.done(
                            token,
                            SupportResult::Rejected(Rejected {
                                code: RejectCode::WrongPhase,
                                reason: "refused in phase drilling".into(),
                            }),
                        );
                    } else {
                        s.done(token, SupportResult::Done);
                    }
                }
                SupportAction::SimRefill {
                    token,
                    stinger,
                    refill,
                } => {
                    self.refilled.push((stinger, refill.supplies));
                    s.done(token, SupportResult::Done);
                }
            }
        }
    }
}

fn run(s: &mut Support, w: &mut World, secs: f64) {
    let mut t = 0.0;
    while t < secs {
        w.answer(s);
        s.step(DT);
        t += DT;
    }
    w.answer(s);
}

fn events(s: &mut Support) -> Vec<RobotEvent> {
    s.take_events().into_iter().map(|e| e.event).collect()
}

fn robot(config: SupportConfig) -> Support {
    Support::new("r1", config, koutzi_sample().unwrap())
}

#[test]
fn a_need_in_a_stingers_status_is_served_once_and_its_stock_used() {
    let mut s = robot(SupportConfig::default());
    let mut w = World::default();
    s.observe(seen("s1", 20.0, vec![need(Supply::Battery, 0.1)]));
    // The same need in the next status is not queued again.
    s.observe(seen("s1", 20.0, vec![need(Supply::Battery, 0.09)]));
    assert_eq!(
        s.status().queue.len() + s.status().serving.iter().count(),
        1
    );
    run(&mut s, &mut w, 120.0);
    assert_eq!(w.refilled, vec![("s1".to_string(), vec![Supply::Battery])]);
    let st = s.status();
    assert_eq!(st.served, 1);
    assert_eq!(st.stock.battery, Stock::default().battery - 1);
    assert_eq!(st.station_m, 20.0);
    assert_eq!(st.state, "idle");
    assert_eq!(st.goal.unwrap().state, GoalState::Succeeded);
    let ev = events(&mut s);
    let order: Vec<&str> = ev
        .iter()
        .filter_map(|e| match e {
            RobotEvent::NeedReceived { .. } => Some("need_received"),
            RobotEvent::GoalAccepted { .. } => Some("goal_accepted"),
            RobotEvent::Arrived { .. } => Some("arrived"),
            RobotEvent::Resupplied { .. } => Some("resupplied"),
            RobotEvent::GoalFinished { .. } => Some("goal_finished"),
            _ => None,
        })
        .collect();
    assert_eq!(
        order,
        vec![
            "need_received",
            "goal_accepted",
            "arrived",
            "resupplied",
            "goal_finished"
        ]
    );
    // Still listed (its status lags): not served again; gone, then low again: served again.
    s.observe(seen("s1", 20.0, vec![need(Supply::Battery, 0.1)]));
    assert!(s.status().serving.is_none() && s.status().queue.is_empty());
    s.observe(seen("s1", 20.0, vec![]));
    s.observe(seen("s1", 20.0, vec![need(Supply::Battery, 0.15)]));
    assert!(s.status().serving.is_some());
}

#[test]
fn needs_are_served_in_order_of_arrival_one_at_a_time() {
    let mut s = robot(SupportConfig::default());
    let mut w = World::default();
    s.observe(seen("s2", 40.0, vec![need(Supply::Fluid, 0.1)]));
    s.observe(seen("s1", 10.0, vec![need(Supply::Bit, 0.05)]));
    let st = s.status();
    assert_eq!(st.serving.as_ref().unwrap().stinger, "s2");
    assert_eq!(st.queue.len(), 1);
    // s2's second need joins nothing running: it is its own job, after s1's.
    s.observe(seen(
        "s2",
        40.0,
        vec![need(Supply::Fluid, 0.1), need(Supply::Battery, 0.1)],
    ));
    assert_eq!(s.status().queue.len(), 2);
    run(&mut s, &mut w, 600.0);
    let who: Vec<&str> = w.refilled.iter().map(|(s, _)| s.as_str()).collect();
    assert_eq!(who, vec!["s2", "s1", "s2"]);
    assert_eq!(s.status().served, 3);
}

#[test]
fn a_busy_stinger_is_asked_again_until_it_accepts() {
    let config = SupportConfig {
        retry_s: 2.0,
        ..SupportConfig::default()
    };
    let mut s = robot(config);
    let mut w = World {
        refuse_first: 3,
        ..World::default()
    };
    s.command(SupportCommand::Serve(ServeArgs {
        stinger: "s1".into(),
        supplies: vec![Supply::Fluid],
    }))
    .unwrap();
    // Unknown station: it serves at the depot, where a Stinger starts.
    run(&mut s, &mut w, 60.0);
    assert_eq!(w.announced.len(), 4);
    assert_eq!(w.refilled.len(), 1);
    // One that never accepts: the job fails after the last attempt, saying why.
    let config = SupportConfig {
        retry_s: 1.0,
        max_attempts: 3,
        ..SupportConfig::default()
    };
    let mut s = robot(config);
    let mut w = World {
        refuse_first: 100,
        ..World::default()
    };
    let g = s
        .command(SupportCommand::Serve(ServeArgs {
            stinger: "s1".into(),
            supplies: vec![Supply::Bit],
        }))
        .unwrap()
        .unwrap();
    run(&mut s, &mut w, 30.0);
    let goal = s.status().goal.unwrap();
    assert_eq!((goal.goal_id, goal.state), (g, GoalState::Failed));
    assert!(
        matches!(goal.outcome, Some(RobotOutcome::Failed { ref reason, .. }) if reason.contains("3 times"))
    );
    assert!(w.refilled.is_empty());
}

#[test]
fn an_empty_stock_is_fetched_from_the_depot_first() {
    let config = SupportConfig {
        stock: Stock {
            battery: 1,
            fluid: 1,
            bit: 1,
        },
        ..SupportConfig::default()
    };
    let mut s = robot(config);
    let mut w = World::default();
    s.observe(seen("s1", 30.0, vec![need(Supply::Battery, 0.1)]));
    run(&mut s, &mut w, 150.0);
    assert_eq!(s.status().stock.battery, 0);
    s.command(SupportCommand::Serve(ServeArgs {
        stinger: "s1".into(),
        supplies: vec![Supply::Battery],
    }))
    .unwrap();
    s.step(DT);
    assert_eq!(s.status().state, "restocking");
    run(&mut s, &mut w, 300.0);
    assert_eq!(w.refilled.len(), 2);
    assert_eq!(s.status().stock.battery, 0, "restocked to 1, then used");
    assert!(
        s.status().odometer_m > 30.0 * 3.0 - 1.0,
        "there, back to the depot, there again"
    );
}

#[test]
fn bad_commands_are_refused_by_name_and_change_nothing() {
    let mut s = robot(SupportConfig::default());
    events(&mut s);
    let before = s.status();
    for (c, code, text) in [
        (
            SupportCommand::Serve(ServeArgs {
                stinger: "s1".into(),
                supplies: vec![],
            }),
            RejectCode::OutOfRange,
            "supplies",
        ),
        (
            SupportCommand::Serve(ServeArgs {
                stinger: "s/1".into(),
                supplies: vec![Supply::Bit],
            }),
            RejectCode::OutOfRange,
            "stinger",
        ),
        (SupportCommand::Reset, RejectCode::WrongPhase, "e_stop"),
        (
            SupportCommand::Cancel(CancelArgs { goal_id: GoalId(4) }),
            RejectCode::UnknownGoal,
            "goal-4",
        ),
    ] {
        let e = s.command(c.clone()).unwrap_err();
        assert_eq!(e.code, code, "{c:?}");
        assert!(e.reason.contains(text), "{c:?}: {e}");
        assert_eq!(s.status(), before);
    }
    assert!(events(&mut s).is_empty());
    // Payloads by the contract's rules.
    use stinger_fleet::support::SupportVerb;
    let e = SupportCommand::decode(
        SupportVerb::Serve,
        br#"{"stinger":"s1","supplies":["battery"],"x":1}"#,
        Format::Json,
    )
    .unwrap_err();
    assert_eq!(e.code, RejectCode::UnknownField);
    let e = SupportCommand::decode(
        SupportVerb::Serve,
        br#"{"stinger":"s1","supplies":["gold"]}"#,
        Format::Json,
    )
    .unwrap_err();
    assert_eq!(e.code, RejectCode::MalformedPayload);
    let e = SupportCommand::decode(SupportVerb::Serve, b"[1,2]", Format::Json).unwrap_err();
    assert_eq!(e.code, RejectCode::MalformedPayload);
    assert!(SupportCommand::decode(SupportVerb::Estop, b"junk", Format::Json).is_ok());
    assert_eq!(
        SupportVerb::parse("dance").unwrap_err().code,
        RejectCode::UnknownVerb
    );
}

#[test]
fn estop_cancels_the_running_and_queued_jobs_and_serve_waits_for_reset() {
    let mut s = robot(SupportConfig::default());
    let a = s
        .command(SupportCommand::Serve(ServeArgs {
            stinger: "s1".into(),
            supplies: vec![Supply::Bit],
        }))
        .unwrap()
        .unwrap();
    let b = s
        .command(SupportCommand::Serve(ServeArgs {
            stinger: "s2".into(),
            supplies: vec![Supply::Bit],
        }))
        .unwrap()
        .unwrap();
    s.command(SupportCommand::Estop).unwrap();
    let finished: Vec<GoalId> = events(&mut s)
        .into_iter()
        .filter_map(|e| match e {
            RobotEvent::GoalFinished {
                goal_id,
                outcome: RobotOutcome::Cancelled { .. },
                ..
            } => Some(goal_id),
            _ => None,
        })
        .collect();
    assert_eq!(finished, vec![a, b]);
    let st = s.status();
    assert_eq!(st.state, "e_stop");
    assert!(st.serving.is_none() && st.queue.is_empty());
    let e = s
        .command(SupportCommand::Serve(ServeArgs {
            stinger: "s1".into(),
            supplies: vec![Supply::Bit],
        }))
        .unwrap_err();
    assert_eq!(e.code, RejectCode::WrongPhase);
    // Needs seen while e-stopped are not queued.
    s.observe(seen("s1", 5.0, vec![need(Supply::Fluid, 0.1)]));
    assert!(s.status().queue.is_empty());
    s.command(SupportCommand::Reset).unwrap();
    assert_eq!(s.status().state, "idle");
}
