//! The resolved-case writer: [`Case::to_raw`] and [`Case::to_toml`], every
//! default written out, floats bit for bit.

use super::check::{AXES, fmt_f64, fmt_str, fmt_vec};
use super::gas::face_keyword;
use crate::case::raw::{
    RawAxis, RawBox, RawCase, RawDamping, RawDimension, RawGas, RawGasBoundary, RawMaterial,
    RawOutput, RawParticle, RawPeriodic, RawSettle, RawStop, RawVec3, RawWall, RawWallKind,
};
use crate::case::{Aabb, Case, Dimension, GasBoundary, WallShape};
use std::fmt::Write as _;

impl Case {
    /// The case in its raw form with every default resolved, e.g. for
    /// presets that want to adjust a field before writing.
    pub fn to_raw(&self) -> RawCase {
        let material_name = |index: usize| {
            // A Case built in code with a bad index is a programming error;
            // write something that fails validation rather than panic.
            self.materials
                .get(index)
                .map_or_else(|| format!("<no material {index}>"), |m| m.name.clone())
        };
        RawCase {
            dimension: match self.dimension {
                Dimension::Two => RawDimension::Two,
                Dimension::Three => RawDimension::Three,
            },
            gravity: self.gravity.to_array(),
            time_step_fraction: self.time_step_fraction,
            end_time: self.end_time,
            seed: self.seed,
            damping: RawDamping {
                particle_particle: self.damping.particle_particle,
                particle_wall: self.damping.particle_wall,
            },
            materials: self
                .materials
                .iter()
                .map(|m| RawMaterial {
                    name: m.name.clone(),
                    youngs_modulus: m.youngs_modulus,
                    poisson_ratio: m.poisson_ratio,
                    density: m.density,
                    friction: m.friction,
                    surface_energy: m.surface_energy,
                })
                .collect(),
            walls: self
                .walls
                .iter()
                .map(|w| {
                    let mut raw = RawWall {
                        kind: RawWallKind::Plane,
                        point: None,
                        normal: None,
                        corner: None,
                        edge_a: None,
                        edge_b: None,
                        start: None,
                        end: None,
                        material: material_name(w.material),
                        velocity: w.velocity.to_array(),
                        start_time: w.start_time,
                        stop_time: w.stop_time,
                        remove_at: w.remove_at,
                    };
                    match w.shape {
                        WallShape::Plane { point, normal } => {
                            raw.point = Some(point.to_array());
                            raw.normal = Some(normal.to_array());
                        }
                        WallShape::Rectangle {
                            corner,
                            edge_a,
                            edge_b,
                        } => {
                            raw.kind = RawWallKind::Rectangle;
                            raw.corner = Some(corner.to_array());
                            raw.edge_a = Some(edge_a.to_array());
                            raw.edge_b = Some(edge_b.to_array());
                        }
                        WallShape::Segment { start, end } => {
                            raw.kind = RawWallKind::Segment;
                            raw.start = Some(start.to_array());
                            raw.end = Some(end.to_array());
                        }
                    }
                    raw
                })
                .collect(),
            particles: self
                .particles
                .iter()
                .map(|p| RawParticle {
                    id: p.id,
                    position: p.position.to_array(),
                    velocity: p.velocity.to_array(),
                    angular_velocity: p.angular_velocity.to_array(),
                    radius: p.radius,
                    material: material_name(p.material),
                    species: self.species.get(p.species).cloned(),
                    band: p.band,
                })
                .collect(),
            periodic: self.periodic.map(|p| RawPeriodic {
                axis: RawAxis::from_index(p.axis),
                min: p.min,
                max: p.max,
            }),
            gas: self.gas.as_ref().map(|g| {
                let face = |k: usize| match g.faces[k] {
                    GasBoundary::Wall => RawGasBoundary::Wall,
                    GasBoundary::Outflow => RawGasBoundary::Outflow,
                    GasBoundary::Periodic => RawGasBoundary::Periodic,
                };
                RawGas {
                    enabled: g.enabled,
                    start_time: g.start_time,
                    origin: g.origin.to_array(),
                    cells: g.cells.map(|n| n as u64),
                    cell_size: g.cell_size,
                    x_min: face(0),
                    x_max: face(1),
                    y_min: face(2),
                    y_max: face(3),
                    z_min: face(4),
                    z_max: face(5),
                    viscosity: g.viscosity,
                    temperature: g.temperature,
                    pressure: g.pressure,
                    molar_mass: g.molar_mass,
                    blocked: g.blocked.iter().map(raw_box).collect(),
                    coupling_interval: g.coupling_interval,
                    punch_wall: g.punch_wall.map(|k| k as u64),
                }
            }),
            die: self.die.as_ref().map(raw_box),
            output: RawOutput {
                trace: self.output.trace.clone(),
                trace_interval: self.output.trace_interval,
                sample_interval: self.output.sample_interval,
                checkpoint_interval: Some(self.output.checkpoint_interval),
                snapshot_interval: self.output.snapshot_interval,
                vtk: self.output.vtk,
            },
            settle: self.settle.as_ref().map(|s| RawSettle {
                rest_speed: s.rest_speed,
                max_time: s.max_time,
                check_interval: s.check_interval,
                bands: s.bands,
                absent_walls: s.absent_walls.iter().map(|&k| k as u64).collect(),
            }),
            stop: self.stop.map(|s| RawStop {
                not_before: s.not_before,
                window: s.window,
                die_rest_speed: s.die_rest_speed,
            }),
        }
    }

