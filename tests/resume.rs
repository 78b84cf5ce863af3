//! Checkpoints and resume continue a run bitwise-identically to an
//! uninterrupted one, including after a crash that left rows past the
//! checkpoint; results do not depend on the thread count.

mod common;

use diefill::case::parse_case;
use diefill::simulation::{RunOptions, RunOutcome, resume, run};
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::Path;

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn opts(dir: &Path, stop: Option<u64>) -> RunOptions {
    RunOptions {
        out: dir.to_path_buf(),
        force: false,
        progress: false,
        stop_after_steps: stop,
        ..Default::default()
    }
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn resume_is_bitwise_identical_and_thread_count_does_not_matter() {
    let text = common::falling_box_case(4, 2.0e-3);
    let case = parse_case(&text, Path::new("falling.toml")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    let c = tmp.path().join("c");

    let out = in_pool(2, || run(&case, &opts(&a, None)).unwrap());
    assert!(matches!(out, RunOutcome::Finished(_)));
    let sa = summary(&a);
    assert!(sa["steps"].as_u64().unwrap() > 1000);

    // Same case on one thread: bitwise the same final state.
    in_pool(1, || run(&case, &opts(&c, None)).unwrap());
    assert_eq!(sa["state_digest"], summary(&c)["state_digest"]);
    assert_eq!(
        fs::read(a.join("trace.csv")).unwrap(),
        fs::read(c.join("trace.csv")).unwrap()
    );

    // Interrupted run, then a "crash" leaving partial rows, then resume on
    // a different thread count.
    let steps = sa["steps"].as_u64().unwrap();
    let stop = steps / 2 + 13;
    let out = in_pool(2, || run(&case, &opts(&b, Some(stop))).unwrap());
    assert!(matches!(out, RunOutcome::Interrupted { .. }));
    assert!(!b.join("summary.json").exists());
    for f in ["trace.csv", "die_mass.csv"] {
        let mut h = OpenOptions::new().append(true).open(b.join(f)).unwrap();
        writeln!(h, "9.99e-1,garbage written after the checkpoint").unwrap();
    }
    let out = in_pool(1, || resume(&b, &opts(&b, None)).unwrap());
    assert!(matches!(out, RunOutcome::Finished(_)));
    let sb = summary(&b);
    assert_eq!(sa["state_digest"], sb["state_digest"]);
    for f in ["trace.csv", "die_mass.csv"] {
        assert_eq!(
            fs::read(a.join(f)).unwrap(),
            fs::read(b.join(f)).unwrap(),
            "{f} differs after resume"
        );
    }
    // A finished run cannot be resumed again.
    assert!(resume(&b, &opts(&b, None)).is_err());
}

#[test]
fn changed_case_is_not_resumed() {
    let text = common::falling_box_case(2, 1.0e-3);
    let case = parse_case(&text, Path::new("x.toml")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("d");
    run(&case, &opts(&d, Some(100))).unwrap();
    let p = d.join("case.toml");
    let t = fs::read_to_string(&p)
        .unwrap()
        .replace("seed = 7", "seed = 8");
    fs::write(&p, t).unwrap();
    let e = resume(&d, &opts(&d, None)).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("changed"), "{e}");
}

/// In air the gas state is part of the checkpoint: a run interrupted
/// between two gas steps and resumed on another thread count ends in the
/// same state (particles, gas forces in trace.csv, gas profiles) as an
/// uninterrupted one.
#[test]
fn resume_in_air_is_bitwise_identical() {
    let text = common::falling_box_case(3, 1.5e-3).replace(
        "\n[output]\n",
        "\n[gas]\norigin = [0.0, 0.0, 0.0]\ncells = [4, 6, 4]\ncell_size = 1.0e-3\ny_max = \"outflow\"\ncoupling_interval = 7\n\n[output]\n",
    );
    let case = parse_case(&text, Path::new("air.toml")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    in_pool(2, || run(&case, &opts(&a, None)).unwrap());
    let sa = summary(&a);
    let stop = sa["steps"].as_u64().unwrap() / 2 + 3;
    let out = in_pool(2, || run(&case, &opts(&b, Some(stop))).unwrap());
    assert!(matches!(out, RunOutcome::Interrupted { .. }));
    let out = in_pool(1, || resume(&b, &opts(&b, None)).unwrap());
    assert!(matches!(out, RunOutcome::Finished(_)));
    let sb = summary(&b);
    assert_eq!(sa["state_digest"], sb["state_digest"]);
    assert_eq!(sa["gas_steps"], sb["gas_steps"]);
    for f in ["trace.csv", "die_mass.csv", "gas_profiles.csv"] {
        assert_eq!(
            fs::read(a.join(f)).unwrap(),
            fs::read(b.join(f)).unwrap(),
            "{f} differs after resume"
        );
    }
}

/// A case with no die and no trace in vacuum: nothing looks at its steps,
/// which then run as one pipeline each, yet the run still ends at its end
/// time, after as many steps as the same case with a die and a trace,
/// in the same state.
#[test]
fn a_fill_that_nothing_watches_still_ends() {
    let watched = common::falling_box_case(3, 1.0e-3);
    let (die, output) = (
        watched.find("\n[die]").unwrap(),
        watched.find("\n[output]").unwrap(),
    );
    let trace = watched.find("trace = [").unwrap();
    let trace_end = trace + watched[trace..].find('\n').unwrap();
    let unwatched = format!(
        "{}{}trace = []{}",
        &watched[..die],
        &watched[output..trace],
        &watched[trace_end..]
    );
    let tmp = tempfile::tempdir().unwrap();
    let mut steps = vec![];
    for (name, text) in [("watched", watched), ("unwatched", unwatched)] {
        let case = parse_case(&text, Path::new("falling.toml")).unwrap();
        assert_eq!(case.die.is_none(), name == "unwatched");
        let dir = tmp.path().join(name);
        // On a thread of its own, so that a loop that never ends fails the
        // test instead of holding it.
        let (tx, rx) = std::sync::mpsc::channel();
        let d = dir.clone();
        std::thread::spawn(move || {
            let out = in_pool(1, || run(&case, &opts(&d, None)));
            let _ = tx.send(out.map(|o| matches!(o, RunOutcome::Finished(_))));
        });
        let finished = rx
            .recv_timeout(std::time::Duration::from_secs(120))
            .unwrap_or_else(|_| panic!("{name}: the run did not end"));
        assert!(finished.unwrap(), "{name}");
        let s = summary(&dir);
        steps.push((s["steps"].as_u64().unwrap(), s["state_digest"].clone()));
    }
    assert!(steps[0].0 > 100, "{steps:?}");
    assert_eq!(steps[0], steps[1]);
}

/// A filling step in vacuum runs as one pass (forces and move fused)
/// exactly when no observer looks at it and it is not the last: here the
/// trace every 7 steps and the die sample every `sample_interval`, so the
/// fused steps are the steps before the last that are multiples of
/// neither (counted here from the case's own intervals, not by the code).
#[test]
fn the_fused_steps_are_those_no_observer_looks_at() {
    let text = common::falling_box_case(3, 1.0e-3);
    let case = parse_case(&text, Path::new("falling.toml")).unwrap();
    assert!(case.output.snapshot_interval == 0.0 && !case.output.vtk);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let out = in_pool(1, || run(&case, &opts(&dir, None))).unwrap();
    assert!(matches!(out, RunOutcome::Finished(_)));
    let s = summary(&dir);
    let (steps, dt) = (s["steps"].as_u64().unwrap(), s["dt_s"].as_f64().unwrap());
    let trace_every = 7;
    let sample_every = ((case.output.sample_interval / dt).round() as u64).max(1);
    assert!(sample_every > trace_every, "{sample_every}");
    let expected = (0..steps)
        .filter(|s| s % trace_every != 0 && s % sample_every != 0)
        .count() as u64;
    let log = fs::read_to_string(dir.join("log.txt")).unwrap();
    let line = log
        .lines()
        .find(|l| l.contains("filling steps fused"))
        .expect("the fused-step count in the log");
    let words: Vec<&str> = line.split_whitespace().collect();
    let (fused, of): (u64, u64) = (words[3].parse().unwrap(), words[5].parse().unwrap());
    assert_eq!((fused, of), (expected, steps + 1), "{line}");
}
