//! [`SectionOutline`]: the tunnel's cross-section where a Stinger stands, and the body's place in
//! it, for the robot's scene. No robot's status carries its section, so a program that knows it
//! writes it under `{ns}/stinger/{id}/section`: a headless mission (`stingerctl sim-mission`),
//! `stingerctl mission` (the scenario it starts the agent with). Pure.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::foxglove::{
    Color, FrameTransform, LinePrimitive, Pose, Quaternion, SceneEntity, SceneUpdate, Time,
    Vector3, WORLD_FRAME,
};

/// The most points an outline may have (a shipped Koutzi section has about 200).
pub const MAX_OUTLINE_POINTS: usize = 4096;

/// A Stinger's section and its body's placement in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SectionOutline {
    /// The section's name (a scenario's, a Koutzi section's).
    pub name: String,
    /// Where the section stands along the tunnel, metres.
    pub station_m: f64,
    /// The wall: a closed polygon in the section's plane (x across, y up), metres.
    pub outline_m: Vec<[f64; 2]>,
    /// The body point's place in the section, x across, metres.
    pub body_x_m: f64,
    /// The body point's place in the section, y up, metres.
    pub body_y_m: f64,
    /// The body's up axis from the section's +y, counter-clockwise, radians.
    pub body_yaw_rad: f64,
}

impl SectionOutline {
    /// Whether it can be drawn: 3 to [`MAX_OUTLINE_POINTS`] points, every number finite.
    pub fn is_drawable(&self) -> bool {
        (3..=MAX_OUTLINE_POINTS).contains(&self.outline_m.len())
            && self.outline_m.iter().flatten().all(|v| v.is_finite())
            && [
                self.station_m,
                self.body_x_m,
                self.body_y_m,
                self.body_yaw_rad,
            ]
            .iter()
            .all(|v| v.is_finite())
    }

    /// The wall as a line loop in the tunnel's frame, at the section's station.
    pub fn scene(&self, id: &str, t: Time) -> SceneUpdate {
        let mut e = SceneEntity::new(&format!("{id}/section"), WORLD_FRAME, t);
        let z = self.station_m;
        e.lines.push(LinePrimitive {
            // LINE_LOOP: the last point joins the first.
            kind: 1,
            pose: Pose::at(0.0, 0.0, 0.0),
            thickness: 0.02,
            scale_invariant: false,
            points: self
                .outline_m
                .iter()
                .map(|[x, y]| Vector3 { x: *x, y: *y, z })
                .collect(),
            color: Color {
                r: 0.65,
                g: 0.55,
                b: 0.45,
                a: 1.0,
            },
            colors: Vec::new(),
            indices: Vec::new(),
        });
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![e],
        }
    }

    /// Where the body is in the tunnel: at its place in the section, turned by its yaw.
    pub fn body_transform(&self, id: &str, t: Time) -> FrameTransform {
        let half = self.body_yaw_rad / 2.0;
        FrameTransform {
            timestamp: t,
            parent_frame_id: WORLD_FRAME.to_string(),
            child_frame_id: format!("{id}/body"),
            translation: Vector3 {
                x: self.body_x_m,
                y: self.body_y_m,
                z: self.station_m,
            },
            rotation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: half.sin(),
                w: half.cos(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> SectionOutline {
        SectionOutline {
            name: "square".into(),
            station_m: 12.0,
            outline_m: vec![[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
            body_x_m: 0.1,
            body_y_m: -0.2,
            body_yaw_rad: std::f64::consts::FRAC_PI_2,
        }
    }

    #[test]
    fn the_wall_is_a_closed_loop_at_the_station_and_the_body_stands_in_it() {
        let s = square();
        let t = Time::from_ns(5);
        let scene = s.scene("s1", t);
        let wall = &scene.entities[0].lines[0];
        assert_eq!(wall.kind, 1);
        assert_eq!(wall.points.len(), 4);
        assert!(wall.points.iter().all(|p| p.z == 12.0));
        assert_eq!((wall.points[2].x, wall.points[2].y), (1.0, 1.0));
        let tf = s.body_transform("s1", t);
        assert_eq!(tf.child_frame_id, "s1/body");
        assert_eq!(
            (tf.translation.x, tf.translation.y, tf.translation.z),
            (0.1, -0.2, 12.0)
        );
        // A quarter turn about the tunnel's axis.
        assert!((tf.rotation.z - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
    }

    #[test]
    fn an_outline_that_cannot_be_drawn_is_told_apart() {
        assert!(square().is_drawable());
        let mut two = square();
        two.outline_m.truncate(2);
        assert!(!two.is_drawable());
        let mut nan = square();
        nan.outline_m[1][0] = f64::NAN;
        assert!(!nan.is_drawable());
        let mut far = square();
        far.body_yaw_rad = f64::INFINITY;
        assert!(!far.is_drawable());
    }
}
