//! The search's screens, cheap and close to exact, that choose which candidates get the full
//! check (`evaluate`): the central leg and the drill along lines of the body's up axis (exact
//! windows of positions per line), both side legs by an angular sweep from each hip (every
//! sampled side angle from one pass over the edges), and the statics of a concurrent brace as
//! interval tests. None of them decides a plan; `evaluate` does.

use stinger_proto::{BodyPose, Leg, Side, Vec2};

use crate::candidate::Limits;
use crate::reach::ArmRegion;
use crate::request::{DrillTarget, HoldRegion, PlanRequest};
use crate::section::Section;

fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Where each of `n` parallel lines crosses the polygon's edges: line `j` is the points
/// `s_j * across + u * up` with `s_j = s0 + j * ds`, its crossings `(u, edge)` sorted by `u`.
/// Each edge adds its crossing to the lines its span covers (the even-odd rule's half-open
/// test, so consecutive crossings bound the inside), one pass over the edges for all lines.
pub(crate) fn line_crossings(
    section: &Section,
    across: Vec2,
    up: Vec2,
    s0: f64,
    ds: f64,
    n: usize,
) -> Vec<Vec<(f64, usize)>> {
    let pts = section.points();
    let m = pts.len();
    let mut out: Vec<Vec<(f64, usize)>> = vec![Vec::new(); n];
    for e in 0..m {
        let (a, b) = (pts[e], pts[(e + 1) % m]);
        let (sa, sb) = (a.dot(&across), b.dot(&across));
        if (sb - sa).abs() < 1e-15 {
            continue;
        }
        let (ua, ub) = (a.dot(&up), b.dot(&up));
        let (lo, hi) = (sa.min(sb), sa.max(sb));
        let (j0, j1) = if n == 1 || ds <= 0.0 {
            (0, 0)
        } else {
            let j0 = ((lo - s0) / ds).ceil().max(0.0);
            let j1 = ((hi - s0) / ds).floor().min((n - 1) as f64);
            if j1 < j0 {
                continue;
            }
            (j0 as usize, j1 as usize)
        };
        for (j, line) in out.iter_mut().enumerate().take(j1 + 1).skip(j0) {
            let sj = s0 + ds * j as f64;
            if (sa <= sj) != (sb <= sj) {
                let t = (sj - sa) / (sb - sa);
                line.push((ua + t * (ub - ua), e));
            }
        }
    }
    for line in &mut out {
        line.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// The interval of `u` where `p0 + u * d` lies in `[lo, hi]` along one axis component.
fn slab(p: f64, d: f64, lo: f64, hi: f64) -> (f64, f64) {
    if d.abs() < 1e-12 {
        if (lo..=hi).contains(&p) {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            (1.0, -1.0)
        }
    } else {
        let (a, b) = ((lo - p) / d, (hi - p) / d);
        (a.min(b), a.max(b))
    }
}

/// The highest point, as `t` along the line `s * across + t * up`, of rock within `clear` of
/// that line and below `t_max`: a drill on the line from a hip at `t` passes no such rock on its
/// way to the face only if the hip is above it. A bound no stricter than `evaluate`'s
/// `DrillLineNearRock` (with `t_max` at most where that check stops short of the face).
pub(crate) fn drill_line_floor(
    section: &Section,
    across: Vec2,
    up: Vec2,
    s: f64,
    clear: f64,
    t_max: f64,
) -> Option<f64> {
    let n = section.points().len();
    let mut top: Option<f64> = None;
    for e in 0..n {
        let (a, b) = section.edge(e);
        let (la, lb) = (a.dot(&across) - s, b.dot(&across) - s);
        let (ta, tb) = (a.dot(&up), b.dot(&up));
        // The part of the edge (a + (b - a) * k, k in [0, 1]) inside the band and below t_max.
        let (b0, b1) = slab(la, lb - la, -clear, clear);
        let (c0, c1) = slab(ta, tb - ta, f64::NEG_INFINITY, t_max);
        let (k0, k1) = (b0.max(c0).max(0.0), b1.min(c1).min(1.0));
        if k0 > k1 {
            continue;
        }
        let t = (ta + (tb - ta) * k0).max(ta + (tb - ta) * k1);
        top = Some(top.map_or(t, |x: f64| x.max(t)));
    }
    top
}

/// The interval of `u` for which the body point `p0 + u * d` can be held (box and arm).
pub(crate) fn hold_interval(
    hold: &HoldRegion,
    arm: Option<&ArmRegion>,
    p0: Vec2,
    d: Vec2,
) -> Option<(f64, f64)> {
    let (ax, bx) = slab(p0.x, d.x, hold.x_m[0], hold.x_m[1]);
    let (ay, by) = slab(p0.y, d.y, hold.y_m[0], hold.y_m[1]);
    let (mut lo, mut hi) = (ax.max(ay), bx.min(by));
    if let Some(r) = arm {
        // The capsule is convex: its chord is the hull of the chords of its two discs and of
        // the strip between them.
        let (mut clo, mut chi) = (f64::INFINITY, f64::NEG_INFINITY);
        for c in [r.a, r.b] {
            let w = p0 - c;
            let (bq, cq) = (w.dot(&d), w.norm_squared() - r.radius_m.powi(2));
            let disc = bq * bq - cq;
            if disc >= 0.0 {
                clo = clo.min(-bq - disc.sqrt());
                chi = chi.max(-bq + disc.sqrt());
            }
        }
        let ab = r.b - r.a;
        if ab.norm() > 1e-9 {
            let t = ab.normalize();
            let nrm = Vec2::new(-t.y, t.x);
            let (a1, b1) = slab((p0 - r.a).dot(&t), d.dot(&t), 0.0, ab.norm());
            let (a2, b2) = slab((p0 - r.a).dot(&nrm), d.dot(&nrm), -r.radius_m, r.radius_m);
            let (slo, shi) = (a1.max(a2), b1.min(b2));
            if slo <= shi {
                clo = clo.min(slo);
                chi = chi.max(shi);
            }
        }
        lo = lo.max(clo);
        hi = hi.min(chi);
    }
    (lo <= hi).then_some((lo, hi))
}

/// A body pose that passed the central leg's and the drill's screen, with its score there.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PoseOption {
    pub pose: BodyPose,
    pub score: f64,
}

/// Grid spacing of one search level (coarsest first).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Level {
    pub yaw_stride: usize,
    pub s_stride: usize,
    pub u_step_m: f64,
}

