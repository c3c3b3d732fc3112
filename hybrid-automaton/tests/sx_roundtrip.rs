//! Import, export, import: the same system (modes, edges, guards,
//! invariants, flows, resets), the same problem, and the same verify
//! report, on every SX file of the repository.

use hybrid_automaton::sx::{SxConfig, SxFile};
use hybrid_automaton::system::Model;
use hybrid_automaton::verify::{self, VerifyOptions};
use std::path::PathBuf;

fn sx_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../spec/sx");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    files.sort();
    files
}

fn report(m: &Model) -> verify::Report {
    let (h, _) = m.system.automaton(0.01, 1e-9).unwrap();
    verify::verify(&h, &VerifyOptions::new())
}

#[test]
fn every_repository_sx_file_round_trips() {
    let files = sx_files();
    assert!(files.len() >= 3, "{files:?}");
    for xml in files {
        let cfg = xml.with_extension("cfg");
        let cfg = cfg.exists().then_some(cfg);
        let first = Model::load(&xml, cfg.as_deref(), None).unwrap();
        let text = first.system.to_sx_xml().unwrap();
        let cfg_text = first.problem.to_sx_cfg(&first.system);
        let file = SxFile::parse("exported.xml", &text)
            .unwrap_or_else(|e| panic!("{}: {e}\n{text}", xml.display()));
        let cfg2 = SxConfig::parse("exported.cfg", &cfg_text)
            .unwrap_or_else(|e| panic!("{}: {e}\n{cfg_text}", xml.display()));
        let second = Model::import(&file, Some(&cfg2), None)
            .unwrap_or_else(|e| panic!("{}: {e}\n{text}\n{cfg_text}", xml.display()));
        assert_eq!(first.system, second.system, "{}:\n{text}", xml.display());
        let mut p1 = first.problem.clone();
        let p2 = second.problem.clone();
        p1.ignored = p2.ignored.clone();
        assert_eq!(p1, p2, "{}:\n{cfg_text}", xml.display());
        assert_eq!(report(&first), report(&second), "{}", xml.display());
        // And once more: the export of the re-import is the same text.
        assert_eq!(second.system.to_sx_xml().unwrap(), text);
    }
}
