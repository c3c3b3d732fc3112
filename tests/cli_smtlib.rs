//! `verify --smtlib DIR`: one SMT-LIB 2 file per decided question, the
//! count on stderr, stdout as without the flag, a directory holding one
//! run's questions, and a directory that cannot be written refused with
//! exit 2 and its path; `export --format smtlib`, the same scripts in one
//! stream.

mod cli_support;
use cli_support::hybrid_robot_here;

use std::fs;
use std::path::Path;

fn thermostat() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("spec/examples/thermostat.toml")
        .to_string_lossy()
        .into_owned()
}

fn smt2_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".smt2"))
        .collect();
    names.sort();
    names
}

#[test]
fn every_decided_question_is_one_file_with_the_answer_as_its_status() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("q");
    // A file of an earlier run beyond the new count is removed.
    fs::create_dir(&dir).unwrap();
    fs::write(dir.join("question-9999.smt2"), "stale").unwrap();
    let model = thermostat();
    let plain = hybrid_robot_here(&["verify", &model]);
    let ran = hybrid_robot_here(&["verify", &model, "--smtlib", dir.to_str().unwrap()]);
    assert_eq!(ran.code, plain.code, "stderr: {}", ran.stderr);
    assert_eq!(ran.stdout, plain.stdout);
    let line = ran
        .stderr
        .lines()
        .find(|l| l.starts_with("smtlib: "))
        .unwrap_or_else(|| panic!("no count on stderr: {}", ran.stderr));
    let count: usize = line["smtlib: ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let (sat, unsat): (usize, usize) = {
        let inner = &line[line.find('(').unwrap() + 1..line.find(')').unwrap()];
        let n: Vec<usize> = inner
            .split(", ")
            .map(|p| p.split(' ').next().unwrap().parse().unwrap())
            .collect();
        (n[0], n[1])
    };
    assert!(count > 0 && sat > 0 && unsat > 0, "{line}");
    assert_eq!(sat + unsat, count, "{line}");
    let names = smt2_files(&dir);
    let expected: Vec<String> = (1..=count)
        .map(|n| format!("question-{n:04}.smt2"))
        .collect();
    assert_eq!(names, expected);
    let (mut seen_sat, mut seen_unsat) = (0, 0);
    for name in &names {
        let text = fs::read_to_string(dir.join(name)).unwrap();
        assert!(
            text.starts_with("; question ") && text.contains(" of verify on `thermostat`\n"),
            "{name}: {text}"
        );
        assert!(text.contains("(set-logic QF_LRA)\n"), "{name}: {text}");
        assert!(text.contains("(declare-fun T () Real)\n"), "{name}: {text}");
        assert!(text.ends_with("(check-sat)\n(exit)\n"), "{name}: {text}");
        if text.contains("(set-info :status sat)\n") {
            seen_sat += 1;
        } else if text.contains("(set-info :status unsat)\n") {
            seen_unsat += 1;
        } else {
            panic!("{name} has no status: {text}");
        }
    }
    assert_eq!((seen_sat, seen_unsat), (sat, unsat));
}

#[test]
fn a_directory_that_cannot_be_written_is_refused_with_its_path() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("not-a-dir");
    fs::write(&file, "x").unwrap();
    let model = thermostat();
    let ran = hybrid_robot_here(&["verify", &model, "--smtlib", file.to_str().unwrap()]);
    assert_eq!(ran.code, Some(2), "stdout: {}", ran.stdout);
    assert!(
        ran.stderr.starts_with("error: ") && ran.stderr.contains(file.to_str().unwrap()),
        "{}",
        ran.stderr
    );
    assert!(!ran.stderr.contains("panicked"), "{}", ran.stderr);
}

/// `export --format smtlib` is the files of `verify --smtlib` in one stream:
/// question k of the stream (between the k-th and (k+1)-th `(reset)`) is
/// file k without its closing `(exit)`, for a model file, an SX model and
/// the kinematic-free automaton.
#[test]
fn export_smtlib_is_the_verify_files_in_one_stream() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for model in [
        thermostat(),
        root.join("spec/sx/water_tank.xml")
            .to_string_lossy()
            .into_owned(),
        root.join("spec/kinematic-free.toml")
            .to_string_lossy()
            .into_owned(),
    ] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("q");
        let ran = hybrid_robot_here(&["verify", &model, "--smtlib", dir.to_str().unwrap()]);
        assert!(
            matches!(ran.code, Some(0 | 1 | 5)),
            "{model}: {}",
            ran.stderr
        );
        let files = smt2_files(&dir);
        assert!(!files.is_empty(), "{model}");
        let export = hybrid_robot_here(&["export", &model, "--format", "smtlib"]);
        assert_eq!(export.code, Some(0), "{model}: {}", export.stderr);
        let body = export
            .stdout
            .strip_suffix("(exit)\n")
            .unwrap_or_else(|| panic!("{model}: the stream does not end with (exit)"));
        let parts: Vec<&str> = body.split_inclusive("(reset)\n").collect();
        assert_eq!(parts.len(), files.len(), "{model}");
        for (part, name) in parts.iter().zip(&files) {
            let file = fs::read_to_string(dir.join(name)).unwrap();
            let question = file.strip_suffix("(exit)\n").unwrap();
            assert_eq!(
                part.strip_suffix("(reset)\n").unwrap(),
                question,
                "{model}: {name}"
            );
            assert!(!question.contains("(exit)") && !question.contains("(reset)"));
        }
    }
}
