//! ParaView files (VTK XML formats, version 1.0, little endian, UInt64
//! headers).
//!
//! - particles: PolyData (`.vtp`), one vertex per particle, with point
//!   arrays `id`, `radius`, `velocity` (synchronised with the positions),
//!   `species`, `band`, `force` (sum of contact forces incl. damping) and
//!   `fluid_force`; show them with a Glyph filter (sphere, scale by
//!   `radius`, scale factor 2);
//! - walls: PolyData, segments (2-D) as lines, rectangles as quads, planes
//!   as a line (2-D) or a quad (3-D) spanning twice the scene, each at its
//!   position at the frame's time (removed walls left out), with cell
//!   array `wall` (index in the case);
//! - gas: ImageData (`.vti`) with the cell fields of a
//!   [`GasFrame`](crate::output::field::GasFrame) as cell data;
//! - time series: `.pvd` collections listing each frame's file and time.
//!
//! Arrays are written inline, base64-encoded with a UInt64 byte-count
//! header ([`Encoding::Base64`], the default: a real XML file any XML
//! parser reads), or as ASCII text ([`Encoding::Ascii`]). Every file
//! carries its time as the field array `TimeValue`.

use crate::dem::dim::Dim;
use crate::dem::world::World;
use crate::geometry::wall::Shape;
use crate::output::atomic::write_atomic;
use crate::output::field::GasFrame;
use crate::output::render::RenderError;
use base64::Engine as _;
use glam::DVec3;
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

/// How data arrays are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// Inline base64 of a UInt64 byte count followed by the raw bytes.
    #[default]
    Base64,
    /// Decimal text (shortest round-trip form).
    Ascii,
}

/// A number type of a VTK data array.
pub trait VtkScalar: Copy {
    const TYPE: &'static str;
    fn push_le(self, out: &mut Vec<u8>);
    fn push_text(self, out: &mut String);
}

impl VtkScalar for f64 {
    const TYPE: &'static str = "Float64";
    fn push_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn push_text(self, out: &mut String) {
        let _ = write!(out, "{self:?}");
    }
}

impl VtkScalar for i32 {
    const TYPE: &'static str = "Int32";
    fn push_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn push_text(self, out: &mut String) {
        let _ = write!(out, "{self}");
    }
}

impl VtkScalar for i64 {
    const TYPE: &'static str = "Int64";
    fn push_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn push_text(self, out: &mut String) {
        let _ = write!(out, "{self}");
    }
}

impl VtkScalar for u8 {
    const TYPE: &'static str = "UInt8";
    fn push_le(self, out: &mut Vec<u8>) {
        out.push(self);
    }
    fn push_text(self, out: &mut String) {
        let _ = write!(out, "{self}");
    }
}

/// Builds VTK XML text, reusing its buffers from file to file.
#[derive(Debug, Default)]
pub struct VtkWriter {
    pub encoding: Encoding,
    text: String,
    bytes: Vec<u8>,
    points: Vec<DVec3>,
    /// Storage indices in id order (the particle file lists particles by id,
    /// whatever the storage order).
    order: Vec<usize>,
}

const HEADER: &str = "<?xml version=\"1.0\"?>\n";

fn vtk_open(out: &mut String, kind: &str) {
    out.push_str(HEADER);
    let _ = writeln!(
        out,
        "<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    );
}

/// XML-escape an attribute value.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            _ => o.push(c),
        }
    }
    o
}

impl VtkWriter {
    pub fn new(encoding: Encoding) -> Self {
        VtkWriter {
            encoding,
            ..Default::default()
        }
    }

    /// Append one `<DataArray>` of `components` values per tuple.
    fn array<T: VtkScalar>(
        &mut self,
        name: &str,
        components: usize,
        values: impl Iterator<Item = T>,
    ) {
        let fmt = match self.encoding {
            Encoding::Base64 => "binary",
            Encoding::Ascii => "ascii",
        };
        let _ = write!(
            self.text,
            "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{components}\" format=\"{fmt}\">",
            T::TYPE,
            escape(name)
        );
        match self.encoding {
            Encoding::Base64 => {
                self.bytes.clear();
                self.bytes.extend_from_slice(&[0u8; 8]);
                for v in values {
                    v.push_le(&mut self.bytes);
                }
                let n = (self.bytes.len() - 8) as u64;
                self.bytes[..8].copy_from_slice(&n.to_le_bytes());
                base64::engine::general_purpose::STANDARD
                    .encode_string(&self.bytes, &mut self.text);
            }
            Encoding::Ascii => {
                let mut first = true;
                for v in values {
                    if !first {
                        self.text.push(' ');
                    }
                    first = false;
                    v.push_text(&mut self.text);
                }
            }
        }
        self.text.push_str("</DataArray>\n");
    }

