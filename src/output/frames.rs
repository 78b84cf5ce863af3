//! The run loop's picture and ParaView observer: [`FrameWriter`].
//!
//! Call [`FrameWriter::frame`] at the observers' point of a filling step
//! (after the contact forces of time t, before integration, so that the
//! positions, the synchronised velocities and the contact forces are all
//! at t) every [`frame_interval`] of simulated time, and
//! [`FrameWriter::finish`] once after the loop. Each frame writes
//! (atomically)
//!
//! - `snapshots/frame_<step>.png` (when pictures are on), and
//! - `vtk/particles_<step>.vtp`, `vtk/walls_<step>.vtp` and, with a gas
//!   frame, `vtk/gas_<step>.vti`, listed in `vtk/particles.pvd`,
//!   `vtk/walls.pvd`, `vtk/gas.pvd` (when VTK is on; the collections are
//!   rewritten every frame so ParaView can open a run in progress);
//!
//! `finish` writes `animation.gif` from all `snapshots/frame_*.png`.
//! Files are named by step, so a resumed run, which repeats the steps
//! after its checkpoint bit for bit, rewrites those frames identically
//! and the collections keep one entry per step. The picture buffers (scene,
//! canvas, XML text) are reused from frame to frame.

use crate::case::OutputSpec;
use crate::dem::dim::Dim;
use crate::dem::world::World;
use crate::output::animation::{default_delay, write_gif};
use crate::output::atomic::write_atomic;
use crate::output::field::GasFrame;
use crate::output::render::{Canvas, RenderError, Rgb, io_at};
use crate::output::snapshot::{
    FrameLayout, ParticleScalar, Scene, SizeClasses, SnapshotOptions, default_bounds, render_into,
};
use crate::output::vtk::{Encoding, Pvd, VtkWriter, frame_file};
use std::io;
use std::path::{Path, PathBuf};
#[cfg(test)]
use tiny_skia::Pixmap;

/// What a [`FrameWriter`] writes.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameOptions {
    /// PNG snapshots (and the animation).
    pub png: bool,
    /// ParaView files.
    pub vtk: bool,
    pub snapshot: SnapshotOptions,
    pub vtk_encoding: Encoding,
    /// Width limit of animation.gif (px).
    pub gif_max_width: u32,
    /// Delay per GIF frame (centiseconds); None: about 10 s in all.
    pub gif_delay_cs: Option<u16>,
}

impl Default for FrameOptions {
    fn default() -> Self {
        FrameOptions {
            png: true,
            vtk: false,
            snapshot: SnapshotOptions::default(),
            vtk_encoding: Encoding::Base64,
            gif_max_width: 800,
            gif_delay_cs: None,
        }
    }
}

impl FrameOptions {
    /// Pictures when `snapshot_interval` > 0, ParaView files when `vtk`;
    /// particles coloured by band (flow patterns).
    pub fn from_output(o: &OutputSpec) -> Self {
        FrameOptions {
            png: o.snapshot_interval > 0.0,
            vtk: o.vtk,
            ..Default::default()
        }
    }

    /// Anything to write at all.
    pub fn any(&self) -> bool {
        self.png || self.vtk
    }
}

/// Simulated seconds between frames: `snapshot_interval`, or, when only
/// VTK is asked for, a hundredth of the end time; None when neither.
pub fn frame_interval(o: &OutputSpec, end_time: f64) -> Option<f64> {
    if o.snapshot_interval > 0.0 {
        Some(o.snapshot_interval)
    } else if o.vtk {
        Some(end_time / 100.0)
    } else {
        None
    }
}

/// Optional inputs of a frame beyond the world.
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameExtras<'a> {
    /// Values for `ColourBy::Scalar`.
    pub scalar: Option<ParticleScalar<'a>>,
    /// The gas phase's fields (extension point: none exists yet).
    pub gas: Option<GasFrame<'a>>,
}

/// Writes the frames of a run directory.
pub struct FrameWriter {
    dir: PathBuf,
    opts: FrameOptions,
    scene: Scene,
    classes: Option<SizeClasses>,
    layout: Option<FrameLayout>,
    canvas: Option<Canvas>,
    vtk: VtkWriter,
    pvd_particles: Pvd,
    pvd_walls: Pvd,
    pvd_gas: Pvd,
    /// Frames written by this writer.
    pub frames: usize,
}

/// The PNG frames of a run directory, in step order.
pub fn snapshot_frames(dir: &Path) -> io::Result<Vec<PathBuf>> {
    let sd = dir.join("snapshots");
    if !sd.is_dir() {
        return Ok(vec![]);
    }
    let mut v: Vec<PathBuf> = std::fs::read_dir(&sd)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("frame_") && n.ends_with(".png"))
        })
        .collect();
    v.sort();
    Ok(v)
}

