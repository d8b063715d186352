//! The search's screen of the compliant brace (statics (5)) ahead of the full check: the
//! hand-over's and the drilling's tip friction at the planned contacts alone, from the three
//! leg rays. The full check (`evaluate`) judges these same tips first (its `variants` start
//! with them) from the same rays, before the faces aside, the ledge rays and the LPs; so a
//! candidate this refuses, the full check refuses too, and the search's plans do not change.

use stinger_proto::{Leg, Vec2};

use super::{check, tips_of};
use crate::evaluate::{drill_axis, leg_contact, leg_ray, Candidate, Limits};
use crate::statics::Brace;
use crate::PlanRequest;

/// False when the full check would refuse `c`: a leg's contact fails on its own (stroke, cone,
/// no rock) or the compliant brace at the planned contacts lets a tip slip or lift in the
/// hand-over or while drilling at the thrust asked. True says nothing: the full check decides.
pub(crate) fn planned_contacts_hold(req: &PlanRequest, lim: &Limits, c: &Candidate) -> bool {
    let mut failures = Vec::new();
    let mut dirs = [Vec2::zeros(); 3];
    let mut contacts = Vec::with_capacity(3);
    for leg in Leg::ALL {
        let (hip, dir) = leg_ray(req, c, leg);
        dirs[leg.index()] = dir;
        let hit = req.section.ray(hip, dir, lim.ray_reach());
        match leg_contact(lim, leg, hit, dir, &mut failures) {
            Some((_, contact)) => contacts.push(contact),
            // No rock: `evaluate` refuses a candidate with fewer than three contacts.
            None => return false,
        }
    }
    // Any geometric failure is a refusal in `evaluate` too.
    let [cc, cl, cr] = contacts.as_slice() else {
        return false;
    };
    if !failures.is_empty() {
        return false;
    }
    let hips_rel = Leg::ALL.map(|l| c.pose.rotate(req.spec.hip_offsets_m.of(l)));
    // The same brace `evaluate` builds: its drill line's axis is `drill_axis` whenever the
    // line exists (and without one it refuses the candidate anyway).
    let brace = Brace {
        leg_dirs: dirs,
        hips_rel_m: hips_rel,
        drill_axis: drill_axis(req, c),
        drill_origin_rel_m: hips_rel[Leg::Central.index()],
        weight_n: lim.weight,
    };
    let tips = [tips_of(c, dirs, &[*cc, *cl, *cr])];
    check(req, &tips, &brace, c.side_angles_rad).is_ok_and(|k| k.fails_at(req.thrust_n).is_none())
}

#[cfg(test)]
mod tests {
    use stinger_proto::{RobotSpec, Side};

    use super::*;
    use crate::evaluate::{evaluate, Evaluation};
    use crate::outcome::Reason;
    use crate::screen::{pose_options, side_options, Level};
    use crate::sections::{generate, Family};
    use crate::Section;

    /// Candidates as the search makes them (the coarse level's poses, side angles from the
    /// sweep), in the sections whose plans were slowest: every one the screen refuses, the full
    /// check refuses, and the screen catches most of what statics (5) refuses.
    #[test]
    fn refuses_only_what_the_full_check_refuses() {
        let levels = [4, 2, 1].map(|k| Level {
            yaw_stride: k,
            s_stride: k,
            u_step_m: 0.0125 * k as f64,
        });
        let (mut feasible, mut tip_load, mut refused, mut caught) = (0, 0, 0, 0);
        let cases = [
            (Family::Rough, 5),
            (Family::Spiky, 0),
            (Family::Sloped, 4),
            (Family::Asymmetric, 1),
        ];
        for (family, seed) in cases {
            let section = Section::new(&generate(family, seed)).expect("a valid section");
            let req = PlanRequest::new(RobotSpec::default(), section);
            let lim = Limits::of(&req);
            let poses = pose_options(
                &req,
                &lim,
                lim.arm.as_ref(),
                1f64.to_radians(),
                0.0125,
                &levels,
                Some(0),
            );
            for p in poses.iter().step_by((poses.len() / 60).max(1)) {
                let [left, right] = Side::ALL.map(|s| side_options(&req, &lim, &p.pose, s, 91, 4));
                for l in &left {
                    for r in &right {
                        let c = Candidate {
                            pose: p.pose,
                            side_angles_rad: [l.angle, r.angle],
                        };
                        let full = evaluate(&req, &lim, &c);
                        let is_tip_load = matches!(
                            &full,
                            Evaluation::Infeasible { failures, geometric: false }
                                if matches!(failures.last().map(|f| &f.reason), Some(Reason::TipLoad { .. }))
                        );
                        let passes = planned_contacts_hold(&req, &lim, &c);
                        if matches!(full, Evaluation::Feasible(_)) {
                            feasible += 1;
                            assert!(passes, "{family:?}-{seed}: refused a brace at {c:?}");
                        }
                        tip_load += usize::from(is_tip_load);
                        refused += usize::from(!passes);
                        caught += usize::from(is_tip_load && !passes);
                    }
                }
            }
        }
        println!(
            "{feasible} feasible; statics (5) refused {tip_load}, the screen {refused} \
             ({caught} of statics (5)'s)"
        );
        assert!(
            feasible > 0,
            "no feasible candidate: the test proves nothing"
        );
        // It caught 16,631 of 17,955 when written: the faces aside (the other variants) refuse
        // the rest.
        assert!(
            4 * caught >= 3 * tip_load && tip_load > 0,
            "the screen caught {caught} of statics (5)'s {tip_load} refusals"
        );
    }
}
