//! Arbitrary SpaceEx input: an SX XML file, and after a NUL byte its
//! `.cfg`. Every input is either refused with one error that names the
//! file, line and column (what `hybrid-robot` prints before exiting with 2)
//! or imported into a model that builds, exports and runs without a panic.

#![no_main]

use hybrid_automaton::sx::{SxConfig, SxError, SxFile};
use hybrid_automaton::system::Model;
use libfuzzer_sys::fuzz_target;

/// A refusal must say where: `fuzz.xml:line:column: ...` or `fuzz.cfg:...`.
fn check(e: &SxError) {
    let text = e.to_string();
    assert!(
        e.at().is_some() && (text.starts_with("fuzz.xml:") || text.starts_with("fuzz.cfg:")),
        "an error without its place: {text}"
    );
}

fuzz_target!(|data: &[u8]| {
    let (xml, cfg) = match data.iter().position(|&b| b == 0) {
        Some(k) => (&data[..k], Some(&data[k + 1..])),
        None => (data, None),
    };
    let xml = String::from_utf8_lossy(xml);
    let file = match SxFile::parse("fuzz.xml", &xml) {
        Ok(f) => f,
        Err(e) => return check(&e),
    };
    let cfg = match cfg.map(|c| SxConfig::parse("fuzz.cfg", &String::from_utf8_lossy(c))) {
        None => None,
        Some(Ok(c)) => Some(c),
        Some(Err(e)) => return check(&e),
    };
    let model = match Model::import(&file, cfg.as_ref(), None) {
        Ok(m) => m,
        Err(e) => return check(&e),
    };
    let _ = model.system.to_sx_xml();
    let _ = model.problem.to_sx_cfg(&model.system);
    // The automaton to verify gates each edge by its target's invariant
    // (substituted with the reset): built here so that path is fuzzed too.
    let _ = model.system.automaton_to_verify(0.01, 1e-8);
    if model.system.automaton(0.01, 1e-8).is_ok() && model.system.modes.len() <= 8 {
        hybrid_robot_fuzz::run_briefly(&model);
    }
});
