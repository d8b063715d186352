//! Each Stinger's link during a campaign: its liveliness token going and coming back (a cut
//! network, a restarted router), the grace the campaign gives it before it counts it lost, and
//! every event received from it ([`LinkTally`], in the report's `links`).
//!
//! A Stinger is autonomous: cut off mid-drill it keeps its brace and ends its hole on its own,
//! so a token that goes is not yet a lost Stinger. Only one gone longer than
//! [`super::RunOptions::lost_after`] is (its agent killed, its container gone): then its site
//! fails and the campaign goes on without it.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use stinger_client::{ClientError, Fleet, Robot};
use stinger_fleet::campaign::{LinkTally, StingerLink};
use tokio::sync::watch;
use tokio::task::JoinHandle;

use crate::clock::Clock;

/// A watch per Stinger, by id.
pub type Watches = HashMap<String, watch::Receiver<bool>>;

/// The tallies and the tasks that keep them.
pub struct Links {
    tallies: Arc<Mutex<HashMap<String, LinkTally>>>,
    tasks: Vec<JoinHandle<()>>,
}

/// Waits while `raw` is `want`; false once its sender is gone.
async fn wait_while(raw: &mut watch::Receiver<bool>, want: bool) -> bool {
    while *raw.borrow_and_update() == want {
        if raw.changed().await.is_err() {
            return false;
        }
    }
    true
}

impl Links {
    /// Follows `stingers` on `fleet`: returns the links and, per Stinger, a watch that turns
    /// false once it has been gone for `lost_after` (and stays false), and one that is its
    /// liveliness token's presence now.
    pub async fn follow(
        fleet: &Fleet,
        stingers: &[Robot],
        clock: Clock,
        lost_after: Duration,
    ) -> Result<(Links, Watches, Watches), ClientError> {
        let tallies: Arc<Mutex<HashMap<String, LinkTally>>> = Arc::new(Mutex::new(
            stingers
                .iter()
                .map(|r| (r.id().to_string(), LinkTally::new(r.id())))
                .collect(),
        ));
        let mut tasks = Vec::new();
        let mut raw_tx = HashMap::new();
        let mut alive = HashMap::new();
        let mut present = HashMap::new();
        for robot in stingers {
            let id = robot.id().to_string();
            let (raw, mut raw_rx) = watch::channel(true);
            let (out, out_rx) = watch::channel(true);
            present.insert(id.clone(), raw.subscribe());
            raw_tx.insert(id.clone(), raw);
            alive.insert(id.clone(), out_rx);
            let t = tallies.clone();
            tasks.push(tokio::spawn(async move {
                loop {
                    if !wait_while(&mut raw_rx, true).await {
                        return;
                    }
                    let back = tokio::time::timeout(lost_after, wait_while(&mut raw_rx, false));
                    if back.await.is_err() {
                        if let Ok(mut t) = t.lock() {
                            if let Some(tally) = t.get_mut(&id) {
                                tally.lost();
                            }
                        }
                        let _ = out.send(false);
                        return;
                    }
                }
            }));
            let mut events = robot.events().await?;
            let (t, id) = (tallies.clone(), robot.id().to_string());
            tasks.push(tokio::spawn(async move {
                loop {
                    let got = events.next().await;
                    let Ok(mut t) = t.lock() else { return };
                    let Some(tally) = t.get_mut(&id) else { return };
                    match got {
                        Ok(e) => tally.event(e.seq, e.time_s, &e.text),
                        Err(ClientError::EventsMissed { count }) => tally.missed(count),
                        Err(ClientError::Closed(_)) => return,
                        Err(e) => tracing::warn!("{id}: an event could not be read: {e}"),
                    }
                }
            }));
        }
        let mut presence = fleet.presence().await?;
        let t = tallies.clone();
        tasks.push(tokio::spawn(async move {
            while let Ok(p) = presence.next().await {
                let Some(raw) = raw_tx.get(&p.id) else {
                    continue;
                };
                if let Ok(mut t) = t.lock() {
                    if let Some(tally) = t.get_mut(&p.id) {
                        if p.alive {
                            tally.back(clock.now_s());
                        } else {
                            tally.gone(clock.now_s());
                        }
                    }
                }
                if p.alive {
                    tracing::info!("{} is back", p.id);
                } else {
                    tracing::warn!("{} went away (liveliness token gone)", p.id);
                }
                let _ = raw.send(p.alive);
            }
        }));
        Ok((Links { tallies, tasks }, alive, present))
    }

    /// Stops following; the links as they stand, in the Stingers' order of the campaign.
    pub async fn finish(self, order: &[String]) -> Vec<StingerLink> {
        for t in &self.tasks {
            t.abort();
        }
        for t in self.tasks {
            let _ = t.await;
        }
        let Ok(t) = self.tallies.lock() else {
            return Vec::new();
        };
        order
            .iter()
            .filter_map(|id| t.get(id).map(LinkTally::report))
            .collect()
    }
}