fn level_of(j: usize, n: usize, strides: [usize; 3]) -> usize {
    if j + 1 == n {
        return 0;
    }
    strides
        .iter()
        .position(|&k| j.is_multiple_of(k))
        .unwrap_or(2)
}

/// Every pose of the line grid (yaw step `yaw_step`, line spacing `s_step`) whose central leg
/// and drill pass, with its level in `levels` (a pose is in the coarsest level both its yaw
/// and its line belong to); of level `only` alone when given.
pub(crate) fn pose_options(
    req: &PlanRequest,
    lim: &Limits,
    arm: Option<&ArmRegion>,
    yaw_step: f64,
    s_step: f64,
    levels: &[Level; 3],
    only: Option<usize>,
) -> Vec<PoseOption> {
    let h = &req.hold;
    let off = req.spec.hip_offsets_m.of(Leg::Central);
    let n_yaw = ((h.yaw_rad[1] - h.yaw_rad[0]) / yaw_step).ceil() as usize + 1;
    let strides = [levels[0].yaw_stride, levels[1].yaw_stride, 1];
    let s_strides = [levels[0].s_stride, levels[1].s_stride, 1];
    let mut out = Vec::new();
    for jy in 0..n_yaw {
        let yaw = if n_yaw == 1 {
            0.5 * (h.yaw_rad[0] + h.yaw_rad[1])
        } else {
            h.yaw_rad[0] + (h.yaw_rad[1] - h.yaw_rad[0]) * jy as f64 / (n_yaw - 1) as f64
        };
        let frame = BodyPose {
            x_m: 0.0,
            y_m: 0.0,
            yaw_rad: yaw,
        };
        let up = frame.up();
        let across = frame.rotate(Vec2::new(1.0, 0.0));
        // The hip line's offset s across the up axis, over the box's corners.
        let corners = [
            Vec2::new(h.x_m[0], h.y_m[0]),
            Vec2::new(h.x_m[1], h.y_m[0]),
            Vec2::new(h.x_m[0], h.y_m[1]),
            Vec2::new(h.x_m[1], h.y_m[1]),
        ];
        let s_of = |p: Vec2| p.dot(&across) + off.x;
        let s0 = corners.iter().map(|&p| s_of(p)).fold(f64::MAX, f64::min);
        let s1 = corners.iter().map(|&p| s_of(p)).fold(f64::MIN, f64::max);
        let n_s = ((s1 - s0) / s_step).ceil() as usize + 1;
        let ly = level_of(jy, n_yaw, strides);
        if only.is_some_and(|l| l < ly) {
            continue;
        }
        let (s_first, ds) = if n_s == 1 {
            (0.5 * (s0 + s1), 0.0)
        } else {
            (s0, (s1 - s0) / (n_s - 1) as f64)
        };
        let lines = line_crossings(&req.section, across, up, s_first, ds, n_s);
        for (js, crossings) in lines.iter().enumerate() {
            let s = s_first + ds * js as f64;
            let level = ly.max(level_of(js, n_s, s_strides));
            if only.is_some_and(|l| l != level) {
                continue;
            }
            // Hip at s * across + u * up; the body point is the hip less its offset.
            let hip0 = across * s;
            let body0 = hip0 - frame.rotate(off);
            let Some((hlo, hhi)) = hold_interval(h, arm, body0, up) else {
                continue;
            };
            let line = HipLine {
                yaw,
                up,
                across,
                s,
                body0,
                hold: (hlo, hhi),
            };
            for w in crossings.chunks_exact(2) {
                span_options(
                    req,
                    lim,
                    &line,
                    (w[0], w[1]),
                    levels[level].u_step_m,
                    &mut out,
                );
            }
        }
    }
    out
}

