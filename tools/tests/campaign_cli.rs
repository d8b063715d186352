//! `stingerctl campaign` and `stingerctl fleet` where they must stop before any robot moves: a
//! bad campaign file, an unknown site, robot programs that are not built. Each ends with exit
//! code 2 and a message naming what is wrong; `--help` explains the commands.

use std::path::{Path, PathBuf};
use std::process::Command;

const CTL: &str = env!("CARGO_BIN_EXE_stingerctl");

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fleet/campaigns/koutzi-sample.toml")
}

fn run(args: &[&str]) -> (i32, String) {
    let out = Command::new(CTL).args(args).output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code().unwrap_or(-1), text)
}

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stingerctl-campaign-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn help_explains_the_campaign_and_the_fleet() {
    let (code, text) = run(&["campaign", "--help"]);
    assert_eq!(code, 0, "{text}");
    for word in ["--file", "--json", "--svg", "skipped", "Exit code 0"] {
        assert!(text.contains(word), "campaign --help lacks {word}: {text}");
    }
    let (code, text) = run(&["fleet", "--help"]);
    assert_eq!(code, 0, "{text}");
    for word in ["--time-scale", "--bin-dir", "liveliness", "SIGINT"] {
        assert!(text.contains(word), "fleet --help lacks {word}: {text}");
    }
}

#[test]
fn a_bad_campaign_file_is_refused_naming_the_field() {
    let mine = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fleet/mines/koutzi-sample.toml");
    let mine = mine.display().to_string();
    for (body, words) in [
        (
            format!("mine = {mine:?}\nsites = [\"x999\"]\n[robots]\nstingers = [\"s1\"]\ndeployers = [\"d1\"]\n"),
            "sites = x999",
        ),
        (
            format!("mine = {mine:?}\nspeed = 3\n[robots]\nstingers = [\"s1\"]\ndeployers = [\"d1\"]\n"),
            "speed",
        ),
        (
            "mine = \"no-such-mine.toml\"\n[robots]\nstingers = [\"s1\"]\ndeployers = [\"d1\"]\n".to_string(),
            "no-such-mine.toml",
        ),
    ] {
        let file = write("bad.toml", &body);
        for cmd in ["campaign", "fleet"] {
            let mut args = vec![cmd, "--file", file.to_str().unwrap()];
            if cmd == "campaign" {
                args.push("--no-scouting");
            }
            let (code, text) = run(&args);
            assert_eq!(code, 2, "{cmd} {body}: {text}");
            assert!(text.contains(words), "{cmd}: {text} lacks {words}");
        }
    }
}

#[test]
fn fleet_names_the_missing_programs_and_how_to_build_them() {
    let empty = std::env::temp_dir().join(format!("stingerctl-no-bins-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let (code, text) = run(&[
        "fleet",
        "--file",
        sample().to_str().unwrap(),
        "--bin-dir",
        empty.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("stinger-agent") && text.contains("cargo build"),
        "{text}"
    );
    let (code, text) = run(&[
        "fleet",
        "--file",
        sample().to_str().unwrap(),
        "--time-scale",
        "0",
    ]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("--time-scale"), "{text}");
}
