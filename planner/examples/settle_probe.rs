//! The compliant brace's states (statics (5)) of a section's plan, before and after the check:
//! `cargo run -p stinger-plan --example settle_probe -- TooNarrow 2 [wrist_deg]` or `-- koutzi
//! x+061.0`. "Before" plans with a near-frictionless stick spring (the check then passes every
//! tip, as the planner was) and re-judges that plan on the request's rock.

use stinger_plan::sections::{generate, Family};
use stinger_plan::settle::{of_plan, share, states};
use stinger_plan::{plan, PlanOutcome, PlanRequest, Section};
use stinger_proto::RobotSpec;

fn section(args: &[String]) -> Section {
    if args[1] == "rect" {
        let (w, h): (f64, f64) = (
            args[2].parse().expect("width"),
            args[3].parse().expect("height"),
        );
        let pts = [[-w / 2.0, 0.0], [w / 2.0, 0.0], [w / 2.0, h], [-w / 2.0, h]];
        return Section::from_pairs(&pts).expect("polygon");
    }
    if args[1] == "koutzi" {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../sim-backend/data/koutzi-sections.json"
        );
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).expect("sections")).expect("json");
        let want = format!("koutzi-{}", args[2]);
        let s = json["sections"]
            .as_array()
            .expect("sections")
            .iter()
            .find(|s| s["name"] == want.as_str())
            .expect("that section");
        let pts: Vec<[f64; 2]> = serde_json::from_value(s["points_m"].clone()).expect("points");
        return Section::from_pairs(&pts).expect("polygon");
    }
    let family = Family::ALL
        .into_iter()
        .find(|f| format!("{f:?}") == args[1])
        .expect("a family");
    Section::new(&generate(family, args[2].parse().expect("a seed"))).expect("polygon")
}

fn show(label: &str, req: &PlanRequest, p: &stinger_plan::Plan) {
    println!(
        "{label}: pose ({:.3}, {:.3}) yaw {:.2} deg, sides {:.1}/{:.1} deg, capacity {:.0} N, \
         LP preload {:.0}/{:.0}/{:.0} N, off-normal {:.1}/{:.1}/{:.1} deg",
        p.pose.x_m,
        p.pose.y_m,
        p.pose.yaw_rad.to_degrees(),
        p.side_angles_rad[0].to_degrees(),
        p.side_angles_rad[1].to_degrees(),
        p.thrust_capacity_n,
        p.preload_n[0],
        p.preload_n[1],
        p.preload_n[2],
        p.contacts[0].off_normal_rad.to_degrees(),
        p.contacts[1].off_normal_rad.to_degrees(),
        p.contacts[2].off_normal_rad.to_degrees(),
    );
    for (i, c) in p.contacts.iter().enumerate() {
        println!(
            "  contact {i}: point ({:.4}, {:.4}) normal ({:.3}, {:.3})",
            c.point_m[0], c.point_m[1], c.normal[0], c.normal[1]
        );
    }
    let (tips, brace) = of_plan(req, p);
    let thrust = 0.9 * p.thrust_capacity_n;
    for s in states(req, tips, &brace, p.side_angles_rad, thrust).unwrap_or_default() {
        let t = s.tips;
        println!(
            "  {:<32} axial {:>4.0}/{:>4.0}/{:>4.0} N  normal {:>4.0}/{:>4.0}/{:>4.0} N  share {:.3}/{:.3}/{:.3}",
            format!("{} ({thrust:.0} N)", s.state),
            t[0].axial_n, t[1].axial_n, t[2].axial_n,
            t[0].normal_n, t[1].normal_n, t[2].normal_n,
            share(&t[0]), share(&t[1]), share(&t[2]),
        );
    }
}