/// One hip line of the grid: a yaw, the offset `s` across the up axis, the body point where the
/// hip is at `s * across`, and the interval of the up coordinate the hold allows.
struct HipLine {
    yaw: f64,
    up: Vec2,
    across: Vec2,
    s: f64,
    body0: Vec2,
    hold: (f64, f64),
}

/// The poses along one span of a hip line inside the section (`(u, edge)` where the line enters
/// the rock below and meets it above), `u_step` apart, whose central leg and drill pass.
fn span_options(
    req: &PlanRequest,
    lim: &Limits,
    line: &HipLine,
    ((u_lo, e_lo), (u_hi, e_hi)): ((f64, usize), (f64, usize)),
    u_step: f64,
    out: &mut Vec<PoseOption>,
) {
    let d = &req.spec.drill;
    let usable = d.stroke_m - req.margins.reach_m;
    let up_axis = matches!(req.drill, DrillTarget::UpAxis);
    let up = line.up;
    if u_hi - u_lo < 1e-9 {
        return;
    }
    let cone = |e: usize, push: Vec2| {
        push.dot(&req.section.inward_normal(e))
            .clamp(-1.0, 1.0)
            .acos()
    };
    let central_off = cone(e_lo, up);
    if central_off > lim.cone_use {
        return;
    }
    let mut lo = u_lo + lim.lmin_use;
    let mut hi = u_lo + lim.lmax_use;
    let drill_off = cone(e_hi, -up);
    if up_axis {
        if drill_off > lim.cone_use.max(0.0) {
            return;
        }
        lo = lo.max(u_hi - d.base_reach_m - usable + req.depth_m);
        hi = hi.min(u_hi - d.base_reach_m - 1e-4);
    }
    lo = lo.max(line.hold.0);
    hi = hi.min(line.hold.1);
    // The drill unit passes no rock but its face: the hip above any rock near the line short
    // of the face (twice the clearance short: the most `evaluate` stops short for a face inside
    // the cone). Last, as it looks at every edge.
    let clear = req.margins.drill_clearance_m;
    if up_axis && clear > 0.0 && lo <= hi {
        let t_max = u_hi - 2.0 * clear;
        if let Some(t) = drill_line_floor(&req.section, line.across, up, line.s, clear, t_max) {
            lo = lo.max(t);
        }
    }
    if lo > hi {
        return;
    }
    let mid = 0.5 * (lo + hi);
    let k = ((hi - lo) / (2.0 * u_step)).floor() as i64;
    for i in -k..=k {
        let u = mid + i as f64 * u_step;
        let pos = line.body0 + up * u;
        let pose = BodyPose {
            x_m: pos.x,
            y_m: pos.y,
            yaw_rad: line.yaw,
        };
        let length = u - u_lo;
        let half = 0.5 * (lim.lmax - lim.lmin);
        let stroke = (length - lim.lmin).min(lim.lmax - length) / half;
        let mut score = stroke.min((lim.cone - central_off) / lim.cone.max(1e-3));
        if up_axis {
            let gap = u_hi - u - d.base_reach_m;
            score = score.min((d.stroke_m - gap - req.depth_m) / d.stroke_m);
        }
        out.push(PoseOption { pose, score });
    }
}

