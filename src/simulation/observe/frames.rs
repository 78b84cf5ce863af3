//! The frame writer: pictures and ParaView files of the filling at every
//! frame interval and at its last step, with the gas fields in air.

use super::{Look, Observer, steps_for};
use crate::case::Case;
use crate::cfd::GasPhase;
use crate::dem::dim::Dim;
use crate::dem::world::World;
use crate::output::checkpoint::Checkpoint;
use crate::output::field::{CellField, CellGrid, GasFrame};
use crate::output::frames::{FrameExtras, FrameOptions, FrameWriter, frame_interval};
use crate::simulation::{RunError, io};
use std::path::Path;

/// Name of the gas pressure field in pictures and ParaView files.
const GAS_MAP: &str = "p - p0";
/// Name of the gas velocity field.
const GAS_VECTORS: &str = "gas velocity";

pub(in crate::simulation) struct Frames {
    writer: FrameWriter,
    /// Steps between two frames; `None`: none are drawn.
    every: Option<u64>,
}

impl Frames {
    /// At the start of filling (each session); `None` when the case asks
    /// for no pictures or ParaView files.
    pub fn begin<D: Dim>(
        dir: &Path,
        case: &Case,
        world: &World<D>,
    ) -> Result<Option<Self>, RunError> {
        let mut opts = FrameOptions::from_output(&case.output);
        if world.gas.is_some() {
            opts.snapshot.gas_map = Some(GAS_MAP.into());
            opts.snapshot.gas_vectors = Some(GAS_VECTORS.into());
        }
        if !opts.any() {
            return Ok(None);
        }
        Ok(Some(Frames {
            writer: io(dir, FrameWriter::new(dir, opts))?,
            every: frame_interval(&case.output, case.end_time).map(|iv| steps_for(iv, world.dt)),
        }))
    }

    /// Write the animation and the ParaView collections.
    pub fn finish(self) -> Result<(), RunError> {
        Ok(self.writer.finish()?)
    }
}

impl<D: Dim> Observer<D> for Frames {
    fn due(&self, step: u64, last: bool) -> bool {
        self.every.is_some_and(|k| step.is_multiple_of(k) || last)
    }

    fn observe(&mut self, look: &mut Look<'_, D>) -> Result<(), RunError> {
        let (w, species) = (look.world, &look.case.species);
        match &w.gas {
            Some(gas) => {
                let (dp, vel, eps) = gas.output_fields();
                let fields = [
                    CellField {
                        name: GAS_MAP,
                        unit: "Pa",
                        components: 1,
                        values: &dp,
                    },
                    CellField {
                        name: GAS_VECTORS,
                        unit: "m/s",
                        components: 3,
                        values: &vel,
                    },
                    CellField {
                        name: "void fraction",
                        unit: "",
                        components: 1,
                        values: &eps,
                    },
                ];
                let extras = FrameExtras {
                    scalar: None,
                    gas: Some(GasFrame {
                        grid: cell_grid(gas),
                        fields: &fields,
                    }),
                };
                self.writer.frame_with(w, species, &extras)?;
            }
            None => self.writer.frame(w, species)?,
        }
        Ok(())
    }

    /// Frames are written whole as they are drawn; a resumed run draws
    /// on from its step.
    fn save(&mut self, _ck: &mut Checkpoint) -> Result<(), RunError> {
        Ok(())
    }
}

/// The output grid of the gas's interior cells.
fn cell_grid(gas: &GasPhase) -> CellGrid {
    let g = &gas.grid;
    CellGrid {
        origin: g.origin,
        cell_size: g.h,
        cells: g.n,
    }
}
