//! A look at the pictures of a real fill (not run by default):
//!
//!     DIEFILL_LOOK_OUT=/tmp/look cargo test --release --test pictures -- --ignored
//!
//! runs a scenario preset (DIEFILL_LOOK_CASE, default the 430 µm
//! stationary shoe; DIEFILL_LOOK_END overrides its end time), then replays
//! its filling stage from the settled bed with a `FrameWriter` observing
//! at the run loop's observer point, and writes the plots and report.html
//! — what the run loop does once it is wired to the output.

use diefill::dem::dim::Dim;
use diefill::dem::step::Stepper;
use diefill::dem::world::World;
use diefill::output::checkpoint::{self, AnyWorld};
use diefill::output::frames::{FrameOptions, FrameWriter};
use diefill::output::plot::write_plots;
use diefill::output::report::write_report;
use diefill::output::snapshot::{ColourBy, SnapshotOptions};
use diefill::simulation::{RunOptions, run};
use std::path::{Path, PathBuf};

fn replay<D: Dim>(mut w: World<D>, species: &[String], end: f64, every: f64, dir: &Path) {
    let steps_per_frame = ((every / w.dt).round() as u64).max(1);
    let total = (end / w.dt).ceil() as u64;
    let mut writers: Vec<FrameWriter> = [
        (ColourBy::Band, false, false, ""),
        (ColourBy::Speed, true, false, "speed"),
        (ColourBy::Species, false, true, "forces"),
    ]
    .into_iter()
    .map(|(colour_by, vectors, forces, sub)| {
        let d = if sub.is_empty() {
            dir.to_path_buf()
        } else {
            dir.join(sub)
        };
        let opts = FrameOptions {
            png: true,
            vtk: sub.is_empty(),
            snapshot: SnapshotOptions {
                colour_by,
                velocity_vectors: vectors,
                force_network: forces,
                ..Default::default()
            },
            ..Default::default()
        };
        FrameWriter::new(&d, opts).unwrap()
    })
    .collect();
    let mut st = Stepper::new();
    for step in 0..=total {
        st.compute_forces(&mut w);
        if step % steps_per_frame == 0 || step == total {
            for fw in &mut writers {
                fw.frame(&w, species).unwrap();
            }
        }
        st.integrate(&mut w).unwrap();
    }
    for fw in writers {
        fw.finish().unwrap();
    }
}

#[test]
#[ignore]
fn look_at_a_fill() {
    let name = std::env::var("DIEFILL_LOOK_CASE").unwrap_or("stationary-2d-430um-vacuum".into());
    let out =
        PathBuf::from(std::env::var("DIEFILL_LOOK_OUT").unwrap_or("/tmp/diefill-look".into()));
    let entry = diefill::presets::find(&name).expect("a preset");
    let loaded = diefill::scenario::parse_any(&entry.text, Path::new(&name)).unwrap();
    let mut case = loaded.case;
    if let Some(end) = std::env::var("DIEFILL_LOOK_END")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        case.end_time = end;
    }
    let opts = RunOptions {
        out: out.clone(),
        force: true,
        bed_cache_off: true,
        scenario_text: loaded
            .scenario
            .as_ref()
            .map(diefill::scenario::scenario_to_toml),
        ..Default::default()
    };
    run(&case, &opts).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let end = summary["end_time_s"].as_f64().unwrap();
    let ck = checkpoint::load(&out.join("checkpoints/settled.ckpt")).unwrap();
    let every = end / 60.0;
    match ck.world {
        AnyWorld::Two(w) => replay(w, &case.species, end, every, &out),
        AnyWorld::Three(w) => replay(w, &case.species, end, every, &out),
    }
    let plots = write_plots(&out).unwrap();
    assert!(!plots.is_empty());
    write_report(&out).unwrap();
    println!("look at {}", out.join("report.html").display());
}
