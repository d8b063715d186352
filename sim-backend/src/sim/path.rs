//! What the drill's stepping keeps between steps: the room about its line (so the ray cast
//! along the axis is skipped while the line is certainly clear) and the hole once collared.
//! A leaf: the state holds these, the drill step uses them.

use stinger_proto::Vec2;

use crate::tunnel::Tunnel;

/// The drill's line from the body point to the bit is in open air when the two discs about
/// them that hold no rock overlap it by this much (far above the ray cast's tolerance).
const PATH_MARGIN_M: f64 = 1e-3;
/// The discs' radii are probed afresh once either end has moved this far since its probe.
const PATH_REPROBE_M: f64 = 1e-3;

/// Room around the body point and the bit, each a lower bound of the distance to the nearest
/// wall (its clearance where it was probed, less the distance moved since): when the two discs
/// cover the drill's line, the ray cast along the axis would meet no wall before the bit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct DrillPath {
    probed: bool,
    body_at: Vec2,
    body_room_m: f64,
    bit_at: Vec2,
    bit_room_m: f64,
}

impl DrillPath {
    /// True when the segment from `body` to `bit` (`reach` long) certainly holds no wall point:
    /// each of its points lies within the room of one end. Probes the wall again only when the
    /// kept bounds have worn by [`PATH_REPROBE_M`], so a drill resting just short of covered
    /// pays no probes a step on top of its ray cast.
    pub(super) fn clear(&mut self, tunnel: &Tunnel, body: Vec2, bit: Vec2, reach: f64) -> bool {
        let covers = |body_room: f64, bit_room: f64| {
            body_room > 0.0 && bit_room > 0.0 && body_room + bit_room > reach + PATH_MARGIN_M
        };
        let (body_moved, bit_moved) = ((body - self.body_at).norm(), (bit - self.bit_at).norm());
        if self.probed && covers(self.body_room_m - body_moved, self.bit_room_m - bit_moved) {
            return true;
        }
        if self.probed && body_moved < PATH_REPROBE_M && bit_moved < PATH_REPROBE_M {
            return false;
        }
        *self = DrillPath {
            probed: true,
            body_at: body,
            body_room_m: tunnel.probe(body).clearance_m,
            bit_at: bit,
            bit_room_m: tunnel.probe(bit).clearance_m,
        };
        covers(self.body_room_m, self.bit_room_m)
    }
}

/// A hole collared in the rock: fixed there, whatever the body does afterwards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Hole {
    /// Where the hole meets the face.
    pub mouth: Vec2,
    /// Unit direction of the hole into the rock (the drill axis when it was collared).
    pub axis: Vec2,
}
