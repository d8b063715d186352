//! [`SceneBuilder`]: the robots' scene for Foxglove, from what they publish. Pure: a status
//! or an event in, Foxglove messages out; no clock, no socket.
//!
//! A Stinger is drawn in the tunnel's cross-section (x across, y up; z along the tunnel, the
//! body at its `station_m`): the body, the three legs from their hips to their tips
//! (`stinger_proto::kinematics::forward` over the status' joints, with the body's own frame
//! level: no attitude sensor), each loaded tip's contact with its friction cone and an arrow of
//! the leg's force, the drill and its hole, and the phase as a label. A deployment robot is a
//! box at its station, with a line to the Stinger it grips. The tunnel's section is in no robot's
//! status: it is drawn, and the body placed in it, when the recording holds the Stinger's
//! [`SectionOutline`] (`{ns}/stinger/{id}/section`); without it the body stands at the section's
//! origin and the loaded tips show where the rock is.

use std::collections::HashMap;

use stinger_fleet::deployer::DeployerStatus;
use stinger_proto::kinematics::{forward, BodyPose};
use stinger_proto::wire::{EventBody, EventMessage, StatusReport};
use stinger_proto::{Leg, RobotSpec};

use crate::file::ChannelSchema;
use crate::foxglove::{
    ArrowPrimitive, Color, FrameTransform, LinePrimitive, Log, Pose, Quaternion, SceneEntity,
    SceneUpdate, SolidPrimitive, TextPrimitive, Time, Vector3,
};
use crate::section::SectionOutline;
use crate::topics::{MessageKind, Topic};

/// The friction coefficient the cones are drawn with: the simulator's default rock's
/// (`stinger_sim::RockSpec`), since no status says the rock's.
pub const DRAWN_FRICTION_MU: f64 = 0.6;
/// A leg force above this is a contact, newtons.
pub const CONTACT_FORCE_N: f64 = 1.0;
/// Force arrows: metres per newton.
pub const ARROW_M_PER_N: f64 = 0.001;
pub use crate::foxglove::WORLD_FRAME;

/// One Foxglove message to write: its topic, schema and JSON.
#[derive(Debug, Clone)]
pub struct SceneOut {
    /// The topic relative to the namespace (`stinger/{id}/scene`).
    pub topic: String,
    /// Its Foxglove schema.
    pub schema: ChannelSchema,
    /// The message.
    pub message: serde_json::Value,
}

fn schema_of<T: schemars::JsonSchema>(name: &str) -> ChannelSchema {
    ChannelSchema {
        name: name.to_string(),
        schema: Some(std::sync::Arc::new(schemars::schema_for!(T).to_value())),
    }
}

/// The schema of `foxglove.SceneUpdate`.
pub fn scene_schema() -> ChannelSchema {
    schema_of::<SceneUpdate>("foxglove.SceneUpdate")
}
/// The schema of `foxglove.FrameTransform`.
pub fn transform_schema() -> ChannelSchema {
    schema_of::<FrameTransform>("foxglove.FrameTransform")
}
/// The schema of `foxglove.Log`.
pub fn log_schema() -> ChannelSchema {
    schema_of::<Log>("foxglove.Log")
}

fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

