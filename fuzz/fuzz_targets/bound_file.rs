//! Arbitrary bound model files, bound to the kinematic-free controller's
//! registry. Every input is either refused with one error that names the
//! file (and, for a mistake in the file, its line and column: what
//! `hybrid-robot verify --spec` prints before exiting with 2; only a binding
//! the file does not use has no place) or built into
//! an automaton that verifies without a panic.

#![no_main]

use hybrid_automaton::BoundModel;
use hybrid_automaton::verify::{self, VerifyOptions};
use hybrid_robot::controller::{ControllerParams, KfMode, spec};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let file = match BoundModel::from_toml_str(&text, "fuzz.toml") {
        Ok(f) => f,
        Err(e) => {
            let s = e.to_string();
            assert!(
                e.at.is_some() && s.starts_with("fuzz.toml:") && !s.contains('\n'),
                "an error without its place: {s}"
            );
            return;
        }
    };
    let registry = spec::registry(&ControllerParams::default(), 3);
    match file.build(&registry, KfMode::from_id) {
        Ok(aut) => {
            let _ = verify::verify(&aut, &VerifyOptions::new());
        }
        Err(e) => {
            let s = e.to_string();
            assert!(
                s.starts_with("fuzz.toml") && !s.contains('\n'),
                "an error that does not name the file on one line: {s}"
            );
            // Only a fact about the registry has no place in the file.
            assert!(
                e.at.is_some() || e.field == "bindings",
                "an error without its place: {s}"
            );
        }
    }
});
