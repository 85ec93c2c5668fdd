//! Helpers of the integration tests that run the `pipeline` binary and other programs.
#![allow(dead_code)] // each test file uses its own part

use std::path::Path;
use std::process::{Command, Output, Stdio};

/// Runs the pipeline binary in `dir` with `args` (quiet).
pub fn pipeline(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pipeline")).current_dir(dir).args(args).arg("-q").output().unwrap()
}

pub fn ok(dir: &Path, args: &[&str]) -> String {
    let o = pipeline(dir, args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "pipeline {args:?} failed:\n{err}");
    err + &String::from_utf8_lossy(&o.stdout)
}

pub fn failure(dir: &Path, args: &[&str]) -> String {
    let o = pipeline(dir, args);
    assert!(!o.status.success(), "pipeline {args:?} succeeded, but should have failed");
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Runs `program` with `args`, failing the test with `install` if the program is missing.
pub fn tool(program: &str, args: &[&str], install: &str) -> Output {
    match Command::new(program).args(args).stdin(Stdio::null()).output() {
        Ok(o) => o,
        Err(e) => panic!("cannot run `{program}` ({e}): {install}"),
    }
}

pub fn tool_ok(program: &str, args: &[&str], install: &str) -> String {
    let o = tool(program, args, install);
    assert!(o.status.success(), "{program} {args:?} failed:\n{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}