    /// The fully resolved case as TOML: every default written out, so the
    /// file alone reproduces the run. It parses back to an equal `Case`, bit
    /// for bit (floats are written in Rust's shortest round-trip form).
    ///
    /// Particle ids and the seed are written as TOML integers, which are
    /// signed 64-bit: values above `i64::MAX` (never produced by parsing)
    /// would not read back.
    pub fn to_toml(&self) -> String {
        write_toml(&self.to_raw())
    }
}

fn raw_box(b: &Aabb) -> RawBox {
    RawBox {
        min: b.min.to_array(),
        max: b.max.to_array(),
    }
}

/// Hand-written emitter rather than `toml::to_string`: the layout follows
/// the schema in `docs/spec/interface.md` (scalars, then one table per entry), and
/// floats use exponent form where that is shorter (`1e30` instead of 31
/// digits), which the toml crate does not do. `RawCase` is written field by
/// field; the round-trip tests catch a field left out.
fn write_toml(raw: &RawCase) -> String {
    let mut w = TomlWriter::default();
    w.line("# diefill case: fully resolved (every default written out).");
    w.str(
        "dimension",
        match raw.dimension {
            RawDimension::Two => "2d",
            RawDimension::Three => "3d",
        },
    );
    w.vec("gravity", raw.gravity);
    w.f64("time_step_fraction", raw.time_step_fraction);
    w.f64("end_time", raw.end_time);
    w.int("seed", raw.seed);

    w.table("[damping]");
    w.f64("particle_particle", raw.damping.particle_particle);
    w.f64("particle_wall", raw.damping.particle_wall);

    for m in &raw.materials {
        w.table("[[materials]]");
        w.str("name", &m.name);
        w.f64("youngs_modulus", m.youngs_modulus);
        w.f64("poisson_ratio", m.poisson_ratio);
        w.f64("density", m.density);
        w.f64("friction", m.friction);
        w.f64("surface_energy", m.surface_energy);
    }

    for wall in &raw.walls {
        w.table("[[walls]]");
        w.str("kind", wall.kind.as_str());
        for (key, value) in [
            ("point", wall.point),
            ("normal", wall.normal),
            ("corner", wall.corner),
            ("edge_a", wall.edge_a),
            ("edge_b", wall.edge_b),
            ("start", wall.start),
            ("end", wall.end),
        ] {
            if let Some(v) = value {
                w.vec(key, v);
            }
        }
        w.str("material", &wall.material);
        w.vec("velocity", wall.velocity);
        w.f64("start_time", wall.start_time);
        w.f64("stop_time", wall.stop_time);
        w.f64("remove_at", wall.remove_at);
    }

    for p in &raw.particles {
        w.table("[[particles]]");
        w.int("id", p.id);
        w.vec("position", p.position);
        w.vec("velocity", p.velocity);
        w.vec("angular_velocity", p.angular_velocity);
        w.f64("radius", p.radius);
        w.str("material", &p.material);
        if let Some(sp) = &p.species {
            w.str("species", sp);
        }
        w.int("band", p.band as u64);
    }

    if let Some(p) = &raw.periodic {
        w.table("[periodic]");
        w.str("axis", AXES[p.axis.index()]);
        w.f64("min", p.min);
        w.f64("max", p.max);
    }

    if let Some(g) = &raw.gas {
        w.table("[gas]");
        w.bool("enabled", g.enabled);
        w.f64("start_time", g.start_time);
        w.vec("origin", g.origin);
        w.line(&format!(
            "cells = [{}, {}, {}]",
            g.cells[0], g.cells[1], g.cells[2]
        ));
        w.f64("cell_size", g.cell_size);
        for (key, face) in [
            ("x_min", g.x_min),
            ("x_max", g.x_max),
            ("y_min", g.y_min),
            ("y_max", g.y_max),
            ("z_min", g.z_min),
            ("z_max", g.z_max),
        ] {
            w.str(key, face_keyword(face));
        }
        w.f64("viscosity", g.viscosity);
        w.f64("temperature", g.temperature);
        w.f64("pressure", g.pressure);
        w.f64("molar_mass", g.molar_mass);
        if let Some(n) = g.coupling_interval {
            w.line(&format!("coupling_interval = {n}"));
        }
        if let Some(k) = g.punch_wall {
            w.line(&format!("punch_wall = {k}"));
        }
        for b in &g.blocked {
            w.table("[[gas.blocked]]");
            w.vec("min", b.min);
            w.vec("max", b.max);
        }
    }

    if let Some(d) = &raw.die {
        w.table("[die]");
        w.vec("min", d.min);
        w.vec("max", d.max);
    }

    let o = &raw.output;
    w.table("[output]");
    let trace: Vec<String> = o.trace.iter().map(u64::to_string).collect();
    w.line(&format!("trace = [{}]", trace.join(", ")));
    w.int("trace_interval", o.trace_interval);
    w.f64("sample_interval", o.sample_interval);
    if let Some(c) = o.checkpoint_interval {
        w.f64("checkpoint_interval", c);
    }
    w.f64("snapshot_interval", o.snapshot_interval);
    w.bool("vtk", o.vtk);
    if let Some(st) = &raw.settle {
        w.table("[settle]");
        w.f64("rest_speed", st.rest_speed);
        w.f64("max_time", st.max_time);
        w.f64("check_interval", st.check_interval);
        w.int("bands", st.bands as u64);
        if !st.absent_walls.is_empty() {
            let k: Vec<String> = st.absent_walls.iter().map(u64::to_string).collect();
            w.line(&format!("absent_walls = [{}]", k.join(", ")));
        }
    }
    if let Some(st) = &raw.stop {
        w.table("[stop]");
        w.f64("not_before", st.not_before);
        w.f64("window", st.window);
        w.f64("die_rest_speed", st.die_rest_speed);
    }
    w.out
}

/// Minimal line-oriented TOML writer for [`write_toml`]. Keys are fixed
/// identifiers, so only string values need escaping.
#[derive(Default)]
struct TomlWriter {
    out: String,
}

impl TomlWriter {
    fn line(&mut self, text: &str) {
        self.out.push_str(text);
        self.out.push('\n');
    }
    fn table(&mut self, header: &str) {
        self.out.push('\n');
        self.line(header);
    }
    fn f64(&mut self, key: &str, v: f64) {
        let _ = writeln!(self.out, "{key} = {}", fmt_f64(v));
    }
    fn vec(&mut self, key: &str, v: RawVec3) {
        let _ = writeln!(self.out, "{key} = {}", fmt_vec(v));
    }
    fn int(&mut self, key: &str, v: u64) {
        let _ = writeln!(self.out, "{key} = {v}");
    }
    fn bool(&mut self, key: &str, v: bool) {
        let _ = writeln!(self.out, "{key} = {v}");
    }
    fn str(&mut self, key: &str, v: &str) {
        let _ = writeln!(self.out, "{key} = {}", fmt_str(v));
    }
}
