//! The segregation sampler: the bed at t = 0 (the reference of the
//! segregation measures) and, in mixtures, the concentrations of the die
//! cells at every die sample.

use super::{Look, Observer, restored};
use crate::analysis::partition::ParticleView;
use crate::analysis::report::{AnalysisConfig, ConcentrationSampler, InitialBed, views_from};
use crate::case::Case;
use crate::dem::dim::Dim;
use crate::dem::world::World;
use crate::output::checkpoint::Checkpoint;
use crate::simulation::RunError;
use serde::{Deserialize, Serialize};
use std::path::Path;

const NAME: &str = "segregation";

/// What a checkpoint keeps of the sampler.
#[derive(Serialize, Deserialize)]
struct State {
    initial: InitialBed,
    concentration: Option<ConcentrationSampler>,
}

pub(in crate::simulation) struct Segregation {
    state: State,
    /// Steps between two samples (those of the die sampler).
    every: u64,
    views: Vec<ParticleView>,
}

impl Segregation {
    /// At the start of filling: the bed measured now, or as it was
    /// measured when the checkpoint's fill started; `None` without a die.
    pub fn begin<D: Dim>(
        world: &World<D>,
        case: &Case,
        every: u64,
        ck: Option<&Checkpoint>,
        dir: &Path,
    ) -> Result<Option<Self>, RunError> {
        let Some(die) = &case.die else {
            return Ok(None);
        };
        let mut views = vec![];
        let state = match restored::<State>(ck, NAME, dir)? {
            Some(s) => s,
            None => {
                views_from(&world.particles, &mut views);
                let cfg = AnalysisConfig::default();
                let initial = InitialBed::measure(&views, case.species.len(), &cfg);
                let concentration = ConcentrationSampler::new(die, &initial, &cfg);
                State {
                    initial,
                    concentration,
                }
            }
        };
        Ok(Some(Segregation {
            state,
            every,
            views,
        }))
    }

    /// The bed at t = 0.
    pub fn initial(&self) -> &InitialBed {
        &self.state.initial
    }

    /// The die-cell concentrations sampled so far (mixtures).
    pub fn concentration(&self) -> Option<&ConcentrationSampler> {
        self.state.concentration.as_ref()
    }
}

impl<D: Dim> Observer<D> for Segregation {
    fn due(&self, step: u64, last: bool) -> bool {
        self.state.concentration.is_some() && (step.is_multiple_of(self.every) || last)
    }

    fn observe(&mut self, look: &mut Look<'_, D>) -> Result<(), RunError> {
        if let Some(cs) = &mut self.state.concentration {
            views_from(&look.world.particles, &mut self.views);
            cs.sample(look.world.time, &self.views);
        }
        Ok(())
    }

    fn save(&mut self, ck: &mut Checkpoint) -> Result<(), RunError> {
        ck.put(NAME, &self.state);
        Ok(())
    }
}
