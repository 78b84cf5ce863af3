//! `diefill reproduce` on the command line: choosing chapters and the
//! fidelity, listing and printing the built-in sweeps, refusing bad input
//! and a directory of the other fidelity (exit 2, nothing written).

use std::process::Command;

fn diefill() -> Command {
    Command::new(env!("CARGO_BIN_EXE_diefill"))
}

#[test]
fn list_shows_each_chapters_sweeps_and_quick_reductions_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let o = diefill()
        .args(["reproduce", "ch4", "ch3", "--list", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8(o.stdout).unwrap();
    // Chapter order, whatever the order asked.
    let (c3, c4) = (text.find("ch3 (A)").unwrap(), text.find("ch4 (B)").unwrap());
    assert!(c3 < c4, "{text}");
    for s in [
        "ch3-baseline",
        "ch3-regimes",
        "ch4-case1",
        "ch4-case2",
        "ch4-case3",
    ] {
        assert!(text.contains(s), "{s} missing:\n{text}");
    }
    assert!(
        text.contains("reduced: particle Young's modulus 87 MPa"),
        "{text}"
    );
    assert!(!out.exists(), "--list wrote {}", out.display());

    let o = diefill()
        .args(["reproduce", "ch4", "--fidelity", "full", "--list", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains(" 16 runs"), "{text}");
    assert!(!text.contains("reduced:"), "{text}");
}

#[test]
fn print_gives_the_built_in_sweep_files() {
    let o = diefill()
        .args(["reproduce", "ch6", "--print"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("# ---- ch6 / ch6-suction.toml (quick)"),
        "{text}"
    );
    assert!(text.contains("name = \"ch6-suction\""));
    assert!(text.contains("\"filling.mode\" = \"suction\""));
}

#[test]
fn bad_chapter_or_fidelity_exits_2_saying_what_is_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    for (args, needle) in [
        (
            vec!["reproduce", "ch9"],
            "allowed: all, ch3, ch4, ch5, ch6, ch7, ch8",
        ),
        (
            vec!["reproduce", "ch3", "--fidelity", "medium"],
            "allowed: quick, full",
        ),
        (vec!["reproduce", "ch3", "--jobs", "0"], "at least 1"),
    ] {
        let o = diefill()
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists());
    }
}

/// A directory made at one fidelity is refused at the other, before
/// anything runs or is written.
#[test]
fn a_directory_of_the_other_fidelity_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    std::fs::create_dir_all(&out).unwrap();
    let marker = out.join("reproduce.json");
    std::fs::write(&marker, r#"{"fidelity": "full", "chapters": ["ch4"]}"#).unwrap();
    let o = diefill()
        .args(["reproduce", "ch4", "--fidelity", "quick", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("fidelity 'full', not 'quick'"), "{err}");
    let names: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
    assert_eq!(names.len(), 1, "something was written");
}
