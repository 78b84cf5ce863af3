//! Checkpoints: the complete world (particles, walls, neighbour lists with
//! every contact history) plus the bookkeeping a resumed run needs (CSV
//! lengths, elapsed wall time, case hash), serialised with postcard
//! (compact, exact for f64 bit patterns) and written atomically.

use crate::dem::dim::{Dim2, Dim3};
use crate::dem::world::World;
use crate::output::atomic::write_atomic;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Bumped whenever the layout of a checkpoint changes.
pub const FORMAT_VERSION: u32 = 4;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum AnyWorld {
    Two(World<Dim2>),
    Three(World<Dim3>),
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    pub format_version: u32,
    /// SHA-256 of the resolved case text the run was started with.
    pub case_hash: String,
    pub world: AnyWorld,
    pub trace_len: u64,
    pub die_mass_len: u64,
    /// Wall-clock seconds spent before this checkpoint (all sessions).
    pub wall_time_s: f64,
    pub observer_state: ObserverState,
}

/// Which stage a run is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Stage {
    /// Deposition to rest before t = 0.
    Settling,
    #[default]
    Filling,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Settling => "settling",
            Stage::Filling => "filling",
        }
    }
}

/// How settling went.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SettleReport {
    pub time_s: f64,
    pub steps: u64,
    pub mean_speed_m_s: f64,
    /// The step cap was hit before the bed came to rest.
    pub capped: bool,
    /// The bed came from the shared directory (settled by an earlier run).
    #[serde(default)]
    pub reused: bool,
    /// Bulk density and void fraction of the settled bed.
    pub bed: Option<crate::analysis::bed::BedMeasures>,
}

/// Run-loop state that must survive a resume.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct ObserverState {
    pub stage: Stage,
    pub settle: Option<SettleReport>,
    /// (time, die mass) at every sample of the filling stage.
    pub samples: Vec<(f64, f64)>,
    /// (time, die mass per species) at every sample.
    pub species_samples: Vec<(f64, Vec<f64>)>,
    /// The bed at t = 0 (reference of the segregation measures).
    pub initial: Option<crate::analysis::report::InitialBed>,
    /// Die-cell concentrations during filling (mixtures).
    pub concentration: Option<crate::analysis::report::ConcentrationSampler>,
    /// Die centre-line gas profiles: (time, y, p − p0, u_y, ε) rows.
    pub gas_profiles: Vec<[f64; 5]>,
    /// Gas solver counters since the last log line: (gas steps, CG
    /// iterations, max iterations, max residual).
    pub gas_window: (u64, u64, u32, f64),
}

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{path}: cannot read checkpoint: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not a diefill checkpoint of this version ({detail})")]
    Format { path: String, detail: String },
}

pub fn save(path: &Path, c: &Checkpoint) -> std::io::Result<()> {
    let bytes = postcard::to_stdvec(c).map_err(std::io::Error::other)?;
    write_atomic(path, &bytes)
}

pub fn load(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|e| CheckpointError::Io {
        path: path.display().to_string(),
        source: e,
    })?;
    let format_error = |detail: String| CheckpointError::Format {
        path: path.display().to_string(),
        detail,
    };
    // The version comes first, so that a checkpoint of another layout is
    // named as such rather than failing to decode.
    let (version, _) =
        postcard::take_from_bytes::<u32>(&bytes).map_err(|e| format_error(e.to_string()))?;
    if version != FORMAT_VERSION {
        return Err(format_error(format!(
            "format {version} but this program reads {FORMAT_VERSION}"
        )));
    }
    let ck: Checkpoint = postcard::from_bytes(&bytes).map_err(|e| format_error(e.to_string()))?;
    // Lists that disagree with their histories would fail at the first
    // step; named here instead.
    match &ck.world {
        AnyWorld::Two(w) => w.neighbours.check_histories(),
        AnyWorld::Three(w) => w.neighbours.check_histories(),
    }
    .map_err(format_error)?;
    Ok(ck)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A checkpoint of another layout is refused by its version, before
    /// the rest is decoded; so is a file that is not a checkpoint.
    #[test]
    fn other_versions_are_named() {
        let dir = std::env::temp_dir().join(format!("diefill-ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let old = dir.join("old.ckpt");
        // Version 3 followed by bytes of a layout this program cannot read.
        let mut bytes = postcard::to_stdvec(&3u32).unwrap();
        bytes.extend_from_slice(&[0xff; 16]);
        std::fs::write(&old, &bytes).unwrap();
        let e = load(&old).unwrap_err().to_string();
        assert!(
            e.contains(&format!("format 3 but this program reads {FORMAT_VERSION}")),
            "{e}"
        );
        let empty = dir.join("empty.ckpt");
        std::fs::write(&empty, b"").unwrap();
        assert!(matches!(load(&empty), Err(CheckpointError::Format { .. })));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A checkpoint whose pair list and histories disagree (a damaged
    /// file that still decodes) is refused with both counts, not left to
    /// fail at the first step.
    #[test]
    fn lists_without_their_histories_are_named() {
        use crate::bench::BenchConfig;
        use crate::case::Dimension;
        use crate::dem::pair_history::PairHistories;
        use crate::dem::step::Stepper;
        let cfg = BenchConfig::for_particles(Dimension::Three, 1000, false);
        let mut w = cfg.world::<Dim3>().unwrap();
        Stepper::new().step(&mut w).unwrap();
        let pairs = w.neighbours.pairs.len();
        assert!(pairs > 0);
        w.neighbours.pair_hist = PairHistories::from_aligned(&[]);
        let ck = Checkpoint {
            format_version: FORMAT_VERSION,
            case_hash: String::new(),
            world: AnyWorld::Three(w),
            trace_len: 0,
            die_mass_len: 0,
            wall_time_s: 0.0,
            observer_state: ObserverState::default(),
        };
        let dir = std::env::temp_dir().join(format!("diefill-ckpt-lists-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("damaged.ckpt");
        save(&path, &ck).unwrap();
        let e = load(&path).unwrap_err().to_string();
        assert!(
            e.contains(&format!("0 pair histories for {pairs} pairs")),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