impl FrameWriter {
    /// A writer for the run directory `dir` (creates `snapshots/` and
    /// `vtk/` as needed; picks up the collections of a resumed run).
    pub fn new(dir: &Path, opts: FrameOptions) -> io::Result<Self> {
        if opts.png {
            std::fs::create_dir_all(dir.join("snapshots"))?;
        }
        let vd = dir.join("vtk");
        if opts.vtk {
            std::fs::create_dir_all(&vd)?;
        }
        Ok(FrameWriter {
            dir: dir.to_path_buf(),
            vtk: VtkWriter::new(opts.vtk_encoding),
            opts,
            scene: Scene::default(),
            classes: None,
            layout: None,
            canvas: None,
            pvd_particles: Pvd::load_or_new(&vd.join("particles.pvd")),
            pvd_walls: Pvd::load_or_new(&vd.join("walls.pvd")),
            pvd_gas: Pvd::load_or_new(&vd.join("gas.pvd")),
            frames: 0,
        })
    }

    pub fn options(&self) -> &FrameOptions {
        &self.opts
    }

    /// Write the frame of `w` at its current time and step.
    pub fn frame<D: Dim>(&mut self, w: &World<D>, species: &[String]) -> Result<(), RenderError> {
        self.frame_with(w, species, &FrameExtras::default())
    }

    /// [`frame`](Self::frame) with a particle scalar and/or gas fields.
    pub fn frame_with<D: Dim>(
        &mut self,
        w: &World<D>,
        species: &[String],
        extras: &FrameExtras,
    ) -> Result<(), RenderError> {
        if self.opts.png {
            self.picture(w, species, extras)?;
        }
        if self.opts.vtk {
            self.paraview(w, extras)?;
        }
        self.frames += 1;
        Ok(())
    }

    fn picture<D: Dim>(
        &mut self,
        w: &World<D>,
        species: &[String],
        extras: &FrameExtras,
    ) -> Result<(), RenderError> {
        let so = &self.opts.snapshot;
        let classes = self
            .classes
            .get_or_insert_with(|| SizeClasses::new(&w.particles.radius));
        self.scene
            .extract(w, species, classes, so, extras.scalar.as_ref())?;
        let layout = match self.layout {
            Some(l) => l,
            None => {
                let b = so.bounds.unwrap_or_else(|| default_bounds(w));
                let l = FrameLayout::new(b, so.width)?;
                self.layout = Some(l);
                l
            }
        };
        let cv = match &mut self.canvas {
            Some(c) => c,
            None => self
                .canvas
                .insert(Canvas::new(layout.width, layout.height, Rgb::WHITE)?),
        };
        render_into(cv, &self.scene, &layout, so, extras.gas.as_ref())?;
        let path = self
            .dir
            .join("snapshots")
            .join(frame_file("frame", w.step, "png"));
        cv.save_png(&path)
    }

    fn paraview<D: Dim>(&mut self, w: &World<D>, extras: &FrameExtras) -> Result<(), RenderError> {
        let vd = self.dir.join("vtk");
        let (step, t) = (w.step, w.time);
        let name = frame_file("particles", step, "vtp");
        let p = vd.join(&name);
        io_at(&p, write_atomic(&p, self.vtk.particles(w).as_bytes()))?;
        self.pvd_particles.insert(step, t, &name);
        io_at(&self.pvd_particles.path, self.pvd_particles.write())?;

        let name = frame_file("walls", step, "vtp");
        let p = vd.join(&name);
        io_at(&p, write_atomic(&p, self.vtk.walls(w).as_bytes()))?;
        self.pvd_walls.insert(step, t, &name);
        io_at(&self.pvd_walls.path, self.pvd_walls.write())?;

        if let Some(g) = &extras.gas {
            let name = frame_file("gas", step, "vti");
            let p = vd.join(&name);
            let text = self.vtk.image(g, t)?;
            io_at(&p, write_atomic(&p, text.as_bytes()))?;
            self.pvd_gas.insert(step, t, &name);
            io_at(&self.pvd_gas.path, self.pvd_gas.write())?;
        }
        Ok(())
    }

