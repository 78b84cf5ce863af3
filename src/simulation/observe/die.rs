//! die_mass.csv and the stop rule: the die's contents (mass, count, mass
//! per species and per size class) every `output.sample_interval`, and
//! whether the die is complete (docs/spec/scenarios.md step 5).

use super::{Look, Observer, restored, steps_for};
use crate::analysis::die::{DieContents, die_contents, size_classes};
use crate::case::{Aabb, Case, StopSpec};
use crate::dem::dim::Dim;
use crate::dem::world::World;
use crate::output::checkpoint::Checkpoint;
use crate::output::csv::{CsvFile, num};
use crate::simulation::{RunError, io};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const NAME: &str = "die";

/// What a checkpoint keeps of the die sampler.
#[derive(Serialize, Deserialize, Default)]
struct State {
    len: u64,
    /// (time, die mass) at every sample of the filling stage.
    samples: Vec<(f64, f64)>,
    /// (time, die mass per species) at every sample.
    species_samples: Vec<(f64, Vec<f64>)>,
}

pub(in crate::simulation) struct DieSampler {
    file: CsvFile,
    path: PathBuf,
    die: Aabb,
    /// Size classes (radii) for die_mass.csv.
    classes: Vec<f64>,
    every: u64,
    stop: Option<StopSpec>,
    /// The smallest particle mass (the stop rule's growth threshold).
    min_mass: f64,
    contents: DieContents,
    row: String,
    state: State,
}

impl DieSampler {
    /// die_mass.csv of a new run (`ck: None`) or as it was at the
    /// checkpoint; `None` for a case without a die.
    pub fn open<D: Dim>(
        dir: &Path,
        case: &Case,
        world: &World<D>,
        ck: Option<&Checkpoint>,
    ) -> Result<Option<Self>, RunError> {
        let Some(die) = case.die else {
            return Ok(None);
        };
        let classes = size_classes(&world.particles.radius);
        let path = dir.join("die_mass.csv");
        let (file, state) = match restored::<State>(ck, NAME, dir)? {
            Some(s) => (io(&path, CsvFile::reopen(&path, s.len))?, s),
            None => (
                io(&path, CsvFile::create(&path, &header(case, &classes)))?,
                State::default(),
            ),
        };
        let n = case.species.len();
        Ok(Some(DieSampler {
            file,
            path,
            die,
            classes,
            every: steps_for(case.output.sample_interval, world.dt),
            stop: case.stop,
            min_mass: world
                .particles
                .mass
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min),
            contents: DieContents {
                by_species: vec![0.0; n],
                count_by_species: vec![0; n],
                ..Default::default()
            },
            row: String::with_capacity(512),
            state,
        }))
    }

    /// (time, die mass per species) at every sample so far.
    pub fn species_samples(&self) -> &[(f64, Vec<f64>)] {
        &self.state.species_samples
    }

    /// Sync the file to disk.
    pub fn close(&mut self) -> Result<(), RunError> {
        io(&self.path, self.file.sync()).map(|_| ())
    }

    fn write_row(&mut self, time: f64) -> Result<(), RunError> {
        let (row, c) = (&mut self.row, &self.contents);
        row.clear();
        row.push_str(&num(time));
        row.push(',');
        row.push_str(&num(c.mass));
        let _ = write!(row, ",{}", c.count);
        for x in c.by_species.iter().chain(&c.by_class) {
            row.push(',');
            row.push_str(&num(*x));
        }
        for n in &c.count_by_species {
            let _ = write!(row, ",{n}");
        }
        io(&self.path, self.file.line(row))
    }
}

impl<D: Dim> Observer<D> for DieSampler {
    fn due(&self, step: u64, last: bool) -> bool {
        step.is_multiple_of(self.every) || last
    }

    fn observe(&mut self, look: &mut Look<'_, D>) -> Result<(), RunError> {
        let w = look.world;
        die_contents(&w.particles, &self.die, &self.classes, &mut self.contents);
        self.state.samples.push((w.time, self.contents.mass));
        self.state
            .species_samples
            .push((w.time, self.contents.by_species.clone()));
        self.write_row(w.time)?;
        if let Some(stop) = &self.stop
            && filling_complete(
                &self.state.samples,
                stop,
                self.every as f64 * w.dt,
                self.min_mass,
                &self.contents,
            )
        {
            look.complete = true;
            look.last = true;
        }
        Ok(())
    }

    fn save(&mut self, ck: &mut Checkpoint) -> Result<(), RunError> {
        self.state.len = io(&self.path, self.file.sync())?;
        ck.put(NAME, &self.state);
        Ok(())
    }
}

/// die_mass.csv header for a case.
fn header(case: &Case, classes: &[f64]) -> String {
    let mut h = String::from("time_s,mass_kg,count");
    for s in &case.species {
        h.push_str(&format!(",mass_kg_{s}"));
    }
    for r in classes {
        h.push_str(&format!(",mass_kg_d{:.0}um", 2e6 * r));
    }
    for s in &case.species {
        h.push_str(&format!(",count_{s}"));
    }
    h
}

/// The stop rule of docs/spec/scenarios.md step 5: after `not_before`, the
/// die mass grew by less than one (smallest) particle's mass over the last
/// `window` and the particles in the die are at rest. An empty die counts
/// as complete only after five windows (nothing is flowing at all).
fn filling_complete(
    samples: &[(f64, f64)],
    stop: &StopSpec,
    sample_dt: f64,
    min_mass: f64,
    now: &DieContents,
) -> bool {
    let Some(&(t, m)) = samples.last() else {
        return false;
    };
    if t < stop.not_before + stop.window {
        return false;
    }
    let back = ((stop.window / sample_dt).round() as usize).max(1);
    if samples.len() <= back {
        return false;
    }
    let (_, m_then) = samples[samples.len() - 1 - back];
    if m - m_then >= min_mass || now.mean_speed > stop.die_rest_speed {
        return false;
    }
    m > 0.0 || t >= stop.not_before + 5.0 * stop.window
}
