//! The core's layering: the three front ends (`sx/` for SpaceEx, `model_file/`
//! for model files, `model_file/bound/` for bound model files) compile into
//! the neutral `system/` and never import one another; `system/` and the
//! rest of the core import no front end. Checked on the `use` lines and
//! every other path of the source, comments left out.

use std::path::{Path, PathBuf};

/// Where a source file belongs: a front end's name, or `None` for the rest
/// of the core.
fn front_end_of(rel: &Path) -> Option<&'static str> {
    let s = rel.to_string_lossy().replace('\\', "/");
    if s.starts_with("sx/") {
        Some("sx")
    } else if s.starts_with("model_file/bound/") {
        Some("bound")
    } else if s.starts_with("model_file/") {
        Some("model_file")
    } else {
        None
    }
}

/// The front ends a line of code names, by the paths it writes.
fn named_front_ends(code: &str, rel: &Path) -> Vec<&'static str> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let path = &rest[i + "crate::".len()..];
        if path.starts_with("sx::") || path.starts_with("sx;") || path.starts_with("sx}") {
            out.push("sx");
        } else if path.starts_with("model_file::bound") {
            out.push("bound");
        } else if path.starts_with("model_file") {
            out.push("model_file");
        }
        rest = path;
    }
    // `super::` from bound/mod.rs is model_file; from a top module file of
    // a front end it is the crate root, whose front ends it may then name.
    let s = rel.to_string_lossy().replace('\\', "/");
    if s == "model_file/bound/mod.rs" && code.contains("super::") {
        out.push("model_file");
    }
    if code.contains("super::super::") && s.starts_with("model_file/bound/") {
        out.push("model_file");
    }
    for name in ["sx", "model_file"] {
        if (s == "sx/mod.rs" || s == "model_file/mod.rs" || s == "system/mod.rs")
            && code.contains(&format!("super::{name}"))
        {
            out.push(name);
        }
    }
    out
}

/// Every violation in the text of one file: `(line, front end named)`.
fn violations(rel: &Path, text: &str) -> Vec<(usize, &'static str)> {
    let own = front_end_of(rel);
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        for named in named_front_ends(code, rel) {
            if Some(named) != own {
                out.push((k + 1, named));
            }
        }
    }
    out
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn no_front_end_imports_another_and_the_rest_of_the_core_imports_none() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&root, &mut files);
    files.sort();
    let mut bad = Vec::new();
    let mut seen = [0usize; 3];
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap();
        match front_end_of(rel) {
            Some("sx") => seen[0] += 1,
            Some("model_file") => seen[1] += 1,
            Some(_) => seen[2] += 1,
            None => {}
        }
        let text = std::fs::read_to_string(f).unwrap();
        for (line, named) in violations(rel, &text) {
            bad.push(format!("{}:{line} names {named}", rel.display()));
        }
    }
    assert!(
        seen.iter().all(|&n| n > 0),
        "every front end has files: {seen:?}"
    );
    assert!(root.join("system/mod.rs").exists(), "the neutral system");
    assert!(bad.is_empty(), "front ends crossing:\n{}", bad.join("\n"));
}

#[test]
fn the_check_sees_each_kind_of_crossing() {
    let sx = Path::new("sx/bind.rs");
    let mf = Path::new("model_file/mod.rs");
    let bound = Path::new("model_file/bound/mod.rs");
    let verify = Path::new("verify/mod.rs");
    assert_eq!(
        violations(sx, "use crate::model_file::Decision;"),
        [(1, "model_file")]
    );
    assert_eq!(
        violations(mf, "use crate::sx::{SxFile, Region};"),
        [(1, "sx")]
    );
    assert_eq!(
        violations(mf, "let b = crate::model_file::bound::load(p);"),
        [(1, "bound")]
    );
    assert_eq!(
        violations(bound, "use super::{ModelFileError, Reader};"),
        [(1, "model_file")]
    );
    assert_eq!(
        violations(verify, "    let m = crate::sx::SxFile::load(p)?;"),
        [(1, "sx")]
    );
    // A front end may name itself, the system and shared helpers; comments
    // do not count.
    assert!(violations(sx, "use crate::sx::error::SxError;").is_empty());
    assert!(violations(mf, "use crate::system::{self, Model};").is_empty());
    assert!(violations(bound, "use crate::toml_file::Reader;").is_empty());
    assert!(violations(sx, "// once read by crate::model_file").is_empty());
}
