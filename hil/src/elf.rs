//! Finding and building the firmware: `make -C firmware` with avr-gcc, the toolchain checks, and
//! the rule for tests that need them (skip with the reason on a person's machine, fail in CI).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace's `firmware/` directory.
pub fn firmware_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(|p| p.join("firmware"))
        .unwrap_or_else(|| PathBuf::from("firmware"))
}

/// Where `make -C firmware` puts the ELF.
pub fn elf_path() -> PathBuf {
    firmware_dir().join("build/stinger.elf")
}

/// Why the firmware cannot run here, if it cannot: no simavr in this build, or no avr-gcc.
pub fn unavailable() -> Option<String> {
    if !crate::board::HAS_SIMAVR {
        return Some(
            "stinger-hil was built without simavr (apt-get install simavr libsimavr-dev libelf-dev)"
                .into(),
        );
    }
    let gcc = Command::new("avr-gcc").arg("--version").output();
    if !gcc.is_ok_and(|o| o.status.success()) {
        return Some(
            "avr-gcc is not installed (apt-get install gcc-avr binutils-avr avr-libc)".into(),
        );
    }
    None
}

/// Where `make -C firmware build/stinger-hang.elf` puts the watchdog test build.
pub fn hang_elf_path() -> PathBuf {
    firmware_dir().join("build/stinger-hang.elf")
}

/// Builds the firmware if its ELF is missing or older than its sources (make decides); returns
/// the ELF's path.
pub fn build() -> anyhow::Result<PathBuf> {
    make("build/stinger.elf")?;
    Ok(elf_path())
}

/// Builds the watchdog test build (the firmware with its hang hook, never flashed).
pub fn build_hang() -> anyhow::Result<PathBuf> {
    make("build/stinger-hang.elf")?;
    Ok(hang_elf_path())
}

fn make(target: &str) -> anyhow::Result<()> {
    if let Some(why) = unavailable() {
        anyhow::bail!("cannot build the firmware: {why}");
    }
    let dir = firmware_dir();
    let out = Command::new("make")
        .arg("-C")
        .arg(&dir)
        .arg(target)
        .output()
        .map_err(|e| anyhow::anyhow!("cannot run make -C {}: {e}", dir.display()))?;
    if !out.status.success() {
        anyhow::bail!(
            "make -C {} failed:\n{}{}",
            dir.display(),
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    Ok(())
}

/// For tests: the built ELF, or `None` after printing why it cannot run here. Under CI (env `CI`
/// set) a missing toolchain is a failure, not a skip.
pub fn for_test() -> Option<PathBuf> {
    // Built once per test process: tests run in parallel and make must not race itself.
    static BUILT: std::sync::OnceLock<Result<PathBuf, String>> = std::sync::OnceLock::new();
    test_build(&BUILT, build)
}

/// For tests: the watchdog test build, as [`for_test`].
pub fn hang_for_test() -> Option<PathBuf> {
    static BUILT: std::sync::OnceLock<Result<PathBuf, String>> = std::sync::OnceLock::new();
    test_build(&BUILT, build_hang)
}

fn test_build(
    built: &std::sync::OnceLock<Result<PathBuf, String>>,
    build: fn() -> anyhow::Result<PathBuf>,
) -> Option<PathBuf> {
    let reason = match built.get_or_init(|| build().map_err(|e| e.to_string())) {
        Ok(p) => return Some(p.clone()),
        Err(e) => e.clone(),
    };
    if std::env::var_os("CI").is_some() {
        panic!("CI is set, so the firmware tests must run: {reason}");
    }
    eprintln!("skipping: {reason}");
    None
}