    fn time_field(&mut self, t: f64) {
        self.text.push_str("<FieldData>\n");
        let _ = writeln!(
            self.text,
            "<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{t:?}</DataArray>"
        );
        self.text.push_str("</FieldData>\n");
    }

    /// The particles of `w` as PolyData vertices, in id order.
    pub fn particles<D: Dim>(&mut self, w: &World<D>) -> &str {
        let p = &w.particles;
        let n = p.len();
        let mut order = std::mem::take(&mut self.order);
        order.clear();
        order.extend(0..n);
        order.sort_unstable_by_key(|&i| p.id[i]);
        let ord = &order;
        self.text.clear();
        vtk_open(&mut self.text, "PolyData");
        self.text.push_str("<PolyData>\n");
        self.time_field(w.time);
        let _ = writeln!(
            self.text,
            "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
        );
        self.text
            .push_str("<PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
        self.array("id", 1, ord.iter().map(|&i| p.id[i] as i64));
        self.array("radius", 1, ord.iter().map(|&i| p.radius[i]));
        self.array(
            "velocity",
            3,
            ord.iter()
                .flat_map(|&i| D::to3(w.synchronised_velocity(i)).to_array()),
        );
        self.array("species", 1, ord.iter().map(|&i| p.species[i] as i32));
        self.array("band", 1, ord.iter().map(|&i| p.band[i] as i32));
        self.array(
            "force",
            3,
            ord.iter().flat_map(|&i| D::to3(p.force[i]).to_array()),
        );
        self.array(
            "fluid_force",
            3,
            ord.iter()
                .flat_map(|&i| D::to3(p.fluid_force[i]).to_array()),
        );
        self.text.push_str("</PointData>\n<Points>\n");
        self.array(
            "Points",
            3,
            ord.iter().flat_map(|&i| D::to3(p.pos[i]).to_array()),
        );
        self.text.push_str("</Points>\n<Verts>\n");
        self.array("connectivity", 1, 0..n as i64);
        self.array("offsets", 1, 1..=n as i64);
        self.text
            .push_str("</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n");
        self.order = order;
        &self.text
    }

    /// The walls of `w` at its time, as lines and quads.
    pub fn walls<D: Dim>(&mut self, w: &World<D>) -> &str {
        let t = w.time;
        let three_d = D::NAME == "3d";
        // Scene box for the extent of planes.
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for x in &w.particles.pos {
            let x = D::to3(*x);
            lo = lo.min(x);
            hi = hi.max(x);
        }
        for wall in &w.walls {
            let s = D::to3(wall.displacement(t));
            match wall.shape {
                Shape::Plane { point, .. } => {
                    lo = lo.min(D::to3(point) + s);
                    hi = hi.max(D::to3(point) + s);
                }
                Shape::Segment { start, end } => {
                    for v in [start, end] {
                        lo = lo.min(D::to3(v) + s);
                        hi = hi.max(D::to3(v) + s);
                    }
                }
                Shape::Rectangle {
                    corner,
                    edge_a,
                    edge_b,
                } => {
                    let (c, a, b) = (D::to3(corner) + s, D::to3(edge_a), D::to3(edge_b));
                    for v in [c, c + a, c + b, c + a + b] {
                        lo = lo.min(v);
                        hi = hi.max(v);
                    }
                }
            }
        }
        if !lo.is_finite() {
            (lo, hi) = (DVec3::ZERO, DVec3::ZERO);
        }
        let centre = 0.5 * (lo + hi);
        let span = (hi - lo).length().max(1e-3);
        let mut lines: Vec<(usize, usize, i32)> = vec![];
        let mut quads: Vec<(usize, i32)> = vec![];
        self.points.clear();
        for (k, wall) in w.walls.iter().enumerate() {
            if !wall.present(t) {
                continue;
            }
            let s = D::to3(wall.displacement(t));
            let base = self.points.len();
            match wall.shape {
                Shape::Plane { point, normal } => {
                    let (p0, nn) = (D::to3(point) + s, D::to3(normal).normalize_or_zero());
                    // Foot of the scene centre on the plane.
                    let foot = centre - nn * (centre - p0).dot(nn);
                    if three_d {
                        let u = nn.any_orthonormal_vector();
                        let v = nn.cross(u);
                        let (u, v) = (u * span, v * span);
                        self.points.extend([
                            foot - u - v,
                            foot + u - v,
                            foot + u + v,
                            foot - u + v,
                        ]);
                        quads.push((base, k as i32));
                    } else {
                        let d = DVec3::new(-nn.y, nn.x, 0.0) * span;
                        self.points.extend([foot - d, foot + d]);
                        lines.push((base, base + 1, k as i32));
                    }
                }
                Shape::Segment { start, end } => {
                    self.points.extend([D::to3(start) + s, D::to3(end) + s]);
                    lines.push((base, base + 1, k as i32));
                }
                Shape::Rectangle {
                    corner,
                    edge_a,
                    edge_b,
                } => {
                    let (c, a, b) = (D::to3(corner) + s, D::to3(edge_a), D::to3(edge_b));
                    self.points.extend([c, c + a, c + a + b, c + b]);
                    quads.push((base, k as i32));
                }
            }
        }
        let points = std::mem::take(&mut self.points);
        self.text.clear();
        vtk_open(&mut self.text, "PolyData");
        self.text.push_str("<PolyData>\n");
        self.time_field(t);
        let _ = writeln!(
            self.text,
            "<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">",
            points.len(),
            lines.len(),
            quads.len()
        );
        // Cell data: lines first, then polys (VTK's cell order).
        self.text.push_str("<CellData Scalars=\"wall\">\n");
        self.array(
            "wall",
            1,
            lines.iter().map(|l| l.2).chain(quads.iter().map(|q| q.1)),
        );
        self.text.push_str("</CellData>\n<Points>\n");
        self.array("Points", 3, points.iter().flat_map(|x| x.to_array()));
        self.text.push_str("</Points>\n<Lines>\n");
        self.array(
            "connectivity",
            1,
            lines.iter().flat_map(|l| [l.0 as i64, l.1 as i64]),
        );
        self.array("offsets", 1, (1..=lines.len() as i64).map(|k| 2 * k));
        self.text.push_str("</Lines>\n<Polys>\n");
        self.array(
            "connectivity",
            1,
            quads
                .iter()
                .flat_map(|q| (0..4).map(move |j| (q.0 + j) as i64)),
        );
        self.array("offsets", 1, (1..=quads.len() as i64).map(|k| 4 * k));
        self.text
            .push_str("</Polys>\n</Piece>\n</PolyData>\n</VTKFile>\n");
        self.points = points;
        &self.text
    }

    /// A gas frame as ImageData with its fields as cell data.
    pub fn image(&mut self, gas: &GasFrame, time: f64) -> Result<&str, RenderError> {
        gas.check()?;
        let g = &gas.grid;
        let [nx, ny, nz] = g.cells;
        let h = g.cell_size;
        let [ox, oy, oz] = g.origin;
        self.text.clear();
        vtk_open(&mut self.text, "ImageData");
        let _ = writeln!(
            self.text,
            "<ImageData WholeExtent=\"0 {nx} 0 {ny} 0 {nz}\" Origin=\"{ox:?} {oy:?} {oz:?}\" Spacing=\"{h:?} {h:?} {h:?}\">"
        );
        self.time_field(time);
        let _ = writeln!(self.text, "<Piece Extent=\"0 {nx} 0 {ny} 0 {nz}\">");
        self.text
            .push_str("<PointData>\n</PointData>\n<CellData>\n");
        for f in gas.fields {
            self.array(f.name, f.components, f.values.iter().copied());
        }
        self.text
            .push_str("</CellData>\n</Piece>\n</ImageData>\n</VTKFile>\n");
        Ok(&self.text)
    }
}

/// One entry of a `.pvd` collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    pub step: u64,
    pub time: f64,
    /// File name relative to the collection.
    pub file: String,
}

