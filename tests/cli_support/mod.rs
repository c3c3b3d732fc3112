//! Running the `hybrid-robot` binary from the integration tests.

#![allow(dead_code)]

use assert_cmd::Command;
use std::path::{Path, PathBuf};

/// What one run of the binary gave.
pub struct Ran {
    /// Exit code (`None` if killed by a signal).
    pub code: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

/// Runs `hybrid-robot ARGS` in `dir`.
pub fn hybrid_robot_in(dir: &Path, args: &[&str]) -> Ran {
    let out = Command::cargo_bin("hybrid-robot")
        .unwrap()
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    Ran {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Runs `hybrid-robot ARGS` in the crate's directory.
pub fn hybrid_robot_here(args: &[&str]) -> Ran {
    hybrid_robot_in(Path::new(env!("CARGO_MANIFEST_DIR")), args)
}

/// A shipped scenario file.
pub fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("spec/scenarios")
        .join(name)
}
