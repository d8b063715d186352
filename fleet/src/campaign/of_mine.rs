//! The mine's sites as the campaign sees them.

use super::file::SiteRef;

/// The mine's drill sites as the campaign sees them, in the mine's order.
pub fn sites_of(mine: &crate::mine::Mine) -> Vec<SiteRef> {
    mine.sites
        .iter()
        .map(|s| SiteRef {
            id: s.id.clone(),
            station_m: s.station_m,
            depth_m: s.depth_m,
            thrust_n: s.thrust_n,
            holes_rad: Vec::new(),
        })
        .collect()
}
