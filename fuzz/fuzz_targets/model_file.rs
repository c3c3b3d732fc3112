//! Arbitrary model files. Every input is either refused with one error
//! that names the file, line and column (what `hybrid-robot` prints before
//! exiting with 2) or read into a model that builds, verifies, exports and
//! runs without a panic.

#![no_main]

use hybrid_automaton::model_file;
use hybrid_automaton::verify::{self, VerifyOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let model = match model_file::parse("fuzz.toml", &text, &[]) {
        Ok(m) => m,
        Err(e) => {
            let s = e.to_string();
            assert!(
                e.at.is_some() && s.starts_with("fuzz.toml:"),
                "an error without its place: {s}"
            );
            return;
        }
    };
    let _ = model.system.to_sx_xml();
    let _ = model.problem.to_sx_cfg(&model.system);
    if model.system.modes.len() > 8 || model.system.variables.len() > 8 {
        return;
    }
    if let Ok((aut, _)) = model.system.automaton_to_verify(0.01, 1e-8) {
        let _ = verify::verify(&aut, &VerifyOptions::new());
    }
    if model.system.automaton(0.01, 1e-8).is_ok() {
        hybrid_robot_fuzz::run_briefly(&model);
    }
});
