//! The verdicts and run outputs of every shipped model (the kinematic-free
//! automaton and spec, the walker, the example model files, the SX models,
//! the scenarios), byte for byte as the fixtures in
//! `tests/fixtures/shipped/` keep them: a rebuild of the house must not
//! change what a user sees. The commands are `commands.txt`'s lines; the
//! fixtures are written by `tools/shipped_fixtures.sh BINARY`, whose masks
//! (the output directory, wall times) this test applies the same way.

use std::path::Path;
use std::process::Command;

fn mask(text: &str, out: &str) -> String {
    text.replace(out, "OUT")
        .lines()
        .map(|l| {
            if l.starts_with("wall time ") {
                "wall time (masked)".to_string()
            } else if let Some(i) = l.rfind(", ")
                && l.ends_with(" s")
                && l[i + 2..l.len() - 2]
                    .chars()
                    .all(|c| c.is_ascii_digit() || c == '.')
            {
                format!("{}, (time masked)", &l[..i])
            } else {
                l.to_string()
            }
        })
        .map(|l| l + "\n")
        .collect()
}

#[test]
fn every_shipped_model_prints_what_its_fixture_keeps() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("tests/fixtures/shipped");
    let commands = std::fs::read_to_string(dir.join("commands.txt")).unwrap();
    let mut n = 0;
    let mut differ = Vec::new();
    for line in commands
        .lines()
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
    {
        n += 1;
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().to_str().unwrap().to_string();
        let args: Vec<String> = line
            .split_whitespace()
            .map(|a| a.replace("OUT", &out))
            .collect();
        let ran = Command::new(env!("CARGO_BIN_EXE_hybrid-robot"))
            .current_dir(root)
            .args(&args)
            .output()
            .unwrap();
        let code = ran
            .status
            .code()
            .map_or("signal".to_string(), |c| c.to_string());
        let got = format!(
            "$ hybrid-robot {line}\nexit {code}\n--- stdout\n{}--- stderr\n{}",
            mask(&String::from_utf8_lossy(&ran.stdout), &out),
            mask(&String::from_utf8_lossy(&ran.stderr), &out),
        );
        let want = std::fs::read_to_string(dir.join(format!("{n:02}.out"))).unwrap();
        if got != want {
            let at = got
                .lines()
                .zip(want.lines())
                .position(|(a, b)| a != b)
                .unwrap_or(got.lines().count().min(want.lines().count()));
            differ.push(format!(
                "{n:02} `{line}`: first difference at line {}:\n  got:  {}\n  want: {}",
                at + 1,
                got.lines().nth(at).unwrap_or("(end)"),
                want.lines().nth(at).unwrap_or("(end)")
            ));
        }
    }
    assert!(n >= 40, "only {n} commands");
    assert!(
        differ.is_empty(),
        "{} of {n} outputs changed:\n{}",
        differ.len(),
        differ.join("\n")
    );
}

#[test]
fn the_masks_hide_only_the_directory_and_wall_times() {
    let m = mask(
        "wrote /tmp/x/reach.svg\nwall time   1.8 ms\nsafe, 0.004 s\nsafe, in 3 s\n",
        "/tmp/x",
    );
    assert_eq!(
        m,
        "wrote OUT/reach.svg\nwall time (masked)\nsafe, (time masked)\nsafe, in 3 s\n"
    );
}