fn line(points: Vec<Vector3>, kind: u8, thickness: f64, color: Color) -> LinePrimitive {
    LinePrimitive {
        kind,
        pose: Pose::at(0.0, 0.0, 0.0),
        thickness,
        scale_invariant: false,
        points,
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

fn p(x: f64, y: f64) -> Vector3 {
    Vector3 { x, y, z: 0.0 }
}

/// Turns robots' messages into their scene; keeps the schemas made once.
pub struct SceneBuilder {
    spec: RobotSpec,
    scene: ChannelSchema,
    transform: ChannelSchema,
    log: ChannelSchema,
    /// Each Stinger's station, for its holder's grip line.
    stations: HashMap<String, f64>,
    /// Each Stinger's section, where one was recorded.
    sections: HashMap<String, SectionOutline>,
}

impl Default for SceneBuilder {
    fn default() -> Self {
        Self {
            spec: RobotSpec::default(),
            scene: scene_schema(),
            transform: transform_schema(),
            log: log_schema(),
            stations: HashMap::new(),
            sections: HashMap::new(),
        }
    }
}

impl SceneBuilder {
    /// Whether messages of `kind` make scene messages (the others need not be decoded for it).
    pub fn reads(kind: MessageKind) -> bool {
        matches!(
            kind,
            MessageKind::StingerStatus
                | MessageKind::StingerEvents
                | MessageKind::DeployerStatus
                | MessageKind::RobotEvents
                | MessageKind::Section
        )
    }

    /// The scene messages a robot's message makes (none for most).
    pub fn take(
        &mut self,
        topic: &Topic,
        value: &serde_json::Value,
        time_ns: u64,
    ) -> Vec<SceneOut> {
        let Some((role, id)) = &topic.robot else {
            return Vec::new();
        };
        let base = topic
            .relative
            .rsplit_once('/')
            .map_or(String::new(), |(b, _)| b.to_string());
        // Scene topics are relative to the namespace, beside the robot's own keys.
        let full = |leaf: &str| format!("{base}/{leaf}");
        let t = Time::from_ns(time_ns);
        match topic.kind {
            MessageKind::StingerStatus => {
                match serde_json::from_value::<StatusReport>(value.clone()) {
                    Ok(s) => {
                        let station = s.station_m.unwrap_or(0.0);
                        self.stations.insert(id.clone(), station);
                        // The section places the body across the tunnel; the status says
                        // where along it the robot is now.
                        let tf = match self.sections.get(id) {
                            Some(section) => {
                                let mut tf = section.body_transform(id, t);
                                tf.translation.z = s.station_m.unwrap_or(section.station_m);
                                tf
                            }
                            None => body_transform(id, station, t),
                        };
                        vec![
                            self.out(&full("tf"), &self.transform, tf),
                            self.out(&full("scene"), &self.scene, self.stinger_scene(id, &s, t)),
                        ]
                    }
                    Err(_) => Vec::new(),
                }
            }
            MessageKind::StingerEvents => {
                match serde_json::from_value::<EventMessage>(value.clone()) {
                    Ok(e) => vec![self.out(&full("log"), &self.log, event_log(&base, &e, t))],
                    Err(_) => Vec::new(),
                }
            }
            MessageKind::Section => match serde_json::from_value::<SectionOutline>(value.clone()) {
                Ok(section) if section.is_drawable() => {
                    let out = vec![
                        self.out(&full("tf"), &self.transform, section.body_transform(id, t)),
                        self.out(&full("wall"), &self.scene, section.scene(id, t)),
                    ];
                    self.sections.insert(id.clone(), section);
                    out
                }
                _ => Vec::new(),
            },
            MessageKind::DeployerStatus => {
                match serde_json::from_value::<DeployerStatus>(value.clone()) {
                    Ok(d) => {
                        vec![self.out(&full("scene"), &self.scene, self.deployer_scene(&d, t))]
                    }
                    Err(_) => Vec::new(),
                }
            }
            MessageKind::RobotEvents if role != "stinger" => {
                let text = value
                    .get("text")
                    .and_then(|v| v.as_str())
                    .unwrap_or_default();
                let log = Log {
                    timestamp: t,
                    level: 2,
                    message: text.to_string(),
                    name: base.clone(),
                    file: String::new(),
                    line: 0,
                };
                vec![self.out(&full("log"), &self.log, log)]
            }
            _ => Vec::new(),
        }
    }

    fn out<T: serde::Serialize>(&self, topic: &str, schema: &ChannelSchema, msg: T) -> SceneOut {
        SceneOut {
            topic: topic.to_string(),
            schema: schema.clone(),
            message: serde_json::to_value(msg).unwrap_or_default(),
        }
    }

    /// A Stinger's scene in its body frame (`{id}/body`).
    pub fn stinger_scene(&self, id: &str, s: &StatusReport, t: Time) -> SceneUpdate {
        let frame = format!("{id}/body");
        let mut e = SceneEntity::new(id, &frame, t);
        let level = BodyPose::default();
        let fk = forward(
            &self.spec,
            &level,
            s.joints.side_angle_rad,
            s.joints.leg_length_m,
        );
        e.cubes.push(SolidPrimitive {
            pose: Pose::at(0.0, 0.0, 0.0),
            size: Vector3 {
                x: 0.30,
                y: 0.20,
                z: 0.25,
            },
            color: rgba(0.55, 0.55, 0.6, 0.9),
        });
        for leg in Leg::ALL {
            let i = leg.index();
            let (hip, tip) = (fk.hips[i], fk.tips[i]);
            let force = s.forces.leg_force_n[i];
            let loaded = force > CONTACT_FORCE_N;
            let colour = if loaded {
                rgba(0.9, 0.5, 0.1, 1.0)
            } else {
                rgba(0.3, 0.6, 0.9, 1.0)
            };
            e.lines.push(line(
                vec![p(hip.x, hip.y), p(tip.x, tip.y)],
                0,
                0.03,
                colour,
            ));
            if !loaded {
                continue;
            }
            e.spheres.push(SolidPrimitive {
                pose: Pose::at(tip.x, tip.y, 0.0),
                size: Vector3 {
                    x: 0.05,
                    y: 0.05,
                    z: 0.05,
                },
                color: rgba(0.9, 0.1, 0.1, 1.0),
            });
            // The cone opens from the tip back along the leg (the rock's reaction on it).
            let axis = (hip - tip).normalize();
            let half = DRAWN_FRICTION_MU.atan();
            let side = |a: f64| {
                let (sn, cs) = a.sin_cos();
                let d = rotate(axis.x, axis.y, sn, cs);
                p(tip.x + d.0 * 0.25, tip.y + d.1 * 0.25)
            };
            e.lines.push(line(
                vec![side(half), p(tip.x, tip.y), side(-half)],
                0,
                0.01,
                rgba(0.2, 0.8, 0.2, 0.8),
            ));
            let length = (force * ARROW_M_PER_N).clamp(0.02, 1.0);
            e.arrows.push(ArrowPrimitive {
                pose: Pose {
                    position: p(tip.x, tip.y),
                    orientation: Quaternion::x_towards(axis.x, axis.y),
                },
                shaft_length: length,
                shaft_diameter: 0.015,
                head_length: 0.04,
                head_diameter: 0.04,
                color: rgba(0.9, 0.9, 0.1, 1.0),
            });
        }
        self.drill(&mut e, s);
        e.texts.push(TextPrimitive {
            pose: Pose::at(0.0, 0.35, 0.0),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: rgba(1.0, 1.0, 1.0, 1.0),
            text: format!("{id}: {}", phase_name(s)),
        });
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![e],
        }
    }

    /// The drill along the body's up axis, and the hole drilled beyond its reach.
    fn drill(&self, e: &mut SceneEntity, s: &StatusReport) {
        let base = self.spec.drill.base_reach_m;
        let tip = base + s.joints.drill_extension_m;
        let (sn, cs) = s.joints.drill_align_rad.sin_cos();
        let at = |r: f64| p(-sn * r, cs * r);
        let colour = if s.drill_spinning {
            rgba(1.0, 0.2, 0.2, 1.0)
        } else {
            rgba(0.8, 0.8, 0.8, 1.0)
        };
        e.lines.push(line(vec![at(0.1), at(tip)], 0, 0.02, colour));
        if s.drill_depth_m > 0.0 {
            let mouth = tip - s.drill_depth_m.min(tip);
            e.lines.push(line(
                vec![at(mouth), at(tip)],
                0,
                0.04,
                rgba(0.1, 0.1, 0.1, 1.0),
            ));
        }
    }

    /// A deployment robot at its station (frame `tunnel`), a line to the Stinger it grips.
    pub fn deployer_scene(&self, d: &DeployerStatus, t: Time) -> SceneUpdate {
        let mut e = SceneEntity::new(&d.robot_id, WORLD_FRAME, t);
        e.cubes.push(SolidPrimitive {
            pose: Pose::at(0.0, -0.6, d.station_m),
            size: Vector3 {
                x: 0.8,
                y: 0.4,
                z: 1.2,
            },
            color: rgba(0.2, 0.4, 0.8, 0.7),
        });
        if let Some(h) = &d.holding {
            let at = self
                .stations
                .get(&h.stinger)
                .copied()
                .unwrap_or(h.station_m);
            let strength = h.load_fraction.clamp(0.0, 1.0);
            e.lines.push(LinePrimitive {
                pose: Pose::at(0.0, 0.0, 0.0),
                ..line(
                    vec![
                        Vector3 {
                            x: 0.0,
                            y: -0.4,
                            z: d.station_m,
                        },
                        Vector3 {
                            x: 0.0,
                            y: 0.0,
                            z: at,
                        },
                    ],
                    0,
                    0.02 + 0.04 * strength,
                    rgba(0.2, 0.9, 0.9, 1.0),
                )
            });
        }
        e.texts.push(TextPrimitive {
            pose: Pose::at(0.0, -0.2, d.station_m),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: rgba(1.0, 1.0, 1.0, 1.0),
            text: format!("{}: {}", d.robot_id, d.state),
        });
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![e],
        }
    }
}

