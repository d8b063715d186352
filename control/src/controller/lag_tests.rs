//! Initial bracing on lagging force readings (a serial robot's 80 Hz load cells): the toy
//! plant's forces reach the controller as an 80 Hz sample, in frames every 5 ms, 4 ms late.
//! Declared as a sensor trait, the lag makes touched legs ease into the contact band in paced
//! steps; undeclared, the legs stop late and press well past it.

use stinger_proto::mission::{BraceArgs, Command, Phase};
use stinger_proto::{SensorFrame, Setpoints};

use super::tests::{controller, Toy, DT};
use super::{Controller, Input};
use crate::backend::SensorTraits;

/// The toy behind a lagging link: (sample period, frame period, transport delay) in steps.
const SAMPLE_STEPS: usize = 12;
const FRAME_STEPS: usize = 5;
const DELAY_STEPS: usize = 4;

/// Braces the toy over the lagging link; returns the true leg forces when initial bracing ends.
fn brace_on_lagging_readings(c: &mut Controller) -> [f64; 3] {
    let mut toy = Toy::new();
    c.command(0.0, Command::Brace(BraceArgs::default()))
        .expect("brace accepted");
    let mut sp = Setpoints::STOP;
    let mut history: Vec<SensorFrame> = Vec::new();
    let mut sampled = [0.0; 3];
    for k in 0..(60.0 / DT) as usize {
        let truth = toy.step(&sp);
        if k % SAMPLE_STEPS == 0 {
            sampled = truth.leg_force_n;
        }
        let mut late = truth;
        late.leg_force_n = sampled;
        history.push(late);
        let input = if k % FRAME_STEPS == 0 && k >= DELAY_STEPS {
            Input::Frame(&history[k - DELAY_STEPS])
        } else {
            Input::NoFrame
        };
        let before = c.phase();
        sp = c.step(truth.time_s, input);
        if before == Phase::InitialBracing && c.phase() != Phase::InitialBracing {
            return truth.leg_force_n;
        }
    }
    panic!("initial bracing never ended: {:?}", c.phase());
}

#[test]
fn lagging_readings_declared_keep_every_leg_in_the_contact_band() {
    let mut c = controller();
    c.take_sensor_traits(&SensorTraits {
        force_lag_s: (SAMPLE_STEPS + FRAME_STEPS + DELAY_STEPS) as f64 * DT,
        ..SensorTraits::default()
    });
    let forces = brace_on_lagging_readings(&mut c);
    let threshold = c.config.contact_threshold_n;
    assert!(
        forces
            .iter()
            .all(|f| (threshold * 0.9..=threshold * 1.1).contains(f)),
        "true forces {forces:.2?} N, contact threshold {threshold} N"
    );
}

#[test]
fn lagging_readings_undeclared_press_past_the_band() {
    let mut c = controller();
    let forces = brace_on_lagging_readings(&mut c);
    let threshold = c.config.contact_threshold_n;
    assert!(
        forces.iter().any(|f| *f > threshold * 1.1),
        "the lag alone must overshoot for this check to mean anything: {forces:.2?} N"
    );
}
