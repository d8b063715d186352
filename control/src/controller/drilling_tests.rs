//! Drilling on the toy plant: a side leg running down towards the contact threshold stops the
//! bit before it gets there, the feed backs off, and the hole goes on once the side holds again.

use stinger_proto::mission::{BraceArgs, Command, DrillArgs, Phase};
use stinger_proto::Setpoints;

use super::tests::{controller, Toy, DT};
use super::Input;

#[test]
fn a_side_leg_running_low_stops_the_bit_before_it_leaves_the_rock_and_the_hole_goes_on() {
    let mut c = controller();
    let mut toy = Toy::new();
    c.command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap();
    let mut sp = Setpoints::STOP;
    while c.phase() != Phase::Braced && toy.t < 60.0 {
        let frame = toy.step(&sp);
        sp = c.step(frame.time_s, Input::Frame(&frame));
    }
    assert_eq!(c.phase(), Phase::Braced);
    c.command(
        toy.t,
        Command::Drill(DrillArgs {
            depth_m: 0.02,
            thrust_n: 400.0,
            align_rad: None,
        }),
    )
    .unwrap();
    let pause_n = 2.0 * c.config().contact_threshold_n;
    let mut cutting_since = None;
    let mut paused_at_depth = None;
    let mut spun_low = false;
    let mut depth_after_pause = 0.0;
    while toy.t < 400.0 && c.phase() != Phase::Braced {
        let frame = toy.step(&sp);
        sp = c.step(frame.time_s, Input::Frame(&frame));
        // The bit may turn on the next step only if every leg reads above the pause level now.
        if sp.drill_spin && frame.leg_force_n.iter().any(|&f| f < pause_n) {
            spun_low = true;
        }
        if c.phase() == Phase::Drilling && frame.drill.depth_m > 1e-3 {
            cutting_since.get_or_insert(toy.t);
        }
        // Once cutting, the left leg's rock recedes at 5 mm/s (200 N/s on the toy's 40 kN/m leg,
        // slower than a slip, faster than its re-brace follows) until the bit stops.
        if cutting_since.is_some_and(|t0| toy.t - t0 >= 0.2) && paused_at_depth.is_none() {
            toy.wall_m[1] += 5e-3 * DT;
        }
        if !sp.drill_spin && c.phase() == Phase::Drilling && cutting_since.is_some() {
            paused_at_depth.get_or_insert(frame.drill.depth_m);
        }
        if let Some(d) = paused_at_depth {
            depth_after_pause = frame.drill.depth_m - d;
        }
    }
    assert!(paused_at_depth.is_some(), "the bit never stopped");
    assert!(!spun_low, "the bit turned with a leg under {pause_n} N");
    assert!(
        c.drill.shown_cap_n.is_some(),
        "the thrust the brace showed is remembered"
    );
    assert!(
        depth_after_pause > 5e-3,
        "the hole went on: {depth_after_pause}"
    );
    assert_eq!(
        c.phase(),
        Phase::Braced,
        "the hole was drilled and the drill retracted"
    );
}
