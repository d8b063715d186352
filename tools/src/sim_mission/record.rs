//! `sim-mission --mcap F`: the headless mission written as a recording, with the channels a
//! recorded `stingerctl mission` holds (namespace `fleet`, Stinger `s1`): telemetry at the
//! agent's rate, the status at its rate, every event, the robot's scene, and its section (which
//! no live status carries). Messages are stamped with mission time from the wall clock at the
//! start, so `stingerctl replay` plays the run at its simulated pace.

use std::path::Path;

use anyhow::Result;
use stinger_control::controller::Logged;
use stinger_control::report::{event_message, status_report};
use stinger_control::runner::{MissionReport, Runner, StepView};
use stinger_control::Backend;
use stinger_proto::wire::{LinkHealth, TelemetrySample};
use stinger_proto::SensorFrame;
use stinger_record::{RecordSummary, RecordingWriter};
use stinger_sim::Scenario;

/// The robot's id in the file: the one `stingerctl mission` starts.
pub const ROBOT_ID: &str = "s1";
/// The namespace of the file's keys: the fleet's default.
pub const NAMESPACE: &str = "fleet";
/// Steps between telemetry samples: as the agent publishes by default (a sample per 250 Hz
/// wall-clock tick of its 1 kHz loop), so the two files compare sample for sample.
pub const TELEMETRY_EVERY_STEPS: u64 = 4;
/// Steps between status reports: the agent's default 10 Hz at 1 kHz.
pub const STATUS_EVERY_STEPS: u64 = 100;

/// A headless mission being written.
struct MissionRecording {
    writer: RecordingWriter,
    start_ns: u64,
    events_written: usize,
    status_seq: u64,
    frame: SensorFrame,
}

impl MissionRecording {
    fn create(path: &Path, scenario: &Scenario, start_ns: u64) -> Result<Self> {
        let mut writer = RecordingWriter::create(path, NAMESPACE, true)?;
        let section = crate::record_cmd::section_of(scenario);
        writer.write_relative(&key("section"), &section, start_ns)?;
        Ok(Self {
            writer,
            start_ns,
            events_written: 0,
            status_seq: 0,
            frame: SensorFrame::default(),
        })
    }

    fn at(&self, time_s: f64) -> u64 {
        self.start_ns + (time_s.max(0.0) * 1e9).round() as u64
    }

    /// After a step: its events, then the telemetry sample and status due at it.
    fn after_step<B: Backend>(&mut self, runner: &Runner<B>) -> Result<()> {
        let phase = runner.controller().phase();
        let events = runner.events();
        for e in &events[self.events_written.min(events.len())..] {
            let message = event_message(Logged::Controller(*e), phase, &self.frame);
            self.writer
                .write_relative(&key("events"), &message, self.at(e.time_s))?;
        }
        self.events_written = events.len();
        let step = runner.steps();
        let t = self.at(runner.time_s());
        if step.is_multiple_of(TELEMETRY_EVERY_STEPS) {
            let sample = TelemetrySample {
                step,
                phase,
                frame: self.frame,
            };
            self.writer.write_relative(&key("telemetry"), &sample, t)?;
        }
        if step.is_multiple_of(STATUS_EVERY_STEPS) {
            self.status_seq += 1;
            let link = LinkHealth {
                backend: "sim".into(),
                connected: true,
                steps: step,
                ..LinkHealth::default()
            };
            let status = status_report(
                ROBOT_ID,
                self.status_seq,
                &runner.controller().status(),
                &self.frame,
                link,
            );
            self.writer.write_relative(&key("status"), &status, t)?;
        }
        Ok(())
    }
}

fn key(leaf: &str) -> String {
    format!("stinger/{ROBOT_ID}/{leaf}")
}

/// Runs `runner` to its end, writing the mission into `path` as it goes; the mission's report
/// (the same as an unrecorded run's: observing changes nothing) and what the file holds.
pub fn run_recorded<B: Backend>(
    mut runner: Runner<B>,
    path: &Path,
    scenario: &Scenario,
) -> Result<(MissionReport, RecordSummary)> {
    let start_ns = stinger_record::listen::now_ns();
    let mut recording = MissionRecording::create(path, scenario, start_ns)?;
    loop {
        let mut newest = None;
        let ended = runner
            .step_with(&mut |view: &StepView<'_>| newest = view.frame.copied())
            .is_some();
        if let Some(frame) = newest {
            recording.frame = frame;
        }
        recording.after_step(&runner)?;
        if ended {
            break;
        }
    }
    let summary = recording.writer.finish()?;
    Ok((runner.into_report(), summary))
}