    /// End of the run: `animation.gif` from every PNG frame on disk (none
    /// written when there are no frames) and the collections once more.
    pub fn finish(self) -> Result<(), RenderError> {
        if self.opts.png {
            let frames = io_at(&self.dir, snapshot_frames(&self.dir))?;
            if !frames.is_empty() {
                let delay = self
                    .opts
                    .gif_delay_cs
                    .unwrap_or_else(|| default_delay(frames.len()));
                write_gif(
                    &frames,
                    &self.dir.join("animation.gif"),
                    self.opts.gif_max_width,
                    delay,
                )?;
            }
        }
        if self.opts.vtk {
            for pvd in [&self.pvd_particles, &self.pvd_walls, &self.pvd_gas] {
                if !pvd.entries.is_empty() {
                    io_at(&pvd.path, pvd.write())?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::step::Stepper;
    use crate::output::snapshot::ColourBy;
    use crate::output::testkit::heap;

    /// Three frames of the settling heap, pictures and ParaView files:
    /// one PNG, particles and walls file per frame, collections with
    /// three entries, and at the end a three-frame GIF. A second writer
    /// on the same directory (a resume) keeps the collections' entries.
    #[test]
    fn frames_of_a_short_run() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path();
        let (mut w, species) = heap();
        let opts = FrameOptions {
            png: true,
            vtk: true,
            snapshot: SnapshotOptions {
                width: 400,
                colour_by: ColourBy::Speed,
                force_network: true,
                velocity_vectors: true,
                ..Default::default()
            },
            ..Default::default()
        };
        let mut fw = FrameWriter::new(dir, opts.clone()).unwrap();
        let mut st = Stepper::new();
        for k in 0..=60 {
            st.compute_forces(&mut w);
            if k % 30 == 0 {
                fw.frame(&w, &species).unwrap();
            }
            st.integrate(&mut w).unwrap();
        }
        assert_eq!(fw.frames, 3);
        fw.finish().unwrap();
        let frames = snapshot_frames(dir).unwrap();
        assert_eq!(frames.len(), 3);
        assert!(frames[1].ends_with("snapshots/frame_0000000030.png"));
        let png = Pixmap::decode_png(&std::fs::read(&frames[2]).unwrap()).unwrap();
        assert_eq!(png.width(), 400);
        for name in [
            "particles_0000000060.vtp",
            "walls_0000000060.vtp",
            "particles.pvd",
            "walls.pvd",
        ] {
            assert!(dir.join("vtk").join(name).is_file(), "{name}");
        }
        assert!(!dir.join("vtk/gas.pvd").exists());
        let gif = std::fs::File::open(dir.join("animation.gif")).unwrap();
        let mut dec = gif::DecodeOptions::new().read_info(gif).unwrap();
        let mut n = 0;
        while dec.read_next_frame().unwrap().is_some() {
            n += 1;
        }
        assert_eq!(n, 3);
        let again = FrameWriter::new(dir, opts).unwrap();
        assert_eq!(again.pvd_particles.entries.len(), 3);
        assert_eq!(again.pvd_particles.entries[2].step, 60);
    }

    /// A gas frame is written as ImageData and mapped behind the
    /// particles with its own labelled colour bar (the extension point).
    #[test]
    fn gas_frame_extension_point() {
        use crate::output::field::{CellField, CellGrid};
        let d = tempfile::tempdir().unwrap();
        let (w, species) = heap();
        let grid = CellGrid {
            origin: [0.0, 0.0, 0.0],
            cell_size: 5e-4,
            cells: [24, 24, 1],
        };
        let p: Vec<f64> = (0..grid.len()).map(|c| (c % 24) as f64 - 12.0).collect();
        let u: Vec<f64> = (0..grid.len()).flat_map(|_| [0.0, 0.01, 0.0]).collect();
        let fields = [
            CellField {
                name: "p - p0",
                unit: "Pa",
                components: 1,
                values: &p,
            },
            CellField {
                name: "gas velocity",
                unit: "m/s",
                components: 3,
                values: &u,
            },
        ];
        let opts = FrameOptions {
            vtk: true,
            snapshot: SnapshotOptions {
                colour_by: ColourBy::Species,
                gas_map: Some("p - p0".into()),
                gas_vectors: Some("gas velocity".into()),
                ..Default::default()
            },
            ..Default::default()
        };
        let mut fw = FrameWriter::new(d.path(), opts).unwrap();
        let extras = FrameExtras {
            scalar: None,
            gas: Some(GasFrame {
                grid,
                fields: &fields,
            }),
        };
        fw.frame_with(&w, &species, &extras).unwrap();
        assert!(d.path().join("vtk/gas_0000000000.vti").is_file());
        assert!(d.path().join("vtk/gas.pvd").is_file());
        let frames = snapshot_frames(d.path()).unwrap();
        if let Some(k) = std::env::var_os("DIEFILL_TEST_PICTURES") {
            std::fs::copy(&frames[0], PathBuf::from(k).join("gas-map.png")).unwrap();
        }
        let px = Pixmap::decode_png(&std::fs::read(&frames[0]).unwrap()).unwrap();
        // Left edge of the map (p − p0 = −12 Pa): blue, beside the heap.
        let c = px.pixel(52, 200).unwrap();
        assert!(
            c.blue() > 150 && c.red() < 120,
            "{:?}",
            (c.red(), c.green(), c.blue())
        );
        // A missing field is an error, not a picture without the map.
        let mut bad = fw;
        bad.opts.snapshot.gas_map = Some("pressure".into());
        assert!(bad.frame_with(&w, &species, &extras).is_err());
    }
}