/// A `.pvd` time collection, rewritten after every frame so ParaView can
/// open a run in progress. Entries are keyed by step: a resumed run that
/// repeats frames replaces them.
#[derive(Debug, Clone, PartialEq)]
pub struct Pvd {
    pub path: PathBuf,
    pub entries: Vec<PvdEntry>,
}

/// Value of attribute `name` in one line of XML we wrote.
fn attribute<'a>(line: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let a = line.find(&key)? + key.len();
    let b = line[a..].find('"')? + a;
    Some(&line[a..b])
}

impl Pvd {
    /// The collection at `path`, with the entries of an existing file
    /// (written by [`Pvd::write`]) if there is one.
    pub fn load_or_new(path: &Path) -> Pvd {
        let mut entries = vec![];
        if let Ok(text) = std::fs::read_to_string(path) {
            for line in text.lines().filter(|l| l.contains("<DataSet")) {
                let time = attribute(line, "timestep").and_then(|s| s.parse().ok());
                let file = attribute(line, "file");
                let step = file
                    .and_then(|f| f.rsplit('_').next())
                    .and_then(|s| s.split('.').next())
                    .and_then(|s| s.parse().ok());
                if let (Some(time), Some(file), Some(step)) = (time, file, step) {
                    entries.push(PvdEntry {
                        step,
                        time,
                        file: file.to_string(),
                    });
                }
            }
        }
        Pvd {
            path: path.to_path_buf(),
            entries,
        }
    }