/// Rotates the unit vector `(x, y)` by the angle of sine `sn` and cosine `cs`.
fn rotate(x: f64, y: f64, sn: f64, cs: f64) -> (f64, f64) {
    (cs * x - sn * y, sn * x + cs * y)
}

fn phase_name(s: &StatusReport) -> String {
    serde_json::to_value(s.phase)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// Where a Stinger's body is in the tunnel: at its station along the tunnel's axis.
pub fn body_transform(id: &str, station_m: f64, t: Time) -> FrameTransform {
    FrameTransform {
        timestamp: t,
        parent_frame_id: WORLD_FRAME.to_string(),
        child_frame_id: format!("{id}/body"),
        translation: Vector3 {
            x: 0.0,
            y: 0.0,
            z: station_m,
        },
        rotation: Quaternion::IDENTITY,
    }
}

/// A Stinger's event as a log line: faults are errors, halts warnings, the rest information.
pub fn event_log(name: &str, e: &EventMessage, t: Time) -> Log {
    let kind = serde_json::to_value(&e.event)
        .ok()
        .and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(str::to_string))
        .unwrap_or_default();
    let level = match (&e.event, kind.as_str()) {
        (_, "fault") => 4,
        (_, "safety_halt" | "holder_lost" | "holder_stale" | "holder_refused") => 3,
        (EventBody::Agent(_), _) | (EventBody::Controller(_), _) => 2,
    };
    Log {
        timestamp: t,
        level,
        message: format!("#{} {}", e.seq, e.text),
        name: name.to_string(),
        file: String::new(),
        line: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stinger_proto::mission::Phase;
    use stinger_proto::wire::{Forces, Joints, LinkHealth};

    fn status(leg_force_n: [f64; 3], depth_m: f64) -> StatusReport {
        StatusReport {
            wire_version: 1,
            robot_id: "s1".into(),
            seq: 1,
            time_s: 10.0,
            phase: Phase::Braced,
            phase_since_s: 9.0,
            goal: None,
            joints: Joints {
                leg_length_m: [0.5, 0.6, 0.6],
                side_angle_rad: [1.2, 1.2],
                drill_align_rad: 0.0,
                drill_extension_m: 0.05,
            },
            forces: Forces {
                leg_force_n,
                bit_force_n: 0.0,
            },
            drill_depth_m: depth_m,
            drill_spinning: depth_m > 0.0,
            faults: vec![],
            fault_text: vec![],
            link: LinkHealth::default(),
            consumables: None,
            holder: None,
            station_m: Some(61.0),
            needs: vec![],
            zone_stop: None,
        }
    }

    #[test]
    fn a_braced_robot_shows_its_contacts_cones_and_forces() {
        let b = SceneBuilder::default();
        let scene = b.stinger_scene("s1", &status([280.0, 140.0, 140.0], 0.02), Time::default());
        let e = &scene.entities[0];
        assert_eq!(e.frame_id, "s1/body");
        assert_eq!(e.spheres.len(), 3, "a contact per loaded tip");
        assert_eq!(e.arrows.len(), 3, "a force arrow per loaded tip");
        // Three legs, three cones, the drill and its hole.
        assert_eq!(e.lines.len(), 8);
        // The central leg points down from its hip by its length.
        let central = &e.lines[0].points;
        assert!(
            (central[0].y - central[1].y - 0.5).abs() < 1e-9,
            "{central:?}"
        );
        // The arrows are longer for the larger force.
        assert!(e.arrows[0].shaft_length > e.arrows[1].shaft_length);
        assert!(e.texts[0].text.contains("braced"), "{}", e.texts[0].text);
    }

    #[test]
    fn a_free_robot_has_no_contacts_and_no_hole() {
        let b = SceneBuilder::default();
        let scene = b.stinger_scene("s1", &status([0.0, 0.0, 0.0], 0.0), Time::default());
        let e = &scene.entities[0];
        assert!(e.spheres.is_empty() && e.arrows.is_empty());
        assert_eq!(e.lines.len(), 4, "three legs and the drill");
    }

    #[test]
    fn a_status_makes_a_scene_and_a_transform_at_its_station() {
        let mut b = SceneBuilder::default();
        let topic = Topic::of("fleet", "fleet/stinger/s1/status").unwrap();
        let value = serde_json::to_value(status([0.0; 3], 0.0)).unwrap();
        let out = b.take(&topic, &value, 1_500_000_000_250_000_000);
        let topics: Vec<&str> = out.iter().map(|o| o.topic.as_str()).collect();
        assert_eq!(topics, ["stinger/s1/tf", "stinger/s1/scene"]);
        assert_eq!(out[0].schema.name, "foxglove.FrameTransform");
        assert_eq!(out[0].message["translation"]["z"], 61.0);
        assert_eq!(out[0].message["timestamp"]["nsec"], 250_000_000);
        // A message that is not a status makes nothing, and says nothing wrong.
        assert!(b.take(&topic, &serde_json::json!({"x": 1}), 0).is_empty());
    }

    #[test]
    fn a_recorded_section_is_drawn_and_places_the_body_in_it() {
        let mut b = SceneBuilder::default();
        let section = SectionOutline {
            name: "box".into(),
            station_m: 61.0,
            outline_m: vec![[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
            body_x_m: 0.2,
            body_y_m: -0.1,
            body_yaw_rad: 0.0,
        };
        let key = Topic::of("fleet", "fleet/stinger/s1/section").unwrap();
        assert_eq!(key.kind, MessageKind::Section);
        let out = b.take(&key, &serde_json::to_value(&section).unwrap(), 0);
        let topics: Vec<&str> = out.iter().map(|o| o.topic.as_str()).collect();
        assert_eq!(topics, ["stinger/s1/tf", "stinger/s1/wall"]);
        assert_eq!(
            out[1].message["entities"][0]["lines"][0]["points"][3]["x"],
            -1.0
        );
        // The status after it keeps the body where the section placed it.
        let status_key = Topic::of("fleet", "fleet/stinger/s1/status").unwrap();
        let value = serde_json::to_value(status([0.0; 3], 0.0)).unwrap();
        let out = b.take(&status_key, &value, 0);
        assert_eq!(out[0].message["translation"]["x"], 0.2);
        assert_eq!(out[0].message["translation"]["y"], -0.1);
        // An outline that cannot be drawn is not, and leaves the body where it was.
        let mut bad = section.clone();
        bad.outline_m.truncate(1);
        assert!(b
            .take(&key, &serde_json::to_value(&bad).unwrap(), 0)
            .is_empty());
    }
}
