//! Small model files that each hide one known defect (or, as a control,
//! none), run through `hybrid-robot verify`: each must get the verdict its
//! truth demands. A defective model must never exit 0, a sound one never 1.
//!
//! Every file under `tests/defects/` states what it expects in its header:
//!
//! ```text
//! # expect-exit: 1            (required: 0 proved, 1 refuted, 5 unverified)
//! # expect: [FAIL] zeno       (any number: a substring of verify's output)
//! # reject: [pass] zeno       (any number: a substring that must not appear)
//! # args: --set n=3           (optional: more arguments to verify)
//! # defect: yes | no          (required: whether the model hides a defect)
//! ```
//!
//! `defect: yes` with `expect-exit: 0`, or `defect: no` with
//! `expect-exit: 1`, is refused by the runner itself: such a file would
//! record a wrong verdict as the expected one.

mod cli_support;
use cli_support::hybrid_robot_here;

use std::path::{Path, PathBuf};

struct Expectation {
    file: PathBuf,
    exit: i32,
    defect: bool,
    expect: Vec<String>,
    reject: Vec<String>,
    args: Vec<String>,
}

fn header(file: &Path) -> Expectation {
    let text = std::fs::read_to_string(file).unwrap();
    let mut exit = None;
    let mut defect = None;
    let mut e = Expectation {
        file: file.to_path_buf(),
        exit: 0,
        defect: false,
        expect: Vec::new(),
        reject: Vec::new(),
        args: Vec::new(),
    };
    for line in text.lines() {
        let Some(rest) = line.strip_prefix("# ") else {
            continue;
        };
        if let Some(v) = rest.strip_prefix("expect-exit:") {
            exit = Some(v.trim().parse::<i32>().unwrap());
        } else if let Some(v) = rest.strip_prefix("expect:") {
            e.expect.push(v.trim().to_string());
        } else if let Some(v) = rest.strip_prefix("reject:") {
            e.reject.push(v.trim().to_string());
        } else if let Some(v) = rest.strip_prefix("args:") {
            e.args.extend(v.split_whitespace().map(str::to_string));
        } else if let Some(v) = rest.strip_prefix("defect:") {
            defect = Some(match v.trim() {
                "yes" => true,
                "no" => false,
                other => panic!("{}: defect: `{other}` is not yes or no", file.display()),
            });
        }
    }
    e.exit = exit.unwrap_or_else(|| panic!("{}: no `# expect-exit:` line", file.display()));
    e.defect = defect.unwrap_or_else(|| panic!("{}: no `# defect:` line", file.display()));
    let contradicts = if e.defect { e.exit == 0 } else { e.exit == 1 };
    assert!(
        !contradicts,
        "{}: a model with defect: {} cannot expect exit {}",
        file.display(),
        if e.defect { "yes" } else { "no" },
        e.exit
    );
    e
}

fn fixtures() -> Vec<Expectation> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/defects");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml" || x == "xml"))
        .collect();
    files.sort();
    files.iter().map(|f| header(f)).collect()
}

#[test]
fn every_defect_model_gets_the_verdict_its_truth_demands() {
    let all = fixtures();
    assert!(!all.is_empty(), "no model under tests/defects/");
    let mut wrong = Vec::new();
    for e in &all {
        let file = e.file.to_str().unwrap();
        let mut args = vec!["verify", file];
        args.extend(e.args.iter().map(String::as_str));
        let ran = hybrid_robot_here(&args);
        let mut why = Vec::new();
        if ran.code != Some(e.exit) {
            why.push(format!("exit {:?}, expected {}", ran.code, e.exit));
        }
        for s in &e.expect {
            if !ran.stdout.contains(s.as_str()) {
                why.push(format!("no `{s}` in the output"));
            }
        }
        for s in &e.reject {
            if ran.stdout.contains(s.as_str()) {
                why.push(format!("`{s}` in the output"));
            }
        }
        if !why.is_empty() {
            wrong.push(format!(
                "{}: {}\n--- stdout\n{}--- stderr\n{}",
                e.file.file_name().unwrap().to_string_lossy(),
                why.join("; "),
                ran.stdout,
                ran.stderr
            ));
        }
    }
    assert!(
        wrong.is_empty(),
        "{} of {} models:\n{}",
        wrong.len(),
        all.len(),
        wrong.join("\n")
    );
}

#[test]
fn every_defect_models_certificates_check() {
    let all = fixtures();
    let mut wrong = Vec::new();
    let mut written = 0;
    for (i, e) in all.iter().enumerate() {
        let dir = std::env::temp_dir().join(format!(
            "hybrid-robot-defect-certs-{}-{i}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        let file = e.file.to_str().unwrap();
        let mut args = vec!["verify", file, "--certificates", dir.to_str().unwrap()];
        args.extend(e.args.iter().map(String::as_str));
        let ran = hybrid_robot_here(&args);
        let name = e.file.file_name().unwrap().to_string_lossy().to_string();
        if ran.code != Some(e.exit) {
            wrong.push(format!(
                "{name}: verify --certificates exit {:?}: {}",
                ran.code, ran.stderr
            ));
            continue;
        }
        if ran.code == Some(2) {
            // A refused file asks no question.
            continue;
        }
        let n = std::fs::read_dir(&dir).map(|d| d.count()).unwrap_or(0);
        written += n;
        let checked = hybrid_robot_here(&["check-certificates", dir.to_str().unwrap()]);
        let want = format!("{n} certificates checked, 0 failed");
        if checked.code != Some(0) || !checked.stdout.contains(&want) {
            wrong.push(format!(
                "{name}: check-certificates exit {:?}, expected `{want}`:\n{}{}",
                checked.code, checked.stdout, checked.stderr
            ));
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert!(written > 0, "no fixture wrote a certificate");
}

#[test]
fn a_tampered_certificate_is_caught_and_a_broken_file_named() {
    let dir = std::env::temp_dir().join(format!("hybrid-robot-tampered-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let model =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/defects/thin_overlap_control.toml");
    let ran = hybrid_robot_here(&[
        "verify",
        model.to_str().unwrap(),
        "--certificates",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(ran.code, Some(0), "{}{}", ran.stdout, ran.stderr);
    // Turn one "no point" certificate's multipliers into zeros: no longer a proof.
    let mut tampered = false;
    for f in std::fs::read_dir(&dir).unwrap() {
        let p = f.unwrap().path();
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        if let Some(m) = v["certificate"]["farkas"]["multipliers"].as_array_mut() {
            for y in m.iter_mut() {
                *y = serde_json::json!("0");
            }
            std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
            tampered = true;
            break;
        }
    }
    assert!(tampered, "no Farkas certificate to tamper with");
    let checked = hybrid_robot_here(&["check-certificates", dir.to_str().unwrap()]);
    assert_eq!(checked.code, Some(1), "{}", checked.stdout);
    assert!(checked.stdout.contains(", 1 failed"), "{}", checked.stdout);
    // An unreadable file: exit 2, naming it.
    let bad = dir.join("zz_broken.json");
    std::fs::write(&bad, "{ not json").unwrap();
    let checked = hybrid_robot_here(&["check-certificates", dir.to_str().unwrap()]);
    assert_eq!(checked.code, Some(2), "{}", checked.stdout);
    assert!(
        checked.stderr.contains("zz_broken.json"),
        "{}",
        checked.stderr
    );
    let _ = std::fs::remove_dir_all(&dir);
}
