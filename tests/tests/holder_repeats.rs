//! The deployment robot's holder line (`stinger_robots::holder_line`) against a stand-in
//! Stinger whose replies to repeated reports are lost: the repeats keep coming every period or
//! so, so a grip that carries the body never looks stale to the Stinger
//! (`HOLDER_STALE_AFTER_S`). Before, a repeat waited out the client's 5 s time-out for a reply
//! and the line fell silent past the stale age.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use stinger_client::{Fleet, Mode, ZenohOptions};
use stinger_fleet::deployer::ActionResult;
use stinger_proto::codec::{self, Format};
use stinger_proto::fleet::{HolderArgs, HOLDER_REPORT_PERIOD_S, HOLDER_STALE_AFTER_S};
use stinger_proto::mission::Verb;
use stinger_proto::wire::CommandReply;
use stinger_robots::holder_line::HolderLines;
use stinger_tests::{free_port, loopback};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn holder_repeats_keep_coming_when_their_replies_are_lost() {
    let port = free_port();
    let stinger = ZenohOptions::loopback(Mode::Peer, vec![loopback(port)], vec![])
        .open()
        .await
        .unwrap();
    let _tokens = (
        stinger
            .liveliness()
            .declare_token("fleet/stinger/s9")
            .await
            .unwrap(),
        stinger
            .liveliness()
            .declare_token(format!("fleet/stinger/s9/session/{}", stinger.zid()))
            .await
            .unwrap(),
    );
    // The first report is answered; every later one is held unanswered (its reply lost).
    let arrivals: Arc<Mutex<Vec<Instant>>> = Arc::default();
    let held: Arc<Mutex<Vec<zenoh::query::Query>>> = Arc::default();
    let accepted = codec::encode(
        &CommandReply::Accepted {
            goal_id: None,
            verb: Verb::Holder,
        },
        Format::MsgPack,
    )
    .unwrap();
    let _queryable = stinger
        .declare_queryable("fleet/stinger/s9/cmd/holder/d1")
        .callback({
            let (arrivals, held) = (arrivals.clone(), held.clone());
            move |q| {
                let mut a = arrivals.lock().unwrap();
                a.push(Instant::now());
                if a.len() == 1 {
                    let _ = zenoh::Wait::wait(
                        q.reply(q.key_expr().clone(), accepted.clone())
                            .encoding(zenoh::bytes::Encoding::from("application/msgpack")),
                    );
                } else {
                    held.lock().unwrap().push(q);
                }
            }
        })
        .await
        .unwrap();

    let deployer = Fleet::connect(
        &ZenohOptions::loopback(Mode::Client, vec![], vec![loopback(port)]),
        "fleet",
    )
    .await
    .unwrap();
    let robot = deployer
        .wait_for_robot("s9", Duration::from_secs(10))
        .await
        .unwrap();
    let lines = HolderLines::default();
    let (done_tx, done_rx) = tokio::sync::oneshot::channel();
    let grip = HolderArgs {
        holder_id: "d1".into(),
        load_fraction: 1.0,
        moved_m: 0.0,
        station_m: None,
    };
    lines.send(
        "s9",
        || Some(robot),
        grip,
        Box::new(move |r| {
            let _ = done_tx.send(r);
        }),
    );
    let first = tokio::time::timeout(Duration::from_secs(10), done_rx)
        .await
        .unwrap()
        .unwrap();
    assert!(matches!(first, ActionResult::Done), "{first:?}");

    tokio::time::sleep(Duration::from_secs(6)).await;
    let a = arrivals.lock().unwrap().clone();
    let longest = a
        .windows(2)
        .map(|w| w[1] - w[0])
        .max()
        .unwrap_or(Duration::MAX);
    assert!(
        a.len() >= 6,
        "{} reports in 6 s of a grip (one per {HOLDER_REPORT_PERIOD_S} s expected)",
        a.len()
    );
    assert!(
        longest.as_secs_f64() < HOLDER_STALE_AFTER_S * 0.75,
        "the line was silent {longest:?} with its replies lost: the Stinger takes a grip \
         older than {HOLDER_STALE_AFTER_S} s for none"
    );
    drop(lines);
    held.lock().unwrap().clear();
    deployer.session().close().await.unwrap();
}