/// The first rock along each of `k` rays from `hip` at world angles `theta0 + i * step`,
/// from one pass over the edges: `(distance, edge)` per ray.
pub(crate) fn sweep(
    section: &Section,
    hip: Vec2,
    theta0: f64,
    step: f64,
    k: usize,
    max_m: f64,
) -> Vec<Option<(f64, usize)>> {
    use std::f64::consts::{PI, TAU};
    let mut out: Vec<Option<(f64, usize)>> = vec![None; k];
    let dirs: Vec<Vec2> = (0..k)
        .map(|i| {
            let t = theta0 + step * i as f64;
            Vec2::new(t.cos(), t.sin())
        })
        .collect();
    let pts = section.points();
    let n = pts.len();
    let span = step * (k.max(1) - 1) as f64;
    // Each vertex's bearing from the hip, once (it ends one edge and starts the next).
    let bearing: Vec<f64> = pts
        .iter()
        .map(|&p| {
            let v = p - hip;
            v.y.atan2(v.x)
        })
        .collect();
    for e in 0..n {
        let (a, b) = (pts[e], pts[(e + 1) % n]);
        let aa = bearing[e];
        let mut delta = bearing[(e + 1) % n] - aa;
        if delta > PI {
            delta -= TAU;
        } else if delta < -PI {
            delta += TAU;
        }
        let start = if delta >= 0.0 { aa } else { aa + delta };
        let width = delta.abs();
        let rel = (start - theta0).rem_euclid(TAU);
        for base in [rel, rel - TAU] {
            let i0 = ((base - 1e-9) / step).ceil().max(0.0);
            let i1 = ((base + width + 1e-9) / step)
                .floor()
                .min(span / step + 0.5);
            if i1 < i0 {
                continue;
            }
            for i in (i0 as usize)..=(i1 as usize).min(k - 1) {
                let dir = dirs[i];
                let ed = b - a;
                let den = cross(dir, ed);
                if den.abs() < 1e-15 {
                    continue;
                }
                let w = a - hip;
                let t = cross(w, ed) / den;
                let s = cross(w, dir) / den;
                if t > 1e-9
                    && t <= max_m
                    && (-1e-9..=1.0 + 1e-9).contains(&s)
                    && out[i].is_none_or(|(bt, _)| t < bt)
                {
                    out[i] = Some((t, e));
                }
            }
        }
    }
    out
}

/// One side angle that passed the side screen.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SideOption {
    pub angle: f64,
    pub score: f64,
}

