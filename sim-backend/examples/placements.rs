//! Prints every built-in scenario's name and placement (to write `scenarios/*.toml`).
use stinger_sim::Scenario;

fn main() {
    for n in Scenario::builtin_names() {
        match Scenario::builtin(n) {
            Ok(s) => println!(
                "{n} {} {} {}",
                s.placement.x_m, s.placement.y_m, s.placement.yaw_rad
            ),
            Err(e) => println!("{n} ERROR {e}"),
        }
    }
}
