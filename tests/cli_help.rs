//! Every subcommand and flag of the contract is there and documented.

use assert_cmd::Command;

fn help(args: &[&str]) -> String {
    let out = Command::cargo_bin("hybrid-robot")
        .unwrap()
        .args(args)
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success(), "{args:?} --help failed");
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn the_top_level_help_lists_every_subcommand_and_the_exit_codes() {
    let h = help(&[]);
    for sub in [
        "run", "verify", "campaign", "export", "simulate", "cycle", "reach", "info", "fk", "urdf",
    ] {
        assert!(
            h.lines().any(|l| l.trim_start().starts_with(sub)),
            "{sub} missing:\n{h}"
        );
    }
    for code in [
        "0  ok",
        "1  verify",
        "2  bad input",
        "3  run",
        "4  run",
        "5  verify",
        "6  reach",
    ] {
        assert!(h.contains(code), "exit code `{code}` undocumented");
    }
}

#[test]
fn each_subcommand_documents_its_flags() {
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["run"],
            &[
                "<SCENARIO>",
                "--out <DIR>",
                "--json",
                "out/<scenario name>/",
            ],
        ),
        (&["verify"], &["--json", "[MODEL]", "--set <NAME=VALUE>"]),
        (
            &["simulate"],
            &[
                "<MODEL>",
                "--set <NAME=VALUE>",
                "--init <NAME=VALUE>",
                "--samples <N>",
            ],
        ),
        (
            &["cycle"],
            &[
                "<MODEL>",
                "--edge <LABEL>",
                "--set <NAME=VALUE>",
                "--sweep <NAME=FROM:TO:STEP>",
                "--json",
            ],
        ),
        (
            &["campaign"],
            &[
                "--paths <N>",
                "--targets <M>",
                "--seed <S>",
                "--jobs <J>",
                "--shard <K/N>",
                "--json",
                "merge",
            ],
        ),
        (&["campaign", "merge"], &["<FILE>..."]),
        (
            &["export"],
            &["--format <FORMAT>", "dot", "mermaid", "json"],
        ),
        (&["info"], &["--json"]),
        (&["fk"], &["--joints <T1,T2,T3,T4>", "--json"]),
        (&["urdf"], &["--out <FILE>"]),
    ];
    for (args, flags) in cases {
        let h = help(args);
        for f in *flags {
            assert!(h.contains(f), "{args:?}: `{f}` missing:\n{h}");
        }
    }
}

#[test]
fn version_prints_the_package_version() {
    let out = Command::cargo_bin("hybrid-robot")
        .unwrap()
        .arg("--version")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains(env!("CARGO_PKG_VERSION")));
}