/// Each judged tip geometry's handed-over shares.
fn variants(req: &PlanRequest, p: &stinger_plan::Plan) {
    let (tips, brace) = of_plan(req, p);
    let c = stinger_plan::evaluate::Candidate {
        pose: p.pose,
        side_angles_rad: p.side_angles_rad,
    };
    for v in stinger_plan::settle::variants(req, &c, tips, 5.0) {
        let s = states(req, v, &brace, p.side_angles_rad, 0.9 * p.thrust_capacity_n);
        let worst = s.iter().flatten().fold([0.0f64; 3], |w, s| {
            std::array::from_fn(|i| w[i].max(share(&s.tips[i])))
        });
        let at = |i: usize| {
            format!(
                "({:.3}, {:.3}) n ({:.3}, {:.3})",
                v[i].tip_rel_m.x + p.pose.x_m,
                v[i].tip_rel_m.y + p.pose.y_m,
                v[i].normal.x,
                v[i].normal.y
            )
        };
        println!(
            "  variant L {} R {}: worst share {:.3}/{:.3}/{:.3}",
            at(1),
            at(2),
            worst[0],
            worst[1],
            worst[2]
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut req = PlanRequest::new(RobotSpec::default(), section(&args));
    // `PROBE_DEPTH_M=0.01`: the hole control/tests/settle_property.rs plans for.
    if let Some(d) = std::env::var("PROBE_DEPTH_M")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        req.depth_m = d;
    }
    if args[1] == "rect" {
        // The paper's rectangle, as planner/tests/koutzi.rs plans it: gravity along the tunnel.
        req.gravity_mps2 = stinger_proto::Vec2::zeros();
    } else if let Some(w) = args.get(3) {
        req.margins.wrist_yaw_rad = w.parse::<f64>().expect("degrees").to_radians();
        let arm = req.arm.expect("the default arm");
        req.set_arm(arm);
    }
    // `PROBE_CAND=x,y,yaw_deg,left_deg,right_deg`: that candidate's evaluation and states.
    if let Ok(c) = std::env::var("PROBE_CAND") {
        let v: Vec<f64> = c.split(',').map(|x| x.parse().expect("a number")).collect();
        let cand = stinger_plan::evaluate::Candidate {
            pose: stinger_proto::BodyPose {
                x_m: v[0],
                y_m: v[1],
                yaw_rad: v[2].to_radians(),
            },
            side_angles_rad: [v[3].to_radians(), v[4].to_radians()],
        };
        let lim = stinger_plan::evaluate::Limits::of(&req);
        match stinger_plan::evaluate::evaluate(&req, &lim, &cand) {
            stinger_plan::evaluate::Evaluation::Feasible(p) => show("candidate", &req, &p),
            stinger_plan::evaluate::Evaluation::Infeasible { failures, .. } => {
                for f in failures {
                    println!("candidate fails: {}", f.reason);
                }
                let mut soft = req.clone();
                soft.compliance.rock_tangential_stiffness_n_per_m = 1.0e2;
                soft.margins.tip_friction_fraction = 1.0;
                if let stinger_plan::evaluate::Evaluation::Feasible(p) =
                    stinger_plan::evaluate::evaluate(
                        &soft,
                        &stinger_plan::evaluate::Limits::of(&soft),
                        &cand,
                    )
                {
                    show("candidate (states)", &req, &p);
                }
            }
        }
        return;
    }
    let mut soft = req.clone();
    soft.compliance.rock_tangential_stiffness_n_per_m = 1.0e2;
    soft.margins.tip_friction_fraction = 1.0;
    match plan(&soft) {
        Ok(PlanOutcome::Feasible(f)) => show("before", &req, &f.plan),
        other => println!("before: {other:?}"),
    }
    match plan(&req) {
        Ok(PlanOutcome::Feasible(f)) => {
            show("after", &req, &f.plan);
            variants(&req, &f.plan);
            println!("  friction used {:?}", f.plan.margins.tip_friction_used);
        }
        Ok(PlanOutcome::Infeasible(i)) => println!("after: refused: {}", i.message),
        Err(e) => println!("after: {e}"),
    }
}
