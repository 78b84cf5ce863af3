//! trace.csv: the state of the traced particles (`output.trace`) every
//! `output.trace_interval` steps and at the fill's last step.

use super::{Look, Observer, restored};
use crate::case::Case;
use crate::dem::dim::Dim;
use crate::dem::world::World;
use crate::output::checkpoint::Checkpoint;
use crate::output::csv::CsvFile;
use crate::simulation::{RunError, io};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const HEADER: &str = "time_s,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz,gfx,gfy,gfz";
const NAME: &str = "trace";

/// What a checkpoint keeps of the trace: the file's length.
#[derive(Serialize, Deserialize)]
struct State {
    len: u64,
}

pub(in crate::simulation) struct Trace {
    file: CsvFile,
    path: PathBuf,
    ids: Vec<u64>,
    every: u64,
    /// Storage indices of the traced particles, looked up again after
    /// every neighbour rebuild (which reorders the storage).
    idx: Vec<usize>,
    /// The rebuild count `idx` was looked up at.
    built: Option<u64>,
    row: String,
}

impl Trace {
    /// trace.csv of a new run (`ck: None`) or as it was at the checkpoint.
    pub fn open(dir: &Path, case: &Case, ck: Option<&Checkpoint>) -> Result<Self, RunError> {
        let path = dir.join("trace.csv");
        let file = match restored::<State>(ck, NAME, dir)? {
            Some(s) => io(&path, CsvFile::reopen(&path, s.len))?,
            None => io(&path, CsvFile::create(&path, HEADER))?,
        };
        Ok(Trace {
            file,
            path,
            ids: case.output.trace.clone(),
            every: case.output.trace_interval.max(1),
            idx: Vec::with_capacity(case.output.trace.len()),
            built: None,
            row: String::with_capacity(512),
        })
    }

    /// Sync the file to disk.
    pub fn close(&mut self) -> Result<(), RunError> {
        io(&self.path, self.file.sync()).map(|_| ())
    }
}

impl<D: Dim> Observer<D> for Trace {
    fn due(&self, step: u64, last: bool) -> bool {
        !self.ids.is_empty() && (step.is_multiple_of(self.every) || last)
    }

    fn observe(&mut self, look: &mut Look<'_, D>) -> Result<(), RunError> {
        let w = look.world;
        if self.built != Some(w.neighbours.rebuilds) {
            let p = &w.particles;
            self.idx.clear();
            self.idx.extend(
                self.ids
                    .iter()
                    .filter_map(|id| p.id.iter().position(|x| x == id)),
            );
            self.built = Some(w.neighbours.rebuilds);
        }
        for &i in &self.idx {
            self.row.clear();
            trace_row(w, i, &mut self.row);
            io(&self.path, self.file.line(&self.row))?;
        }
        Ok(())
    }

    fn save(&mut self, ck: &mut Checkpoint) -> Result<(), RunError> {
        let len = io(&self.path, self.file.sync())?;
        ck.put(NAME, &State { len });
        Ok(())
    }
}

/// One trace.csv row for particle `i` at the current time (velocities
/// synchronised with positions).
fn trace_row<D: Dim>(w: &World<D>, i: usize, row: &mut String) {
    let p = &w.particles;
    let x = D::to3(p.pos[i]);
    let v = D::to3(w.synchronised_velocity(i));
    let om = D::ang_to3(w.synchronised_spin(i));
    let f = D::to3(p.force[i]);
    let g = D::to3(p.fluid_force[i]);
    let _ = write!(row, "{:e},{}", w.time, p.id[i]);
    for a in [x, v, om, f, g] {
        let _ = write!(row, ",{:e},{:e},{:e}", a.x, a.y, a.z);
    }
}