    /// Add (or replace) the entry of `step`, keeping step order.
    pub fn insert(&mut self, step: u64, time: f64, file: &str) {
        let e = PvdEntry {
            step,
            time,
            file: file.to_string(),
        };
        match self.entries.binary_search_by_key(&step, |e| e.step) {
            Ok(k) => self.entries[k] = e,
            Err(k) => self.entries.insert(k, e),
        }
    }

    pub fn to_xml(&self) -> String {
        let mut s = String::from(HEADER);
        s.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n");
        for e in &self.entries {
            let _ = writeln!(
                s,
                "<DataSet timestep=\"{:?}\" group=\"\" part=\"0\" file=\"{}\"/>",
                e.time,
                escape(&e.file)
            );
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        s
    }

    pub fn write(&self) -> io::Result<()> {
        write_atomic(&self.path, self.to_xml().as_bytes())
    }
}

/// File name of a frame: `{stem}_{step:010}.{ext}`.
pub fn frame_file(stem: &str, step: u64, ext: &str) -> String {
    format!("{stem}_{step:010}.{ext}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::field::{CellField, CellGrid};
    use crate::output::testkit::*;
    use roxmltree::{Document, Node};

    const MM: f64 = 1e-3;

    /// An independent reader: the values of the `DataArray` called `name`
    /// under `parent`, decoded from base64 (checking the UInt64 byte
    /// count) or parsed from ASCII, as f64.
    fn read_array(parent: Node, name: &str) -> (usize, Vec<f64>) {
        let a = parent
            .descendants()
            .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name))
            .unwrap_or_else(|| panic!("no array {name}"));
        let comps: usize = a
            .attribute("NumberOfComponents")
            .unwrap_or("1")
            .parse()
            .unwrap();
        let ty = a.attribute("type").unwrap();
        let text = a.text().unwrap_or("").trim();
        let values = match a.attribute("format").unwrap() {
            "ascii" => text
                .split_whitespace()
                .map(|s| s.parse().unwrap())
                .collect(),
            "binary" => {
                let bytes = base64::engine::general_purpose::STANDARD
                    .decode(text)
                    .unwrap();
                let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
                let data = &bytes[8..];
                assert_eq!(n, data.len(), "{name}: header byte count");
                match ty {
                    "Float64" => data
                        .chunks(8)
                        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                        .collect(),
                    "Int64" => data
                        .chunks(8)
                        .map(|c| i64::from_le_bytes(c.try_into().unwrap()) as f64)
                        .collect(),
                    "Int32" => data
                        .chunks(4)
                        .map(|c| i32::from_le_bytes(c.try_into().unwrap()) as f64)
                        .collect(),
                    other => panic!("type {other}"),
                }
            }
            f => panic!("format {f}"),
        };
        (comps, values)
    }