/// The side angles of one side at one pose whose leg meets the rock within its stroke, inside
/// its cone, within the joint's range, and swings open clear of the rock; thinned to at most
/// `keep` spread over each run of passing angles (both ends, the best, and between).
pub(crate) fn side_options(
    req: &PlanRequest,
    lim: &Limits,
    pose: &BodyPose,
    side: Side,
    n_angles: usize,
    keep: usize,
) -> Vec<SideOption> {
    let k = n_angles.max(2);
    let step = (lim.amax - lim.amin) / (k - 1) as f64;
    let hip = pose.to_world(req.spec.hip_offsets_m.of(side.leg()));
    // World angle of side angle a: yaw + a on the right, yaw + pi - a on the left; the sweep
    // runs counter-clockwise, so the left's samples come in reverse.
    let (theta0, flip) = match side {
        Side::Right => (pose.yaw_rad + lim.amin, false),
        Side::Left => (pose.yaw_rad + std::f64::consts::PI - lim.amax, true),
    };
    let hits = sweep(&req.section, hip, theta0, step, k, 4.0 * lim.lmax);
    let need = lim.lmin + req.margins.swing_clearance_m;
    let jm = req.margins.joint_rad;
    let half_stroke = 0.5 * (lim.lmax - lim.lmin);
    let half_joint = 0.5 * (lim.amax - lim.amin);
    let mut clear = true;
    let mut ok: Vec<(usize, f64)> = Vec::new();
    for j in 0..k {
        let i = if flip { k - 1 - j } else { j };
        let a = lim.amin + step * j as f64;
        let Some((dist, edge)) = hits[i] else {
            clear = false;
            continue;
        };
        if dist < need {
            clear = false;
        }
        if !clear || a < lim.amin + jm || a > lim.amax - jm {
            continue;
        }
        if dist < lim.lmin_use || dist > lim.lmax_use {
            continue;
        }
        let t = theta0 + step * i as f64;
        let push = -Vec2::new(t.cos(), t.sin());
        let off = push
            .dot(&req.section.inward_normal(edge))
            .clamp(-1.0, 1.0)
            .acos();
        if off > lim.cone_use {
            continue;
        }
        let stroke = (dist - lim.lmin).min(lim.lmax - dist) / half_stroke;
        let joint = (a - lim.amin).min(lim.amax - a) / half_joint;
        let cone = (lim.cone - off) / lim.cone.max(1e-3);
        ok.push((j, stroke.min(joint).min(cone)));
    }
    thin(&ok, keep, lim.amin, step)
}

fn thin(ok: &[(usize, f64)], keep: usize, amin: f64, step: f64) -> Vec<SideOption> {
    if ok.is_empty() {
        return Vec::new();
    }
    let stride = ok.len().div_ceil(keep.max(1)).max(1);
    let mut picked: Vec<usize> = Vec::new();
    let mut run_start = 0;
    for i in 0..ok.len() {
        let run_ends = i + 1 == ok.len() || ok[i + 1].0 != ok[i].0 + 1;
        if (i - run_start) % stride == 0 || run_ends {
            picked.push(i);
        }
        if run_ends {
            let best = (run_start..=i)
                .max_by(|&a, &b| ok[a].1.total_cmp(&ok[b].1))
                .unwrap_or(i);
            picked.push(best);
            run_start = i + 1;
        }
    }
    picked.sort_unstable();
    picked.dedup();
    picked
        .into_iter()
        .map(|i| SideOption {
            angle: amin + step * ok[i].0 as f64,
            score: ok[i].1,
        })
        .collect()
}

/// With the hips at the body point the legs' pushes meet there, their balance under `load` is
/// a one-parameter family (a null vector of the 2 x 3 push matrix), and whether a member keeps
/// every leg within `[least, limit]` is an interval test: exact for such a brace. `None` when
/// it does not apply (collinear side legs).
pub(crate) fn balances(pushes: [Vec2; 3], load: Vec2, least: [f64; 3], limit: f64) -> Option<bool> {
    let [uc, ul, ur] = pushes;
    let det = cross(ul, ur);
    if det.abs() < 1e-6 {
        return None;
    }
    // Particular solution with no central force, plus t times the null vector.
    let p = [0.0, cross(-load, ur) / det, cross(ul, -load) / det];
    let k = [det, cross(ur, uc), cross(uc, ul)];
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..3 {
        let (a, b) = ((least[i] - p[i]), (limit - p[i]));
        if k[i].abs() < 1e-12 {
            if a > 0.0 || b < 0.0 {
                return Some(false);
            }
            continue;
        }
        let (t0, t1) = if k[i] > 0.0 {
            (a / k[i], b / k[i])
        } else {
            (b / k[i], a / k[i])
        };
        lo = lo.max(t0);
        hi = hi.min(t1);
    }
    Some(lo <= hi + 1e-9)
}
