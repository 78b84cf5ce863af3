//! Checkpoints: the complete world (particles, walls, neighbour lists with
//! every contact history), the elapsed wall time and case hash, and named
//! records (the run loop's stage, each observer's state), serialised with
//! postcard (compact, exact for f64 bit patterns) and written atomically.

use crate::dem::dim::{Dim2, Dim3};
use crate::dem::world::World;
use crate::output::atomic::write_atomic;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Bumped whenever the layout of a checkpoint changes.
pub const FORMAT_VERSION: u32 = 5;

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
    /// Wall-clock seconds spent before this checkpoint (all sessions).
    pub wall_time_s: f64,
    /// The run loop's own record and each observer's state, each under
    /// its name as postcard bytes: the owners define their layouts, so
    /// this module needs none of their types.
    pub records: Vec<Record>,
}

/// One named part of a checkpoint (see [`Checkpoint::records`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Record {
    pub name: String,
    pub bytes: Vec<u8>,
}

impl Checkpoint {
    /// A checkpoint of `world` with no records yet.
    pub fn new(case_hash: &str, world: AnyWorld, wall_time_s: f64) -> Self {
        Checkpoint {
            format_version: FORMAT_VERSION,
            case_hash: case_hash.to_string(),
            world,
            wall_time_s,
            records: vec![],
        }
    }

    /// Add the record `name` (replacing one of that name).
    pub fn put<T: Serialize>(&mut self, name: &str, value: &T) {
        let bytes = postcard::to_stdvec(value).expect("a record serialises");
        self.records.retain(|r| r.name != name);
        self.records.push(Record {
            name: name.to_string(),
            bytes,
        });
    }

    /// The record `name`: `None` when there is none, an error naming it
    /// when its bytes do not decode as a `T`.
    pub fn get<T: DeserializeOwned>(&self, name: &str) -> Result<Option<T>, String> {
        self.records
            .iter()
            .find(|r| r.name == name)
            .map(|r| {
                postcard::from_bytes(&r.bytes).map_err(|e| format!("checkpoint record {name}: {e}"))
            })
            .transpose()
    }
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
        // The previous version followed by bytes of a layout this program
        // cannot read.
        let old_version = FORMAT_VERSION - 1;
        let mut bytes = postcard::to_stdvec(&old_version).unwrap();
        bytes.extend_from_slice(&[0xff; 16]);
        std::fs::write(&old, &bytes).unwrap();
        let e = load(&old).unwrap_err().to_string();
        assert!(
            e.contains(&format!(
                "format {old_version} but this program reads {FORMAT_VERSION}"
            )),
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
        let mut w = cfg.world::<Dim3>();
        Stepper::new().step(&mut w).unwrap();
        let pairs = w.neighbours.pairs.len();
        assert!(pairs > 0);
        w.neighbours.pair_hist = PairHistories::from_aligned(&[]);
        let ck = Checkpoint::new("", AnyWorld::Three(w), 0.0);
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