    fn piece<'a>(doc: &'a Document) -> Node<'a, 'a> {
        doc.descendants().find(|n| n.has_tag_name("Piece")).unwrap()
    }

    /// Particles round-trip through a real XML parser in both encodings:
    /// counts, positions, radii, synchronised velocities, species, bands,
    /// ids, forces and the time.
    #[test]
    fn particles_round_trip() {
        let mut a = p2(2.0 * MM, 3.0 * MM, 0.5 * MM, "a");
        a.v = [0.1, -0.2, 0.0];
        a.band = 3;
        let b = p2(4.0 * MM, 3.0 * MM, 0.25 * MM, "b");
        let c = p2(6.0 * MM, 1.0 * MM, 0.3 * MM, "a");
        let (mut w, _) = world2(&[a, b, c], &[]);
        w.time = 1.25e-3;
        w.particles.force[1] = glam::DVec2::new(1e-4, -2e-4);
        for enc in [Encoding::Base64, Encoding::Ascii] {
            let mut vw = VtkWriter::new(enc);
            let text = vw.particles(&w).to_string();
            let doc = Document::parse(&text).unwrap();
            let root = doc.root_element();
            assert_eq!(root.attribute("type"), Some("PolyData"));
            assert_eq!(root.attribute("header_type"), Some("UInt64"));
            let pc = piece(&doc);
            assert_eq!(pc.attribute("NumberOfPoints"), Some("3"));
            assert_eq!(pc.attribute("NumberOfVerts"), Some("3"));
            let (k, pts) = read_array(pc, "Points");
            assert_eq!((k, pts.len()), (3, 9));
            assert_eq!(&pts[..3], &[2.0 * MM, 3.0 * MM, 0.0]);
            assert_eq!(
                read_array(pc, "radius").1,
                vec![0.5 * MM, 0.25 * MM, 0.3 * MM]
            );
            let (k, v) = read_array(pc, "velocity");
            assert_eq!(k, 3);
            let v0 = w.synchronised_velocity(0);
            assert_eq!(&v[..3], &[v0.x, v0.y, 0.0]);
            assert_eq!(read_array(pc, "species").1, vec![0.0, 1.0, 0.0]);
            assert_eq!(read_array(pc, "band").1, vec![3.0, 0.0, 0.0]);
            assert_eq!(read_array(pc, "id").1, vec![0.0, 1.0, 2.0]);
            assert_eq!(&read_array(pc, "force").1[3..6], &[1e-4, -2e-4, 0.0]);
            assert_eq!(read_array(pc, "connectivity").1, vec![0.0, 1.0, 2.0]);
            assert_eq!(read_array(pc, "offsets").1, vec![1.0, 2.0, 3.0]);
            let field = doc
                .descendants()
                .find(|n| n.has_tag_name("FieldData"))
                .unwrap();
            assert_eq!(read_array(field, "TimeValue").1, vec![1.25e-3]);
        }
    }

    /// Walls: 2-D segments and a plane as lines at their displaced
    /// positions, a removed wall left out; 3-D rectangles and a plane as
    /// quads.
    #[test]
    fn walls_round_trip() {
        let walls = vec![
            segment([0.0, 0.0], [0.01, 0.0], "velocity = [0.0, 1.0, 0.0]\n"),
            segment([0.0, 0.005], [0.01, 0.005], "remove_at = 1.0e-3\n"),
            "kind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [1.0, 0.0, 0.0]\nmaterial = \"steel\"\n".into(),
        ];
        let (mut w, _) = world2(&[p2(5.0 * MM, 2.0 * MM, 0.5 * MM, "a")], &walls);
        w.time = 2e-3;
        let mut vw = VtkWriter::new(Encoding::Base64);
        let text = vw.walls(&w).to_string();
        let doc = Document::parse(&text).unwrap();
        let pc = piece(&doc);
        assert_eq!(pc.attribute("NumberOfLines"), Some("2"));
        assert_eq!(pc.attribute("NumberOfPolys"), Some("0"));
        let (_, pts) = read_array(pc, "Points");
        assert_eq!(pts.len(), 12);
        assert_eq!(&pts[..6], &[0.0, 2e-3, 0.0, 0.01, 2e-3, 0.0]);
        // The plane x = 0 is a vertical line.
        assert_eq!((pts[6], pts[9]), (0.0, 0.0));
        assert!(pts[10] > pts[7]);
        assert_eq!(read_array(pc, "wall").1, vec![0.0, 2.0]);
        let lines = pc.children().find(|n| n.has_tag_name("Lines")).unwrap();
        assert_eq!(read_array(lines, "offsets").1, vec![2.0, 4.0]);

        let rect = "kind = \"rectangle\"\ncorner = [0.0, 0.0, 0.0]\nedge_a = [0.01, 0.0, 0.0]\nedge_b = [0.0, 0.0, 0.003]\nmaterial = \"steel\"\n".to_string();
        let plane = "kind = \"plane\"\npoint = [0.0, 0.0, 0.003]\nnormal = [0.0, 0.0, -1.0]\nmaterial = \"steel\"\n".to_string();
        let mut q = p2(5.0 * MM, 2.0 * MM, 0.5 * MM, "a");
        q.x[2] = 1.5 * MM;
        let (w3, _) = world3(&[q], &[rect, plane]);
        let text = vw.walls(&w3).to_string();
        let doc = Document::parse(&text).unwrap();
        let pc = piece(&doc);
        assert_eq!(pc.attribute("NumberOfPolys"), Some("2"));
        assert_eq!(pc.attribute("NumberOfLines"), Some("0"));
        let polys = pc.children().find(|n| n.has_tag_name("Polys")).unwrap();
        assert_eq!(read_array(polys, "connectivity").1.len(), 8);
        let (_, pts) = read_array(pc, "Points");
        assert_eq!(&pts[6..9], &[0.01, 0.0, 0.003]);
        // The plane's quad lies in z = 3 mm.
        for k in 4..8 {
            assert!((pts[3 * k + 2] - 0.003).abs() < 1e-15);
        }
    }

    /// Gas cell fields as ImageData: extents, origin, spacing, and each
    /// cell array's components and values.
    #[test]
    fn image_data_round_trip() {
        let grid = CellGrid {
            origin: [0.002, 0.002, 0.0],
            cell_size: 5e-4,
            cells: [4, 3, 2],
        };
        let p: Vec<f64> = (0..24).map(|k| 101325.0 + k as f64).collect();
        let u: Vec<f64> = (0..72).map(|k| 0.01 * k as f64).collect();
        let fields = [
            CellField {
                name: "pressure",
                unit: "Pa",
                components: 1,
                values: &p,
            },
            CellField {
                name: "velocity",
                unit: "m/s",
                components: 3,
                values: &u,
            },
        ];
        let g = GasFrame {
            grid,
            fields: &fields,
        };
        for enc in [Encoding::Base64, Encoding::Ascii] {
            let mut vw = VtkWriter::new(enc);
            let text = vw.image(&g, 0.5).unwrap().to_string();
            let doc = Document::parse(&text).unwrap();
            let img = doc
                .descendants()
                .find(|n| n.has_tag_name("ImageData"))
                .unwrap();
            assert_eq!(img.attribute("WholeExtent"), Some("0 4 0 3 0 2"));
            let o: Vec<f64> = img
                .attribute("Origin")
                .unwrap()
                .split(' ')
                .map(|s| s.parse().unwrap())
                .collect();
            assert_eq!(o, vec![0.002, 0.002, 0.0]);
            assert_eq!(img.attribute("Spacing"), Some("0.0005 0.0005 0.0005"));
            let cd = doc
                .descendants()
                .find(|n| n.has_tag_name("CellData"))
                .unwrap();
            assert_eq!(read_array(cd, "pressure"), (1, p.clone()));
            assert_eq!(read_array(cd, "velocity"), (3, u.clone()));
        }
        let bad = [CellField {
            name: "p",
            unit: "",
            components: 1,
            values: &p[..5],
        }];
        let g = GasFrame { grid, fields: &bad };
        assert!(VtkWriter::new(Encoding::Ascii).image(&g, 0.0).is_err());
    }

    /// A collection written, parsed by an XML parser and read back; a
    /// repeated step replaces its entry.
    #[test]
    fn pvd_round_trip_and_resume() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("particles.pvd");
        let mut c = Pvd::load_or_new(&path);
        c.insert(200, 2e-4, &frame_file("particles", 200, "vtp"));
        c.insert(100, 1e-4, &frame_file("particles", 100, "vtp"));
        c.write().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let doc = Document::parse(&text).unwrap();
        let sets: Vec<(f64, String)> = doc
            .descendants()
            .filter(|n| n.has_tag_name("DataSet"))
            .map(|n| {
                (
                    n.attribute("timestep").unwrap().parse().unwrap(),
                    n.attribute("file").unwrap().to_string(),
                )
            })
            .collect();
        assert_eq!(
            sets,
            vec![
                (1e-4, "particles_0000000100.vtp".to_string()),
                (2e-4, "particles_0000000200.vtp".to_string())
            ]
        );
        let mut again = Pvd::load_or_new(&path);
        assert_eq!(again, c);
        again.insert(200, 2e-4, "particles_0000000200.vtp");
        assert_eq!(again.entries.len(), 2);
    }
}
