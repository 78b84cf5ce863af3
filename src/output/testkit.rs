//! Small worlds for the picture and ParaView tests.

use crate::case::{Case, parse_case};
use crate::dem::dim::{Dim2, Dim3};
use crate::dem::world::World;
use std::fmt::Write;
use std::path::Path;

/// A test particle: position (m), radius, species name, band, velocity.
#[derive(Debug, Clone, Copy)]
pub struct P {
    pub x: [f64; 3],
    pub r: f64,
    pub species: &'static str,
    pub band: u32,
    pub v: [f64; 3],
}

pub fn p2(x: f64, y: f64, r: f64, species: &'static str) -> P {
    P {
        x: [x, y, 0.0],
        r,
        species,
        band: 0,
        v: [0.0; 3],
    }
}

/// A wall as explicit-level TOML lines (without the table header).
pub fn segment(a: [f64; 2], b: [f64; 2], extra: &str) -> String {
    format!(
        "kind = \"segment\"\nstart = [{:?}, {:?}, 0.0]\nend = [{:?}, {:?}, 0.0]\nmaterial = \"steel\"\n{extra}",
        a[0], a[1], b[0], b[1]
    )
}

pub fn case_text(dim: &str, particles: &[P], walls: &[String]) -> String {
    let mut s = format!(
        "dimension = \"{dim}\"\ngravity = [0.0, -9.81, 0.0]\nend_time = 1.0e-3\n\n\
         [[materials]]\nname = \"mcc\"\nyoungs_modulus = 8.7e9\npoisson_ratio = 0.3\ndensity = 1500.0\nfriction = 0.3\n\n\
         [[materials]]\nname = \"steel\"\nyoungs_modulus = 2.1e11\npoisson_ratio = 0.29\ndensity = 7800.0\nfriction = 0.3\n"
    );
    for w in walls {
        let _ = write!(s, "\n[[walls]]\n{w}");
    }
    for (k, q) in particles.iter().enumerate() {
        let _ = write!(
            s,
            "\n[[particles]]\nid = {k}\nposition = [{:?}, {:?}, {:?}]\nvelocity = [{:?}, {:?}, {:?}]\nradius = {:?}\nmaterial = \"mcc\"\nspecies = \"{}\"\nband = {}\n",
            q.x[0], q.x[1], q.x[2], q.v[0], q.v[1], q.v[2], q.r, q.species, q.band
        );
    }
    s
}

pub fn case(dim: &str, particles: &[P], walls: &[String]) -> Case {
    let text = case_text(dim, particles, walls);
    parse_case(&text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

pub fn world2(particles: &[P], walls: &[String]) -> (World<Dim2>, Vec<String>) {
    let c = case("2d", particles, walls);
    (World::from_case(&c), c.species.clone())
}

pub fn world3(particles: &[P], walls: &[String]) -> (World<Dim3>, Vec<String>) {
    let c = case("3d", particles, walls);
    (World::from_case(&c), c.species.clone())
}

/// The built-in 2-D settling heap (504 discs in a 12 mm box).
pub fn heap() -> (World<Dim2>, Vec<String>) {
    let e = crate::presets::find("settling-heap-2d").expect("preset");
    let c = parse_case(&e.text, Path::new("heap.toml")).unwrap();
    (World::from_case(&c), c.species.clone())
}

/// RGB of a pixel.
pub fn rgb(p: &tiny_skia::Pixmap, x: f32, y: f32) -> (u8, u8, u8) {
    let c = p.pixel(x as u32, y as u32).expect("inside the image");
    (c.red(), c.green(), c.blue())
}

/// Number of distinct colours in an image.
pub fn distinct_colours(p: &tiny_skia::Pixmap) -> usize {
    let mut v: Vec<u32> = p
        .pixels()
        .iter()
        .map(|c| u32::from_le_bytes([c.red(), c.green(), c.blue(), 0]))
        .collect();
    v.sort_unstable();
    v.dedup();
    v.len()
}

/// Save a test picture under `$DIEFILL_TEST_PICTURES` (if set), to look at.
pub fn keep(cv: &crate::output::render::Canvas, name: &str) {
    if let Some(d) = std::env::var_os("DIEFILL_TEST_PICTURES") {
        let d = std::path::PathBuf::from(d);
        std::fs::create_dir_all(&d).unwrap();
        cv.save_png(&d.join(format!("{name}.png"))).unwrap();
    }
}
