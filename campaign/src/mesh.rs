//! The local fleet's routers (`stingerctl fleet --routers N`): N Zenoh routers in this process,
//! each on its own free loopback port, every one linked to every other (a full mesh, as the
//! routers of a mine's galleries are along their backbone), and each robot a client of all of
//! them with its home router first (docs/fleet.md, "A mesh of routers").
//!
//! A client opens one session, to the first router of its list that answers; when that router
//! goes it tries all of them at once and stays with the first that answers, declaring its
//! tokens, subscribers and queryables again there. The routers pass every declaration on to
//! each other, so the campaign on the first router sees every robot whichever router it is on.

use anyhow::{bail, Result};
use stinger_client::{Mode, ZenohOptions};

/// The most routers a local fleet starts (each is a Zenoh runtime in this process).
pub const MAX_ROUTERS: usize = 16;

/// N routers of a local fleet, meshed.
pub struct RouterMesh {
    /// Each router's endpoint (`tcp/127.0.0.1:PORT`), in order.
    pub endpoints: Vec<String>,
    /// The routers' sessions, in the same order: the first is the campaign's.
    pub sessions: Vec<zenoh::Session>,
}

impl RouterMesh {
    /// Opens `count` routers on free loopback ports, router k linked to routers 1..k-1.
    /// `count` is 1 to [`MAX_ROUTERS`]; anything else is refused naming the range.
    pub async fn open(count: usize) -> Result<RouterMesh> {
        if !(1..=MAX_ROUTERS).contains(&count) {
            bail!("--routers {count}: allowed 1 to {MAX_ROUTERS}");
        }
        let mut endpoints = Vec::with_capacity(count);
        for _ in 0..count {
            endpoints.push(format!("tcp/127.0.0.1:{}", crate::free_port()?));
        }
        let mut sessions = Vec::with_capacity(count);
        for (k, endpoint) in endpoints.iter().enumerate() {
            // A router links to the ones before it: one link per pair. Its connects retry in
            // the background (a router's default), so none waits for another here.
            let session = ZenohOptions {
                mode: Mode::Router,
                listen: vec![endpoint.clone()],
                connect: endpoints[..k].to_vec(),
                config_file: None,
                no_scouting: true,
            }
            .open()
            .await?;
            sessions.push(session);
        }
        Ok(RouterMesh {
            endpoints,
            sessions,
        })
    }

    /// How many routers.
    pub fn len(&self) -> usize {
        self.endpoints.len()
    }

    /// Never: a mesh has at least one router.
    pub fn is_empty(&self) -> bool {
        self.endpoints.is_empty()
    }

    /// The routers robot number `index` (0-based, in start order) connects to: its home router
    /// (`index` modulo the count) first, then the others in order after it. The robots are
    /// spread round the routers.
    pub fn endpoints_for(&self, index: usize) -> Vec<String> {
        let n = self.endpoints.len();
        (0..n)
            .map(|k| self.endpoints[(index + k) % n].clone())
            .collect()
    }

    /// The home router of robot number `index` (0-based).
    pub fn home_of(&self, index: usize) -> usize {
        index % self.endpoints.len().max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_are_spread_round_the_routers_each_with_every_router() {
        let mesh = RouterMesh {
            endpoints: vec!["a".into(), "b".into(), "c".into()],
            sessions: vec![],
        };
        assert_eq!(mesh.endpoints_for(0), ["a", "b", "c"]);
        assert_eq!(mesh.endpoints_for(1), ["b", "c", "a"]);
        assert_eq!(mesh.endpoints_for(2), ["c", "a", "b"]);
        assert_eq!(mesh.endpoints_for(3), ["a", "b", "c"]);
        assert_eq!(mesh.home_of(4), 1);
    }

    #[tokio::test(flavor = "multi_thread")]
    async fn a_count_outside_the_range_is_refused_naming_it() {
        for bad in [0, MAX_ROUTERS + 1] {
            let e = RouterMesh::open(bad).await.err().expect("refused");
            assert!(
                e.to_string().contains(&format!("--routers {bad}"))
                    && e.to_string().contains("allowed 1 to 16"),
                "{e}"
            );
        }
    }
}
