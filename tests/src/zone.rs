//! The zone-stop tests' shared check: a Stinger a zone stopped keeps its brace and nothing it
//! holds moves while the zone stays stopped; then the zone is cleared.

use std::time::Duration;

use stinger_client::{Fleet, Robot};
use stinger_proto::mission::Phase;
use stinger_proto::wire::StatusReport;
use stinger_proto::zone::{ZoneAction, ZoneOrder};

/// Checks that `stinger` (stopped by `zone`) keeps its brace and its drill for `hold`, then
/// clears `zone` (every robot answering free): its status when it was checked first.
pub async fn held_still_then_cleared(
    fleet: &Fleet,
    stinger: &Robot,
    zone: &str,
    order: &ZoneOrder,
    hold: Duration,
) -> StatusReport {
    let held = stinger.status().await.unwrap();
    assert_eq!(held.phase, Phase::EStop);
    assert_eq!(
        held.zone_stop.as_ref().map(|f| f.zone.as_str()),
        Some(zone),
        "the zone stop behind its stop"
    );
    assert!(
        held.forces.leg_force_n.iter().all(|f| *f > 50.0),
        "{} keeps its brace: {:?}",
        stinger.id(),
        held.forces.leg_force_n
    );
    tokio::time::sleep(hold).await;
    let later = stinger.status().await.unwrap();
    assert_eq!(later.phase, Phase::EStop);
    assert!(
        (later.drill_depth_m - held.drill_depth_m).abs() < 1e-6,
        "the drill moved: {} -> {}",
        held.drill_depth_m,
        later.drill_depth_m
    );
    let clear = fleet
        .zone(zone, ZoneAction::Clear, order, Duration::from_secs(3))
        .await
        .unwrap();
    assert!(clear.answers.iter().all(|a| !a.stopped), "{clear:?}");
    held
}
