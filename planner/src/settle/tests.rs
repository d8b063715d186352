//! The compliant brace's model against what it must show.

use super::*;

/// The paper's Y in a 1.4 m x 1.55 m rectangle: central tip on the floor, side tips on the
/// roof at `side` above horizontal, the body `y` above the floor.
fn y_brace(side: f64, y: f64) -> [TipGeometry; 3] {
    let up = Vec2::new(0.0, 1.0);
    let reach = (1.55 - y) / side.sin();
    let dirs = [
        Vec2::new(0.0, -1.0),
        Vec2::new(-side.cos(), side.sin()),
        Vec2::new(side.cos(), side.sin()),
    ];
    [
        TipGeometry {
            tip_rel_m: Vec2::new(0.0, -y),
            dir: dirs[0],
            normal: up,
        },
        TipGeometry {
            tip_rel_m: dirs[1] * reach,
            dir: dirs[1],
            normal: -up,
        },
        TipGeometry {
            tip_rel_m: dirs[2] * reach,
            dir: dirs[2],
            normal: -up,
        },
    ]
}

fn model(tips: [TipGeometry; 3], c: &BraceCompliance, weight: Vec2) -> SettleModel {
    SettleModel::new(
        tips,
        2.0e5,
        c,
        weight,
        Vec2::new(0.0, 1.0),
        Vec2::zeros(),
        [1.3, 1.3],
    )
    .expect("a brace")
}

#[test]
fn the_hard_brace_stops_each_leg_at_its_threshold_and_the_hand_over_balances_the_weight() {
    let c = BraceCompliance::default();
    let weight = Vec2::new(-30.0, -294.0);
    let m = model(y_brace(1.3, 0.8), &c, weight);
    let (states, handed) = m.hand_over().expect("braces");
    let hard = states[0].tips.map(|t| t.axial_n);
    // Every leg reached the threshold; the last to stop sits at it, the others were
    // pushed on by their partners.
    assert!(
        hard.iter().all(|&f| f >= c.hard_threshold_n - 1e-6),
        "{hard:?}"
    );
    assert!(
        hard.iter().any(|&f| (f - c.hard_threshold_n).abs() < 1e-6),
        "{hard:?}"
    );
    // Nobody holds the body after the hand-over: the tips' forces carry the weight.
    let done = states.last().expect("handed over");
    assert_eq!(done.state, SettleState::HandedOver);
    let mut net = weight;
    for (t, g) in done.tips.iter().zip(&m.tips) {
        net += g.normal * t.normal_n + perp(g.normal) * t.tangential_n;
    }
    assert!(net.norm() < 1e-6, "{net:?}");
    // No leg left a tenth under the threshold.
    let floor = HANDOVER_REBRACE_FRACTION * c.hard_threshold_n;
    assert!(
        handed.preload_n.iter().all(|&f| f >= floor - 1e-6),
        "{handed:?}"
    );
}

#[test]
fn a_stiffer_stick_spring_loads_the_roof_tips_along_the_rock_and_a_landing_adds_its_share() {
    let tips = y_brace(1.3, 0.8);
    let share_at = |k_t: f64, landing: f64| {
        let c = BraceCompliance {
            rock_tangential_stiffness_n_per_m: k_t,
            ..BraceCompliance::default()
        };
        let m = model(tips, &c, Vec2::zeros()).with_landing(landing);
        let (states, _) = m.hand_over().expect("braces");
        share(&states[0].tips[Leg::Left.index()])
    };
    let (soft, stiff) = (share_at(2.0e4, 0.0), share_at(1.0e5, 0.0));
    // Pushed along its axis a roof tip 15 deg off the normal carries k_t / k_n tan 15 deg at
    // least; a stiffer stick spring takes more of the push along the rock.
    assert!(soft > 0.0 && stiff > soft + 0.05, "{soft} {stiff}");
    assert!(share_at(1.0e5, 12.0) > stiff + 0.05);
}

#[test]
fn the_thrust_held_in_its_band_keeps_each_side_leg_within_it() {
    let c = BraceCompliance::default();
    let m = model(y_brace(1.3, 0.8), &c, Vec2::new(0.0, -294.0));
    let (_, handed) = m.hand_over().expect("braces");
    let states = m.drilling(&handed, 500.0, 50.0, 0.1).expect("drills");
    let pre = handed.preload_n;
    let low = states[1].tips.map(|t| t.axial_n);
    let high = states[2].tips.map(|t| t.axial_n);
    for i in [Leg::Left.index(), Leg::Right.index()] {
        assert!((low[i] - 0.9 * pre[i]).abs() < 1.0, "{low:?} {pre:?}");
        assert!((high[i] - pre[i]).abs() < 1.0, "{high:?} {pre:?}");
    }
    // The central leg takes the thrust.
    assert!(high[0] > pre[0] + 400.0, "{high:?}");
}
