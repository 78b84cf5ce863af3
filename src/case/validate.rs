//! Phase two of reading a case: check every value of a [`RawCase`] and build
//! the typed [`Case`], or say exactly what is wrong.
//!
//! Every error names the file, the field (as a path such as
//! `particles[3].radius`, with list positions counted from 0 in file order)
//! and what is allowed, so that a script generating case files can be fixed
//! without reading this code. Validation stops at the first error: the CLI
//! prints one message, and later checks may depend on earlier ones (the
//! overlap test needs valid radii).
//!
//! Checks that relate many particles to each other (overlapping start
//! positions) use a hash grid and never compare all pairs, because cases
//! hold hundreds of thousands of particles.
//!
//! The reverse direction, [`Case::to_toml`], writes the fully resolved case
//! (every default spelt out) that `diefill run` stores as `DIR/case.toml`.

use super::raw::{
    RawAxis, RawBox, RawCase, RawDamping, RawDimension, RawGas, RawGasBoundary, RawMaterial,
    RawOutput, RawParticle, RawPeriodic, RawSettle, RawStop, RawVec3, RawWall, RawWallKind,
};
use super::{
    Aabb, Case, Damping, Dimension, GasBoundary, GasSpec, Material, OutputSpec, ParticleSpec,
    Periodic, SettleSpec, StopSpec, WallShape, WallSpec,
};
use glam::DVec3;
use std::collections::HashMap;
use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};

/// Overlap tolerated at the start, as a fraction of the smaller radius
/// (particle pairs) or of the particle's radius (walls). Generators place
/// touching spheres with rounding error; anything deeper would start the run
/// with a spurious elastic explosion.
pub const START_OVERLAP_TOLERANCE: f64 = 1e-3;

/// Two rectangle edges whose directions differ by less than this many radians
/// (sine of the angle) count as parallel: the rectangle would have no area
/// and no usable normal.
const PARALLEL_SINE_TOLERANCE: f64 = 1e-6;

/// What is wrong with a case file.
///
/// Every variant names the file; [`CaseError::Invalid`] also names the field
/// and, where there is one, the offending value. `Display` gives the one-line
/// message the CLI prints, e.g.
/// `case.toml: particles[3].radius = -1e-5: must be > 0 (metres)`.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The file could not be read.
    #[error("{}: cannot read the case file: {source}", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid TOML, or does not fit the schema: unknown key,
    /// missing key, wrong type, unknown keyword, wrong vector length.
    #[error("{}", describe_syntax(file, *line, *column, field.as_deref(), message))]
    Syntax {
        file: PathBuf,
        /// 1-based line and column of the offending text, where known.
        line: Option<usize>,
        column: Option<usize>,
        /// Path of the key the error is at (`particles[1].colour`), where
        /// it could be located.
        field: Option<String>,
        /// The parser's description, which names the key or the allowed
        /// values.
        message: String,
    },
    /// A value is out of range or inconsistent with another one.
    #[error("{}: {field}{}: {message}", file.display(), DisplayValue(value))]
    Invalid {
        file: PathBuf,
        /// Path of the field, e.g. `walls[0].normal`.
        field: String,
        /// The offending value as written back in TOML syntax, where one
        /// value is to blame.
        value: Option<String>,
        /// What is allowed, or how to fix it.
        message: String,
    },
}

impl CaseError {
    /// The case file the error is about.
    pub fn file(&self) -> &Path {
        match self {
            CaseError::Io { file, .. }
            | CaseError::Syntax { file, .. }
            | CaseError::Invalid { file, .. } => file,
        }
    }

    /// The field path, where known.
    pub fn field(&self) -> Option<&str> {
        match self {
            CaseError::Io { .. } => None,
            CaseError::Syntax { field, .. } => field.as_deref(),
            CaseError::Invalid { field, .. } => Some(field),
        }
    }
}

/// Formats `= value` after the field of an `Invalid` error, if there is one.
struct DisplayValue<'a>(&'a Option<String>);

impl fmt::Display for DisplayValue<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(value) => write!(f, " = {value}"),
            None => Ok(()),
        }
    }
}

/// Formats a `Syntax` error as `file:line:column: field: message`, leaving
/// out whatever is unknown.
fn describe_syntax(
    file: &Path,
    line: Option<usize>,
    column: Option<usize>,
    field: Option<&str>,
    message: &str,
) -> String {
    let mut out = file.display().to_string();
    if let Some(line) = line {
        let _ = write!(out, ":{line}");
        if let Some(column) = column {
            let _ = write!(out, ":{column}");
        }
    }
    if let Some(field) = field {
        let _ = write!(out, ": {field}");
    }
    let _ = write!(out, ": {message}");
    out
}

/// Read and validate the case file at `path`.
pub fn load_case(path: &Path) -> Result<Case, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_case(&text, path)
}

/// Parse and validate case text; `file` is only used to name the file in
/// errors.
pub fn parse_case(text: &str, file: &Path) -> Result<Case, CaseError> {
    let raw: RawCase = toml::from_str(text).map_err(|err| syntax_error(file, text, &err))?;
    validate(&raw, file)
}

/// Validate an already deserialised case; `file` is only used in errors.
///
/// Public so that code which builds a [`RawCase`] itself (presets, sweeps)
/// gets exactly the checks a case file gets.
pub fn validate(raw: &RawCase, file: &Path) -> Result<Case, CaseError> {
    let dimension = match raw.dimension {
        RawDimension::Two => Dimension::Two,
        RawDimension::Three => Dimension::Three,
    };
    Checker { file, dimension }.case(raw)
}

// ---------------------------------------------------------------------------
// TOML-level errors

/// Turn a parser error into a [`CaseError::Syntax`] with line, column and,
/// where the document is syntactically valid, the key path of the error.
pub(crate) fn syntax_error(file: &Path, text: &str, err: &toml::de::Error) -> CaseError {
    let span = err.span();
    let (line, column) = match &span {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            (Some(line), Some(column))
        }
        None => (None, None),
    };
    // Schema errors (unknown key, wrong type) come from syntactically valid
    // documents, so re-parsing into the span-carrying tree succeeds and the
    // span can be mapped back to a key path.
    let field = span.as_ref().and_then(|span| {
        let doc = toml::de::DeTable::parse(text).ok()?;
        key_path(doc.get_ref(), span.start)
    });
    CaseError::Syntax {
        file: file.to_path_buf(),
        line,
        column,
        field,
        message: err.message().trim().to_string(),
    }
}

/// 1-based line and column (in characters) of byte offset `at`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let at = at.min(text.len());
    let before = text.as_bytes()[..at].iter().rposition(|&b| b == b'\n');
    let line_start = before.map_or(0, |nl| nl + 1);
    let line = text.as_bytes()[..line_start]
        .iter()
        .filter(|&&b| b == b'\n')
        .count();
    let column = text
        .get(line_start..at)
        .map_or(at - line_start, |s| s.chars().count());
    (line + 1, column + 1)
}

/// The key path (`particles[1].colour`) of the key or value whose span
/// contains byte offset `at`, if any.
///
/// The whole tree is searched: the span of a table only covers its header,
/// not its body, so containment cannot guide the descent.
fn key_path(table: &toml::de::DeTable<'_>, at: usize) -> Option<String> {
    table.iter().find_map(|(key, value)| {
        if key.span().contains(&at) {
            return Some(key.get_ref().to_string());
        }
        value_path(value, at).map(|rest| format!("{}{rest}", key.get_ref()))
    })
}

/// The rest of the path (`.key` or `[i]...`, or "" for `value` itself) to
/// offset `at` within `value`.
fn value_path(value: &toml::Spanned<toml::de::DeValue<'_>>, at: usize) -> Option<String> {
    let inner = match value.get_ref() {
        toml::de::DeValue::Table(table) => key_path(table, at).map(|path| format!(".{path}")),
        toml::de::DeValue::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(index, item)| value_path(item, at).map(|rest| format!("[{index}]{rest}"))),
        _ => None,
    };
    inner.or_else(|| value.span().contains(&at).then(String::new))
}

// ---------------------------------------------------------------------------
// Value checks

/// Formats a float so that TOML reads it back bit for bit: Rust's shortest
/// round-trip digits, in plain form (`0.3`, `1500.0`, `1e-5`) unless the
/// exponent form is much shorter (`8.7e9` rather than `8700000000.0`).
/// Non-finite values use TOML's spelling; they only occur in messages.
pub(crate) fn fmt_f64(v: f64) -> String {
    if v.is_nan() {
        return "nan".to_string();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    let plain = format!("{v:?}");
    let exponent = format!("{v:e}");
    if exponent.len() + 2 < plain.len() {
        exponent
    } else {
        plain
    }
}

fn fmt_vec(v: RawVec3) -> String {
    format!("[{}, {}, {}]", fmt_f64(v[0]), fmt_f64(v[1]), fmt_f64(v[2]))
}

/// A TOML basic string, quoted and escaped.
fn fmt_str(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// The path of a field in a list entry, e.g. `particles[3].radius`, kept
/// unformatted until an error needs it: a large case has millions of
/// fields and almost never an error.
#[derive(Clone, Copy)]
struct FieldPath {
    list: &'static str,
    index: usize,
    key: &'static str,
}

impl FieldPath {
    fn new(list: &'static str, index: usize, key: &'static str) -> Self {
        Self { list, index, key }
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}[{}].{}", self.list, self.index, self.key)
    }
}

/// Checking context: which file (for the errors) and which dimension (for
/// the 2-D rules).
struct Checker<'a> {
    file: &'a Path,
    dimension: Dimension,
}

/// Result of one check.
type Checked<T> = Result<T, CaseError>;

impl Checker<'_> {
    fn error(
        &self,
        field: impl fmt::Display,
        value: Option<String>,
        message: impl Into<String>,
    ) -> CaseError {
        CaseError::Invalid {
            file: self.file.to_path_buf(),
            field: field.to_string(),
            value,
            message: message.into(),
        }
    }

    fn bad(
        &self,
        field: impl fmt::Display + Copy,
        value: f64,
        message: impl Into<String>,
    ) -> CaseError {
        self.error(field, Some(fmt_f64(value)), message)
    }

    fn finite(&self, field: impl fmt::Display + Copy, v: f64) -> Checked<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.bad(field, v, "must be a finite number"))
        }
    }

    /// Finite and > 0; `unit` says what the number measures.
    fn positive(&self, field: impl fmt::Display + Copy, v: f64, unit: &str) -> Checked<f64> {
        if self.finite(field, v)? > 0.0 {
            Ok(v)
        } else {
            Err(self.bad(field, v, format!("must be > 0 ({unit})")))
        }
    }

    /// Finite and >= 0; `unit` says what the number measures.
    fn non_negative(&self, field: impl fmt::Display + Copy, v: f64, unit: &str) -> Checked<f64> {
        if self.finite(field, v)? >= 0.0 {
            Ok(v)
        } else {
            Err(self.bad(field, v, format!("must be >= 0 ({unit})")))
        }
    }

    fn vec3(&self, field: impl fmt::Display + Copy, v: RawVec3) -> Checked<DVec3> {
        if v.iter().all(|c| c.is_finite()) {
            Ok(DVec3::from_array(v))
        } else {
            Err(self.error(
                field,
                Some(fmt_vec(v)),
                "every component must be a finite number",
            ))
        }
    }

    /// A position, velocity or direction: in 2-D everything lies in the x–y
    /// plane, so z must be 0.
    fn planar(&self, field: impl fmt::Display + Copy, v: RawVec3) -> Checked<DVec3> {
        let out = self.vec3(field, v)?;
        if self.dimension == Dimension::Two && out.z != 0.0 {
            return Err(self.error(
                field,
                Some(fmt_vec(v)),
                "the z component must be 0 in a 2d case",
            ));
        }
        Ok(out)
    }

    fn case(&self, raw: &RawCase) -> Checked<Case> {
        let gravity = self.planar("gravity", raw.gravity)?;
        let time_step_fraction = self.finite("time_step_fraction", raw.time_step_fraction)?;
        if !(time_step_fraction > 0.0 && time_step_fraction <= 1.0) {
            return Err(self.bad(
                "time_step_fraction",
                time_step_fraction,
                "must be in (0, 1] (fraction of the Rayleigh time step)",
            ));
        }
        let end_time = self.positive("end_time", raw.end_time, "seconds")?;
        let damping = self.damping(&raw.damping)?;
        let materials = self.materials(&raw.materials)?;
        let names = MaterialNames::new(&materials);
        let walls = raw
            .walls
            .iter()
            .enumerate()
            .map(|(i, w)| self.wall(i, w, &names))
            .collect::<Checked<Vec<_>>>()?;
        let particles = self.particles(&raw.particles, &names)?;
        let periodic = match &raw.periodic {
            Some(p) => Some(self.periodic(p, &particles)?),
            None => None,
        };
        let gas = raw.gas.as_ref().map(|g| self.gas(g)).transpose()?;
        if let Some(k) = gas.as_ref().and_then(|g| g.punch_wall) {
            self.punch_wall(k, &walls)?;
        }
        let die = raw.die.as_ref().map(|b| self.aabb("die", b)).transpose()?;
        let output = self.output(&raw.output, end_time, &particles)?;
        let species = species_names(raw);
        let mut particles = particles;
        for (p, r) in particles.iter_mut().zip(&raw.particles) {
            let name = r.species.as_deref().unwrap_or(&r.material);
            p.species = species.iter().position(|s| s == name).unwrap_or(0);
        }
        let settle = raw
            .settle
            .as_ref()
            .map(|r| self.settle(r, walls.len()))
            .transpose()?;
        let stop = raw
            .stop
            .as_ref()
            .map(|r| self.stop(r, die.is_some()))
            .transpose()?;

        // The geometric checks last: they are the expensive ones and rely on
        // every individual value being valid.
        self.check_overlaps(&particles, periodic.as_ref())?;
        let absent = settle.as_ref().map_or(&[][..], |s| &s.absent_walls[..]);
        self.check_walls(&particles, &walls, absent)?;

        Ok(Case {
            dimension: self.dimension,
            gravity,
            time_step_fraction,
            end_time,
            seed: raw.seed,
            damping,
            materials,
            walls,
            particles,
            periodic,
            gas,
            die,
            output,
            species,
            settle,
            stop,
        })
    }

    fn settle(&self, r: &RawSettle, walls: usize) -> Checked<SettleSpec> {
        let rest_speed = self.positive("settle.rest_speed", r.rest_speed, "m/s")?;
        let max_time = self.positive("settle.max_time", r.max_time, "seconds")?;
        let check_interval = self.positive("settle.check_interval", r.check_interval, "seconds")?;
        let mut absent_walls = Vec::with_capacity(r.absent_walls.len());
        for (k, &w) in r.absent_walls.iter().enumerate() {
            match usize::try_from(w) {
                Ok(i) if i < walls && !absent_walls.contains(&i) => absent_walls.push(i),
                _ => {
                    return Err(self.error(
                        format!("settle.absent_walls[{k}]"),
                        Some(w.to_string()),
                        format!(
                            "must be a 0-based index of one of the {walls} [[walls]], each listed once"
                        ),
                    ));
                }
            }
        }
        Ok(SettleSpec {
            rest_speed,
            max_time,
            check_interval,
            bands: r.bands,
            absent_walls,
        })
    }

    fn stop(&self, r: &RawStop, has_die: bool) -> Checked<StopSpec> {
        if !has_die {
            return Err(self.error(
                "stop",
                None,
                "an early-stop rule watches the die: add a [die] box or remove [stop]",
            ));
        }
        let not_before = self.finite("stop.not_before", r.not_before)?;
        let window = self.positive("stop.window", r.window, "seconds")?;
        let die_rest_speed = self.positive("stop.die_rest_speed", r.die_rest_speed, "m/s")?;
        Ok(StopSpec {
            not_before,
            window,
            die_rest_speed,
        })
    }

    fn damping(&self, raw: &RawDamping) -> Checked<Damping> {
        let beta = |field: &str, v: f64| {
            let v = self.finite(field, v)?;
            if (0.0..=1.0).contains(&v) {
                Ok(v)
            } else {
                Err(self.bad(field, v, "must be in [0, 1] (damping coefficient β)"))
            }
        };
        Ok(Damping {
            particle_particle: beta("damping.particle_particle", raw.particle_particle)?,
            particle_wall: beta("damping.particle_wall", raw.particle_wall)?,
        })
    }

    fn materials(&self, raw: &[RawMaterial]) -> Checked<Vec<Material>> {
        if raw.is_empty() {
            return Err(self.error(
                "materials",
                None,
                "at least one [[materials]] entry is required",
            ));
        }
        let mut seen: HashMap<&str, usize> = HashMap::new();
        let mut out = Vec::with_capacity(raw.len());
        for (i, m) in raw.iter().enumerate() {
            let f = |key| FieldPath::new("materials", i, key);
            if m.name.is_empty() {
                return Err(self.error(f("name"), Some(fmt_str(&m.name)), "must not be empty"));
            }
            if let Some(first) = seen.insert(&m.name, i) {
                return Err(self.error(
                    f("name"),
                    Some(fmt_str(&m.name)),
                    format!(
                        "duplicate: materials[{first}] has the same name; names must be unique"
                    ),
                ));
            }
            let poisson_ratio = self.finite(f("poisson_ratio"), m.poisson_ratio)?;
            if !(0.0..0.5).contains(&poisson_ratio) {
                return Err(self.bad(
                    f("poisson_ratio"),
                    poisson_ratio,
                    "must satisfy 0 <= poisson_ratio < 0.5",
                ));
            }
            out.push(Material {
                name: m.name.clone(),
                youngs_modulus: self.positive(f("youngs_modulus"), m.youngs_modulus, "Pa")?,
                poisson_ratio,
                density: self.positive(f("density"), m.density, "kg/m³")?,
                friction: self.non_negative(
                    f("friction"),
                    m.friction,
                    "Coulomb friction coefficient",
                )?,
                surface_energy: self.non_negative(f("surface_energy"), m.surface_energy, "J/m²")?,
            });
        }
        Ok(out)
    }

    fn material(
        &self,
        field: impl fmt::Display + Copy,
        name: &str,
        names: &MaterialNames,
    ) -> Checked<usize> {
        names.index.get(name).copied().ok_or_else(|| {
            self.error(
                field,
                Some(fmt_str(name)),
                format!("unknown material; known materials: {}", names.listing),
            )
        })
    }

    fn wall(&self, i: usize, w: &RawWall, names: &MaterialNames) -> Checked<WallSpec> {
        let f = |key| FieldPath::new("walls", i, key);
        let shape = self.wall_shape(i, w)?;
        let velocity = self.planar(f("velocity"), w.velocity)?;
        // A run starts at t = 0 with every wall where its case puts it: a
        // start before 0 would have it moved already, a jump at t = 0.
        let start_time = self.non_negative(f("start_time"), w.start_time, "seconds")?;
        let stop_time = self.finite(f("stop_time"), w.stop_time)?;
        if start_time > stop_time {
            return Err(self.bad(
                f("stop_time"),
                stop_time,
                format!(
                    "must be >= start_time (= {}): the wall moves between them",
                    fmt_f64(start_time)
                ),
            ));
        }
        let remove_at = self.non_negative(f("remove_at"), w.remove_at, "seconds")?;
        Ok(WallSpec {
            shape,
            material: self.material(f("material"), &w.material, names)?,
            velocity,
            start_time,
            stop_time,
            remove_at,
        })
    }

    fn wall_shape(&self, i: usize, w: &RawWall) -> Checked<WallShape> {
        let f = |key| FieldPath::new("walls", i, key);
        let kind = w.kind.as_str();
        match (w.kind, self.dimension) {
            (RawWallKind::Rectangle, Dimension::Two) => {
                return Err(self.error(
                    f("kind"),
                    Some(fmt_str(kind)),
                    "rectangle walls exist only in 3d; use \"segment\" or \"plane\" in a 2d case",
                ));
            }
            (RawWallKind::Segment, Dimension::Three) => {
                return Err(self.error(
                    f("kind"),
                    Some(fmt_str(kind)),
                    "segment walls exist only in 2d; use \"rectangle\" or \"plane\" in a 3d case",
                ));
            }
            _ => {}
        }
        let geometry = [
            ("point", w.point),
            ("normal", w.normal),
            ("corner", w.corner),
            ("edge_a", w.edge_a),
            ("edge_b", w.edge_b),
            ("start", w.start),
            ("end", w.end),
        ];
        let allowed: &[&str] = match w.kind {
            RawWallKind::Plane => &["point", "normal"],
            RawWallKind::Rectangle => &["corner", "edge_a", "edge_b"],
            RawWallKind::Segment => &["start", "end"],
        };
        for (key, value) in geometry {
            if value.is_some() && !allowed.contains(&key) {
                return Err(self.error(
                    f(key),
                    None,
                    format!(
                        "not a key of a {kind} wall; a {kind} wall takes {}",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        let required = |key: &'static str, value: Option<RawVec3>| {
            let value = value
                .ok_or_else(|| self.error(f(key), None, format!("required for a {kind} wall")))?;
            self.planar(f(key), value)
        };
        match w.kind {
            RawWallKind::Plane => {
                let point = required("point", w.point)?;
                let normal = required("normal", w.normal)?;
                let normal = unit(normal).ok_or_else(|| {
                    self.error(
                        f("normal"),
                        Some(fmt_vec(normal.to_array())),
                        "must be non-zero: it points to the side the particles are on",
                    )
                })?;
                Ok(WallShape::Plane { point, normal })
            }
            RawWallKind::Rectangle => {
                let corner = required("corner", w.corner)?;
                let edge_a = required("edge_a", w.edge_a)?;
                let edge_b = required("edge_b", w.edge_b)?;
                let non_zero = |key: &'static str, v: DVec3| {
                    unit(v).ok_or_else(|| {
                        self.error(
                            f(key),
                            Some(fmt_vec(v.to_array())),
                            "must be non-zero (an edge of the rectangle, from corner)",
                        )
                    })
                };
                let ua = non_zero("edge_a", edge_a)?;
                let ub = non_zero("edge_b", edge_b)?;
                if ua.cross(ub).length() <= PARALLEL_SINE_TOLERANCE {
                    return Err(self.error(
                        f("edge_b"),
                        Some(fmt_vec(edge_b.to_array())),
                        "must not be parallel to edge_a: the two edges must span the rectangle",
                    ));
                }
                Ok(WallShape::Rectangle {
                    corner,
                    edge_a,
                    edge_b,
                })
            }
            RawWallKind::Segment => {
                let start = required("start", w.start)?;
                let end = required("end", w.end)?;
                if unit(end - start).is_none() {
                    return Err(self.error(
                        f("end"),
                        Some(fmt_vec(end.to_array())),
                        "must differ from start: segment length must be > 0",
                    ));
                }
                Ok(WallShape::Segment { start, end })
            }
        }
    }

    fn particles(&self, raw: &[RawParticle], names: &MaterialNames) -> Checked<Vec<ParticleSpec>> {
        if raw.is_empty() {
            return Err(self.error(
                "particles",
                None,
                "at least one [[particles]] entry is required",
            ));
        }
        let mut ids: HashMap<u64, usize> = HashMap::with_capacity(raw.len());
        let mut out = Vec::with_capacity(raw.len());
        for (i, p) in raw.iter().enumerate() {
            let f = |key| FieldPath::new("particles", i, key);
            if let Some(first) = ids.insert(p.id, i) {
                return Err(self.error(
                    f("id"),
                    Some(p.id.to_string()),
                    format!("duplicate: particles[{first}] has the same id; ids must be unique"),
                ));
            }
            let position = self.planar(f("position"), p.position)?;
            let velocity = self.planar(f("velocity"), p.velocity)?;
            let angular_velocity = self.vec3(f("angular_velocity"), p.angular_velocity)?;
            if self.dimension == Dimension::Two
                && (angular_velocity.x != 0.0 || angular_velocity.y != 0.0)
            {
                return Err(self.error(
                    f("angular_velocity"),
                    Some(fmt_vec(p.angular_velocity)),
                    "in a 2d case only the z component (spin in the x–y plane) may be non-zero",
                ));
            }
            out.push(ParticleSpec {
                id: p.id,
                position,
                velocity,
                angular_velocity,
                radius: self.positive(f("radius"), p.radius, "metres")?,
                material: self.material(f("material"), &p.material, names)?,
                species: 0,
                band: p.band,
            });
        }
        Ok(out)
    }

    fn periodic(&self, raw: &RawPeriodic, particles: &[ParticleSpec]) -> Checked<Periodic> {
        let axis = raw.axis.index();
        if self.dimension == Dimension::Two && raw.axis == RawAxis::Z {
            return Err(self.error(
                "periodic.axis",
                Some(fmt_str("z")),
                "a 2d case has no z extent; the periodic axis must be \"x\" or \"y\"",
            ));
        }
        let min = self.finite("periodic.min", raw.min)?;
        let max = self.finite("periodic.max", raw.max)?;
        if min >= max {
            return Err(self.bad(
                "periodic.max",
                max,
                format!("must be > periodic.min (= {})", fmt_f64(min)),
            ));
        }
        let largest = particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        if max - min <= 4.0 * largest {
            return Err(self.bad(
                "periodic.max",
                max,
                format!(
                    "the period max - min = {} must exceed 4 × the largest radius (= {}) so \
                     that no particle meets its own periodic image",
                    fmt_f64(max - min),
                    fmt_f64(4.0 * largest)
                ),
            ));
        }
        for (i, p) in particles.iter().enumerate() {
            let x = p.position[axis];
            if !(min..max).contains(&x) {
                return Err(self.error(
                    FieldPath::new("particles", i, "position"),
                    Some(fmt_vec(p.position.to_array())),
                    format!(
                        "{} = {} lies outside the periodic range [periodic.min, periodic.max) = \
                         [{}, {})",
                        AXES[axis],
                        fmt_f64(x),
                        fmt_f64(min),
                        fmt_f64(max)
                    ),
                ));
            }
        }
        Ok(Periodic { axis, min, max })
    }

    fn gas(&self, raw: &RawGas) -> Checked<GasSpec> {
        let start_time = self.non_negative("gas.start_time", raw.start_time, "seconds")?;
        let origin = self.vec3("gas.origin", raw.origin)?;
        let mut cells = [0usize; 3];
        for (axis, &n) in raw.cells.iter().enumerate() {
            if n < 1 {
                return Err(self.error(
                    "gas.cells",
                    Some(format!("{:?}", raw.cells)),
                    format!("every count must be >= 1 ({} is {n})", AXES[axis]),
                ));
            }
            cells[axis] = usize::try_from(n).map_err(|_| {
                self.error(
                    "gas.cells",
                    Some(format!("{:?}", raw.cells)),
                    "cell count too large",
                )
            })?;
        }
        if self.dimension == Dimension::Two && cells[2] != 1 {
            return Err(self.error(
                "gas.cells",
                Some(format!("{:?}", raw.cells)),
                "the z count must be 1 in a 2d case",
            ));
        }
        if cells
            .iter()
            .try_fold(1usize, |acc, &n| acc.checked_mul(n))
            .is_none()
        {
            return Err(self.error(
                "gas.cells",
                Some(format!("{:?}", raw.cells)),
                "the total number of cells is too large",
            ));
        }
        let cell_size = self.positive("gas.cell_size", raw.cell_size, "metres")?;
        let faces = [
            raw.x_min, raw.x_max, raw.y_min, raw.y_max, raw.z_min, raw.z_max,
        ];
        const FACE_NAMES: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];
        for pair in 0..3 {
            let (lo, hi) = (faces[2 * pair], faces[2 * pair + 1]);
            if (lo == RawGasBoundary::Periodic) != (hi == RawGasBoundary::Periodic) {
                let (bad, other) = if lo == RawGasBoundary::Periodic {
                    (2 * pair + 1, 2 * pair)
                } else {
                    (2 * pair, 2 * pair + 1)
                };
                return Err(self.error(
                    format!("gas.{}", FACE_NAMES[bad]),
                    Some(fmt_str(face_keyword(faces[bad]))),
                    format!(
                        "must be \"periodic\" because gas.{} is: periodic faces come in pairs",
                        FACE_NAMES[other]
                    ),
                ));
            }
        }
        let blocked = raw
            .blocked
            .iter()
            .enumerate()
            .map(|(k, b)| self.aabb(&format!("gas.blocked[{k}]"), b))
            .collect::<Checked<Vec<_>>>()?;
        let coupling_interval = match raw.coupling_interval {
            Some(0) => {
                return Err(self.error(
                    "gas.coupling_interval",
                    Some("0".into()),
                    "must be a whole number of DEM steps >= 1 (leave it out for the automatic choice)",
                ));
            }
            other => other,
        };
        let punch_wall = raw.punch_wall.map(|k| k as usize);
        Ok(GasSpec {
            enabled: raw.enabled,
            start_time,
            origin,
            cells,
            cell_size,
            faces: faces.map(|face| match face {
                RawGasBoundary::Wall => GasBoundary::Wall,
                RawGasBoundary::Outflow => GasBoundary::Outflow,
                RawGasBoundary::Periodic => GasBoundary::Periodic,
            }),
            viscosity: self.positive("gas.viscosity", raw.viscosity, "Pa s")?,
            temperature: self.positive("gas.temperature", raw.temperature, "K")?,
            pressure: self.positive("gas.pressure", raw.pressure, "Pa")?,
            molar_mass: self.positive("gas.molar_mass", raw.molar_mass, "kg/mol")?,
            blocked,
            coupling_interval,
            punch_wall,
        })
    }

    /// `gas.punch_wall` names a horizontal wall that moves only down.
    fn punch_wall(&self, k: usize, walls: &[WallSpec]) -> Checked<()> {
        let value = Some(k.to_string());
        let Some(w) = walls.get(k) else {
            return Err(self.error(
                "gas.punch_wall",
                value,
                format!(
                    "must be the 0-based index of one of the {} [[walls]]",
                    walls.len()
                ),
            ));
        };
        if crate::cfd::horizontal_extent(&w.shape).is_none() {
            return Err(self.error(
                "gas.punch_wall",
                value,
                "the punch must be horizontal: a segment with equal end heights, a rectangle \
                 with horizontal edges, or a plane with a vertical normal",
            ));
        }
        if w.velocity.x != 0.0 || w.velocity.z != 0.0 || w.velocity.y >= 0.0 {
            return Err(self.error(
                "gas.punch_wall",
                value,
                format!(
                    "the punch wall must move straight down (velocity [0, -v, 0]); walls[{k}] moves with {:?}",
                    w.velocity.to_array()
                ),
            ));
        }
        Ok(())
    }

    fn aabb(&self, field: &str, raw: &RawBox) -> Checked<Aabb> {
        let min = self.vec3(&format!("{field}.min"), raw.min)?;
        let max = self.vec3(&format!("{field}.max"), raw.max)?;
        for axis in 0..3 {
            if min[axis] >= max[axis] {
                return Err(self.error(
                    format!("{field}.max"),
                    Some(fmt_vec(raw.max)),
                    format!(
                        "every component must be > the same component of min (= {}); {} is not",
                        fmt_vec(raw.min),
                        AXES[axis]
                    ),
                ));
            }
        }
        Ok(Aabb { min, max })
    }

    fn output(
        &self,
        raw: &RawOutput,
        end_time: f64,
        particles: &[ParticleSpec],
    ) -> Checked<OutputSpec> {
        if !raw.trace.is_empty() {
            let ids: HashMap<u64, ()> = particles.iter().map(|p| (p.id, ())).collect();
            let mut traced: HashMap<u64, usize> = HashMap::with_capacity(raw.trace.len());
            for (k, &id) in raw.trace.iter().enumerate() {
                let field = format!("output.trace[{k}]");
                if !ids.contains_key(&id) {
                    return Err(self.error(
                        &field,
                        Some(id.to_string()),
                        "no particle has this id; trace lists ids of [[particles]] entries",
                    ));
                }
                if let Some(first) = traced.insert(id, k) {
                    return Err(self.error(
                        &field,
                        Some(id.to_string()),
                        format!("already listed as output.trace[{first}]; list each id once"),
                    ));
                }
            }
        }
        if raw.trace_interval < 1 {
            return Err(self.error(
                "output.trace_interval",
                Some(raw.trace_interval.to_string()),
                "must be >= 1 (steps between trace rows)",
            ));
        }
        let checkpoint_interval = match raw.checkpoint_interval {
            Some(v) => self.positive("output.checkpoint_interval", v, "seconds")?,
            None => end_time / 10.0,
        };
        Ok(OutputSpec {
            trace: raw.trace.clone(),
            trace_interval: raw.trace_interval,
            sample_interval: self.positive(
                "output.sample_interval",
                raw.sample_interval,
                "seconds",
            )?,
            checkpoint_interval,
            snapshot_interval: self.non_negative(
                "output.snapshot_interval",
                raw.snapshot_interval,
                "seconds; 0 = no snapshots",
            )?,
            vtk: raw.vtk,
        })
    }

    /// Reject any pair of particles that starts overlapping by more than
    /// [`START_OVERLAP_TOLERANCE`] × the smaller radius, naming both ids.
    fn check_overlaps(
        &self,
        particles: &[ParticleSpec],
        periodic: Option<&Periodic>,
    ) -> Checked<()> {
        let Some((i, j, overlap)) = first_overlap(particles, periodic, self.dimension) else {
            return Ok(());
        };
        let (a, b) = (&particles[i], &particles[j]);
        Err(self.error(
            FieldPath::new("particles", j, "position"),
            Some(fmt_vec(b.position.to_array())),
            format!(
                "particle id {} overlaps particle id {} (particles[{i}]) by {} m, more than \
                 {START_OVERLAP_TOLERANCE} × the smaller radius; particles must not overlap at the \
                 start",
                b.id,
                a.id,
                fmt_f64(overlap)
            ),
        ))
    }

    /// Reject particles that start behind a plane wall or overlap any wall
    /// present at t = 0 by more than [`START_OVERLAP_TOLERANCE`] × their
    /// radius (a wall `absent` while settling is not there yet).
    ///
    /// This is O(particles × walls); walls are few (tens) in every case we
    /// know of, so a spatial structure would not pay off here.
    fn check_walls(
        &self,
        particles: &[ParticleSpec],
        walls: &[WallSpec],
        absent: &[usize],
    ) -> Checked<()> {
        let present: Vec<(usize, &WallSpec)> = walls
            .iter()
            .enumerate()
            .filter(|(k, w)| w.remove_at > 0.0 && !absent.contains(k))
            .collect();
        for (i, p) in particles.iter().enumerate() {
            for &(k, w) in &present {
                let Some(problem) = wall_problem(p, w) else {
                    continue;
                };
                let message = match problem {
                    WallProblem::Behind(d) => format!(
                        "particle id {} lies behind plane walls[{k}] (signed distance {} m); \
                         particles must start on the side the normal points to",
                        p.id,
                        fmt_f64(d)
                    ),
                    WallProblem::Overlap(overlap) => format!(
                        "particle id {} overlaps walls[{k}] (a {}) by {} m, more than \
                         {START_OVERLAP_TOLERANCE} × its radius; move the particle or the wall \
                         (or remove the wall at t <= 0)",
                        p.id,
                        shape_name(&w.shape),
                        fmt_f64(overlap)
                    ),
                };
                return Err(self.error(
                    FieldPath::new("particles", i, "position"),
                    Some(fmt_vec(p.position.to_array())),
                    message,
                ));
            }
        }
        Ok(())
    }
}

/// Material name → index, plus the list of names for "unknown material"
/// messages.
struct MaterialNames<'a> {
    index: HashMap<&'a str, usize>,
    listing: String,
}

impl<'a> MaterialNames<'a> {
    fn new(materials: &'a [Material]) -> Self {
        Self {
            index: materials
                .iter()
                .enumerate()
                .map(|(i, m)| (m.name.as_str(), i))
                .collect(),
            listing: materials
                .iter()
                .map(|m| fmt_str(&m.name))
                .collect::<Vec<_>>()
                .join(", "),
        }
    }
}

fn face_keyword(face: RawGasBoundary) -> &'static str {
    match face {
        RawGasBoundary::Wall => "wall",
        RawGasBoundary::Outflow => "outflow",
        RawGasBoundary::Periodic => "periodic",
    }
}

fn shape_name(shape: &WallShape) -> &'static str {
    match shape {
        WallShape::Plane { .. } => "plane",
        WallShape::Rectangle { .. } => "rectangle",
        WallShape::Segment { .. } => "segment",
    }
}

/// Unit vector along `v`, or `None` if `v` is zero.
///
/// A vector already of unit length (to within rounding) is returned
/// unchanged, so normalising is idempotent: a resolved case written by
/// [`Case::to_toml`] reads back bit for bit. Scaling by the largest component
/// first keeps tiny and huge vectors from underflowing or overflowing.
fn unit(v: DVec3) -> Option<DVec3> {
    let largest = v.abs().max_element();
    if largest == 0.0 || !largest.is_finite() {
        return None;
    }
    if (v.length() - 1.0).abs() <= 4.0 * f64::EPSILON {
        return Some(v);
    }
    let scaled = v / largest;
    Some(scaled / scaled.length())
}

/// Why a particle may not start where it is, relative to one wall.
enum WallProblem {
    /// Centre behind a plane, at this signed distance (< 0).
    Behind(f64),
    /// Overlapping the wall by this much, beyond the tolerance.
    Overlap(f64),
}

fn wall_problem(p: &ParticleSpec, wall: &WallSpec) -> Option<WallProblem> {
    let c = p.position;
    let distance = match wall.shape {
        WallShape::Plane { point, normal } => {
            let d = (c - point).dot(normal);
            if d < 0.0 {
                return Some(WallProblem::Behind(d));
            }
            d
        }
        WallShape::Segment { start, end } => c.distance(closest_on_segment(c, start, end)),
        WallShape::Rectangle {
            corner,
            edge_a,
            edge_b,
        } => c.distance(closest_on_parallelogram(c, corner, edge_a, edge_b)),
    };
    let overlap = p.radius - distance;
    (overlap > START_OVERLAP_TOLERANCE * p.radius).then_some(WallProblem::Overlap(overlap))
}

/// Closest point to `p` on the segment from `a` to `b`.
fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let d = b - a;
    let len2 = d.length_squared();
    if len2 == 0.0 {
        return a;
    }
    let t = ((p - a).dot(d) / len2).clamp(0.0, 1.0);
    a + t * d
}

/// Closest point to `p` on the parallelogram `corner + s edge_a + t edge_b`,
/// s, t ∈ [0, 1] (a rectangle when the edges are perpendicular).
fn closest_on_parallelogram(p: DVec3, corner: DVec3, edge_a: DVec3, edge_b: DVec3) -> DVec3 {
    // Solve the 2×2 normal equations for the in-plane coordinates (s, t).
    let r = p - corner;
    let (aa, ab, bb) = (
        edge_a.length_squared(),
        edge_a.dot(edge_b),
        edge_b.length_squared(),
    );
    let (ra, rb) = (r.dot(edge_a), r.dot(edge_b));
    let det = aa * bb - ab * ab;
    if det > 0.0 {
        let s = (ra * bb - rb * ab) / det;
        let t = (rb * aa - ra * ab) / det;
        if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
            return corner + s * edge_a + t * edge_b;
        }
    }
    // Outside the face: the closest point of a convex polygon is then on
    // its boundary.
    let corners = [
        corner,
        corner + edge_a,
        corner + edge_a + edge_b,
        corner + edge_b,
    ];
    (0..4)
        .map(|k| closest_on_segment(p, corners[k], corners[(k + 1) % 4]))
        .min_by(|x, y| p.distance_squared(*x).total_cmp(&p.distance_squared(*y)))
        .expect("four edges")
}

// ---------------------------------------------------------------------------
// Overlap search

/// Entries per particle (on average) the overlap grid may use before its
/// cells are made coarser. Bounds memory for very polydisperse cases.
const GRID_ENTRY_BUDGET_PER_PARTICLE: u64 = 32;

/// The first pair `(i, j)`, `i < j`, in lexicographic order of storage
/// index, whose start overlap exceeds [`START_OVERLAP_TOLERANCE`] × the
/// smaller radius, with that overlap; minimum-image distance across the
/// periodic axis.
///
/// Each particle is entered in every cell of a uniform grid that its
/// bounding box touches; two spheres can only overlap if their boxes share a
/// cell, so only pairs within a cell are tested. The cell size starts at the
/// median diameter — a big particle then spans many cells rather than
/// making every cell hold many small ones — and doubles while the entry
/// count would exceed [`GRID_ENTRY_BUDGET_PER_PARTICLE`] per particle.
/// Cells are keyed by a hash of their integer coordinates and grouped by
/// sorting; a hash collision only adds harmless extra pair tests. A pair
/// sharing several cells is tested several times, which is cheaper than
/// de-duplicating.
fn first_overlap(
    particles: &[ParticleSpec],
    periodic: Option<&Periodic>,
    dimension: Dimension,
) -> Option<(usize, usize, f64)> {
    if particles.len() < 2 {
        return None;
    }
    let mut radii: Vec<f64> = particles.iter().map(|p| p.radius).collect();
    let mid = radii.len() / 2;
    let median = *radii.select_nth_unstable_by(mid, f64::total_cmp).1;

    let mut grid = OverlapGrid::new(particles, periodic, dimension, 2.0 * median);
    let budget = GRID_ENTRY_BUDGET_PER_PARTICLE * particles.len() as u64;
    while grid.entry_count(particles) > budget {
        grid = OverlapGrid::new(particles, periodic, dimension, 2.0 * grid.cell);
    }

    let mut entries: Vec<(u64, usize)> = Vec::with_capacity(grid.entry_count(particles) as usize);
    for (i, p) in particles.iter().enumerate() {
        grid.for_each_cell(p, |key| entries.push((key, i)));
    }
    entries.sort_unstable();

    let mut first: Option<(usize, usize, f64)> = None;
    for group in entries.chunk_by(|x, y| x.0 == y.0) {
        for (n, &(_, a)) in group.iter().enumerate() {
            for &(_, b) in &group[n + 1..] {
                let (i, j) = (a.min(b), a.max(b));
                if first.is_some_and(|(fi, fj, _)| (fi, fj) <= (i, j)) {
                    continue;
                }
                if let Some(overlap) = pair_overlap(&particles[i], &particles[j], periodic) {
                    first = Some((i, j, overlap));
                }
            }
        }
    }
    first
}

/// Overlap `r_i + r_j − distance` if it exceeds the start tolerance.
fn pair_overlap(a: &ParticleSpec, b: &ParticleSpec, periodic: Option<&Periodic>) -> Option<f64> {
    let mut d = b.position - a.position;
    if let Some(p) = periodic {
        let period = p.max - p.min;
        d[p.axis] -= period * (d[p.axis] / period).round();
    }
    let reach = a.radius + b.radius - START_OVERLAP_TOLERANCE * a.radius.min(b.radius);
    // Compare squares first: nearly every tested pair is far apart.
    if d.length_squared() >= reach * reach {
        return None;
    }
    let overlap = a.radius + b.radius - d.length();
    (overlap > START_OVERLAP_TOLERANCE * a.radius.min(b.radius)).then_some(overlap)
}

/// Geometry of the overlap grid: cell size per axis, origin, and for the
/// periodic axis the number of cells that tile the period exactly.
struct OverlapGrid {
    /// Requested cell size (the periodic axis may use a slightly larger one).
    cell: f64,
    size: [f64; 3],
    origin: [f64; 3],
    /// Number of cells along the periodic axis, where there is one.
    wrap: [Option<i64>; 3],
    /// Axes the grid extends along (z is flat in 2-D).
    active: [bool; 3],
}

impl OverlapGrid {
    fn new(
        particles: &[ParticleSpec],
        periodic: Option<&Periodic>,
        dimension: Dimension,
        cell: f64,
    ) -> Self {
        let mut size = [cell; 3];
        let mut origin = [f64::INFINITY; 3];
        for p in particles {
            for (axis, o) in origin.iter_mut().enumerate() {
                *o = o.min(p.position[axis] - p.radius);
            }
        }
        let mut wrap = [None; 3];
        if let Some(p) = periodic {
            let period = p.max - p.min;
            let n = ((period / cell).floor() as i64).max(1);
            size[p.axis] = period / n as f64;
            origin[p.axis] = p.min;
            wrap[p.axis] = Some(n);
        }
        let active = [true, true, dimension == Dimension::Three];
        Self {
            cell,
            size,
            origin,
            wrap,
            active,
        }
    }

    /// Inclusive range of cell coordinates the particle's box covers along
    /// `axis`, before wrapping.
    fn span(&self, p: &ParticleSpec, axis: usize) -> (i64, i64) {
        if !self.active[axis] {
            return (0, 0);
        }
        let index = |x: f64| ((x - self.origin[axis]) / self.size[axis]).floor() as i64;
        let (lo, hi) = (
            index(p.position[axis] - p.radius),
            index(p.position[axis] + p.radius),
        );
        match self.wrap[axis] {
            // Covers the whole period: every cell once.
            Some(n) if hi - lo + 1 >= n => (0, n - 1),
            _ => (lo, hi),
        }
    }

    fn entry_count(&self, particles: &[ParticleSpec]) -> u64 {
        particles
            .iter()
            .map(|p| {
                (0..3)
                    .map(|axis| {
                        let (lo, hi) = self.span(p, axis);
                        (hi - lo + 1) as u64
                    })
                    .product::<u64>()
            })
            .fold(0u64, u64::saturating_add)
    }

    fn for_each_cell(&self, p: &ParticleSpec, mut visit: impl FnMut(u64)) {
        let spans: [(i64, i64); 3] = std::array::from_fn(|axis| self.span(p, axis));
        let wrapped = |axis: usize, k: i64| match self.wrap[axis] {
            Some(n) => k.rem_euclid(n),
            None => k,
        };
        for x in spans[0].0..=spans[0].1 {
            for y in spans[1].0..=spans[1].1 {
                for z in spans[2].0..=spans[2].1 {
                    visit(cell_key([wrapped(0, x), wrapped(1, y), wrapped(2, z)]));
                }
            }
        }
    }
}

/// Hash of integer cell coordinates (splitmix64 finaliser, chained).
fn cell_key(c: [i64; 3]) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    let h = mix(c[0] as u64 ^ 0x9e37_79b9_7f4a_7c15);
    let h = mix(h ^ c[1] as u64);
    mix(h ^ c[2] as u64)
}

// ---------------------------------------------------------------------------
// Writing the resolved case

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
/// the schema in `interface.md` (scalars, then one table per entry), and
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

/// Species names in order of first appearance; a particle without a
/// `species` belongs to the species named after its material.
fn species_names(raw: &RawCase) -> Vec<String> {
    let mut out: Vec<String> = vec![];
    for p in &raw.particles {
        let name = p.species.as_deref().unwrap_or(&p.material);
        if !out.iter().any(|s| s == name) {
            out.push(name.to_string());
        }
    }
    out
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Two glass spheres flying at each other between a floor plane and a
    /// lid rectangle: the "two spheres colliding" case of interface.md.
    const TWO_SPHERES: &str = r#"
dimension = "3d"
gravity = [0.0, 0.0, 0.0]
end_time = 1e-4

[[materials]]
name = "glass"
youngs_modulus = 6.3e10
poisson_ratio = 0.23
density = 2500.0
friction = 0.3
surface_energy = 0.0

[[materials]]
name = "steel"
youngs_modulus = 2.1e11
poisson_ratio = 0.29
density = 7800.0
friction = 0.2
surface_energy = 0.0

[[walls]]
kind = "plane"
point = [0.0, -1e-3, 0.0]
normal = [0.0, 2.0, 0.0]
material = "steel"

[[walls]]
kind = "rectangle"
corner = [-1e-3, -1e-3, 1e-3]
edge_a = [2e-3, 0.0, 0.0]
edge_b = [0.0, 2e-3, 0.0]
material = "steel"

[[particles]]
id = 0
position = [-2e-4, 0.0, 0.0]
velocity = [1.0, 0.0, 0.0]
radius = 1e-4
material = "glass"

[[particles]]
id = 1
position = [2e-4, 0.0, 0.0]
velocity = [-1.0, 0.0, 0.0]
radius = 1e-4
material = "glass"

[output]
trace = [0, 1]
"#;

    /// A 2-D slice with segment walls, a shutter plane, periodic x, gas and
    /// a die: exercises every optional table.
    const SLICE_2D: &str = r#"
dimension = "2d"
gravity = [0, -9.81, 0]
time_step_fraction = 0.25
end_time = 1e-3
seed = 7

[damping]
particle_particle = 0.2
particle_wall = 0.3

[[materials]]
name = "mcc"
youngs_modulus = 8.7e9
poisson_ratio = 0.3
density = 1500.0
friction = 0.3
surface_energy = 0.05

[[walls]]
kind = "segment"
start = [0.0, 0.0, 0.0]
end = [1e-2, 0.0, 0.0]
material = "mcc"

[[walls]]
kind = "segment"
start = [0.0, 0.0, 0.0]
end = [0.0, 5e-3, 0.0]
material = "mcc"
velocity = [0.1, 0.0, 0.0]
start_time = 1e-4
stop_time = 5e-4

[[walls]]
kind = "plane"
point = [0.0, 1e-2, 0.0]
normal = [0.0, -1.0, 0.0]
material = "mcc"
remove_at = 5e-4

[[particles]]
id = 10
position = [1e-3, 1e-3, 0.0]
angular_velocity = [0.0, 0.0, 3.0]
radius = 1e-4
material = "mcc"

[[particles]]
id = 11
position = [1.2e-3, 1e-3, 0.0]
radius = 1e-4
material = "mcc"

[[particles]]
id = 12
position = [9.95e-3, 2e-3, 0.0]
velocity = [0.0, -0.5, 0.0]
radius = 1.5e-4
material = "mcc"

[periodic]
axis = "x"
min = 0.0
max = 1e-2

[gas]
origin = [0.0, 0.0, -2.5e-4]
cells = [20, 10, 1]
cell_size = 5e-4
x_min = "periodic"
x_max = "periodic"
y_max = "outflow"

[[gas.blocked]]
min = [0.0, 0.0, -1.0]
max = [1e-3, 1e-3, 1.0]

[die]
min = [2e-3, 0.0, -1.0]
max = [4e-3, 2e-3, 1.0]

[output]
trace = [10]
trace_interval = 5
sample_interval = 1e-5
checkpoint_interval = 1e-4
snapshot_interval = 1e-4
vtk = true
"#;

    fn file() -> &'static Path {
        Path::new("case.toml")
    }

    fn raw(text: &str) -> RawCase {
        toml::from_str(text).expect("fixture parses")
    }

    /// Apply `edit` to the parsed fixture and expect validation to fail at
    /// `field` with a message containing `needle`.
    #[track_caller]
    fn rejects(text: &str, edit: impl FnOnce(&mut RawCase), field: &str, needle: &str) {
        let mut r = raw(text);
        edit(&mut r);
        let err = validate(&r, file()).expect_err("should be rejected");
        let shown = err.to_string();
        assert_eq!(err.field(), Some(field), "{shown}");
        assert!(shown.starts_with(&format!("case.toml: {field}")), "{shown}");
        assert!(shown.contains(needle), "{shown:?} lacks {needle:?}");
    }

    #[track_caller]
    fn accepts(text: &str, edit: impl FnOnce(&mut RawCase)) -> Case {
        let mut r = raw(text);
        edit(&mut r);
        validate(&r, file()).unwrap_or_else(|e| panic!("should be accepted: {e}"))
    }

    #[track_caller]
    fn syntax(text: &str) -> (CaseError, String) {
        let err = parse_case(text, file()).expect_err("should be rejected");
        assert!(matches!(err, CaseError::Syntax { .. }), "{err:?}");
        let shown = err.to_string();
        (err, shown)
    }

    #[test]
    fn two_spheres_parse() {
        let case = parse_case(TWO_SPHERES, file()).unwrap();
        assert_eq!(case.dimension, Dimension::Three);
        assert_eq!(case.particles.len(), 2);
        assert_eq!(case.particles[1].velocity, DVec3::new(-1.0, 0.0, 0.0));
        assert_eq!(case.particles[0].material, 0);
        assert_eq!(case.walls[0].material, 1);
        // Normal given as [0, 2, 0] is stored as a unit vector.
        assert_eq!(
            case.walls[0].shape,
            WallShape::Plane {
                point: DVec3::new(0.0, -1e-3, 0.0),
                normal: DVec3::Y
            }
        );
        assert_eq!(case.time_step_fraction, 0.5);
        assert_eq!(case.seed, 1);
        assert_eq!(case.damping.particle_particle, 0.05);
        assert_eq!(case.damping.particle_wall, 0.10);
        assert_eq!(case.walls[1].remove_at, 1e30);
        assert_eq!(case.output.trace, vec![0, 1]);
        // checkpoint_interval defaults to end_time / 10.
        assert_eq!(case.output.checkpoint_interval, 1e-5);
        assert_eq!(case.output.snapshot_interval, 0.0);
        assert!(!case.output.vtk);
        assert!(case.gas.is_none() && case.periodic.is_none() && case.die.is_none());
    }

    #[test]
    fn slice_2d_parses() {
        let case = parse_case(SLICE_2D, file()).unwrap();
        assert_eq!(case.dimension, Dimension::Two);
        assert_eq!(case.seed, 7);
        assert_eq!(case.walls.len(), 3);
        assert!(matches!(case.walls[0].shape, WallShape::Segment { .. }));
        assert_eq!(
            case.periodic,
            Some(Periodic {
                axis: 0,
                min: 0.0,
                max: 1e-2
            })
        );
        let gas = case.gas.as_ref().unwrap();
        assert!(gas.enabled);
        assert_eq!(gas.cells, [20, 10, 1]);
        assert_eq!(
            gas.faces,
            [
                GasBoundary::Periodic,
                GasBoundary::Periodic,
                GasBoundary::Wall,
                GasBoundary::Outflow,
                GasBoundary::Wall,
                GasBoundary::Wall
            ]
        );
        assert_eq!(gas.viscosity, 1.8e-5);
        assert_eq!(gas.blocked.len(), 1);
        assert!(case.die.is_some());
        assert_eq!(case.output.checkpoint_interval, 1e-4);
        assert!(case.output.vtk);
    }

    /// `[settle] absent_walls` takes 0-based wall indices, each once, and
    /// survives the round trip through the writer.
    #[test]
    fn settle_absent_walls_are_indices_of_walls() {
        let settle = |walls: Vec<u64>| RawSettle {
            rest_speed: 1e-6,
            max_time: 1.0,
            check_interval: 1e-3,
            bands: 0,
            absent_walls: walls,
        };
        let case = accepts(TWO_SPHERES, |r| r.settle = Some(settle(vec![1])));
        assert_eq!(case.settle.as_ref().unwrap().absent_walls, vec![1]);
        let back = parse_case(&case.to_toml(), file()).unwrap();
        assert_eq!(back.settle, case.settle);
        rejects(
            TWO_SPHERES,
            |r| r.settle = Some(settle(vec![2])),
            "settle.absent_walls[0]",
            "one of the 2 [[walls]]",
        );
        rejects(
            TWO_SPHERES,
            |r| r.settle = Some(settle(vec![0, 0])),
            "settle.absent_walls[1]",
            "each listed once",
        );
    }

    // -- numbers must be finite ---------------------------------------------

    #[test]
    fn non_finite_numbers_are_rejected() {
        let t = TWO_SPHERES;
        rejects(t, |r| r.gravity[1] = f64::NAN, "gravity", "finite");
        rejects(t, |r| r.end_time = f64::INFINITY, "end_time", "finite");
        rejects(
            t,
            |r| r.time_step_fraction = f64::NAN,
            "time_step_fraction",
            "finite",
        );
        rejects(
            t,
            |r| r.materials[1].youngs_modulus = f64::INFINITY,
            "materials[1].youngs_modulus",
            "finite",
        );
        rejects(
            t,
            |r| r.particles[1].position[0] = f64::NEG_INFINITY,
            "particles[1].position",
            "finite",
        );
        rejects(
            t,
            |r| r.particles[0].angular_velocity[2] = f64::NAN,
            "particles[0].angular_velocity",
            "finite",
        );
        rejects(
            t,
            |r| r.walls[0].velocity[0] = f64::NAN,
            "walls[0].velocity",
            "finite",
        );
        rejects(
            t,
            |r| r.walls[1].stop_time = f64::NAN,
            "walls[1].stop_time",
            "finite",
        );
        // TOML itself can spell these.
        let text = TWO_SPHERES.replace("end_time = 1e-4", "end_time = nan");
        let err = parse_case(&text, file()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "case.toml: end_time = nan: must be a finite number"
        );
    }

    // -- top level and damping -----------------------------------------------

    #[test]
    fn time_step_fraction_must_be_in_0_1() {
        for bad in [0.0, -0.1, 1.5] {
            rejects(
                TWO_SPHERES,
                |r| r.time_step_fraction = bad,
                "time_step_fraction",
                "must be in (0, 1]",
            );
        }
        accepts(TWO_SPHERES, |r| r.time_step_fraction = 1.0);
    }

    #[test]
    fn end_time_must_be_positive() {
        rejects(TWO_SPHERES, |r| r.end_time = 0.0, "end_time", "must be > 0");
    }

    #[test]
    fn damping_must_be_in_0_1() {
        rejects(
            TWO_SPHERES,
            |r| r.damping.particle_particle = -0.01,
            "damping.particle_particle",
            "[0, 1]",
        );
        rejects(
            TWO_SPHERES,
            |r| r.damping.particle_wall = 1.01,
            "damping.particle_wall",
            "[0, 1]",
        );
        accepts(TWO_SPHERES, |r| {
            r.damping.particle_particle = 0.0;
            r.damping.particle_wall = 1.0;
        });
    }

    // -- materials -------------------------------------------------------------

    #[test]
    fn materials_are_checked() {
        let t = TWO_SPHERES;
        rejects(t, |r| r.materials.clear(), "materials", "at least one");
        rejects(
            t,
            |r| r.materials[0].name.clear(),
            "materials[0].name",
            "must not be empty",
        );
        rejects(
            t,
            |r| r.materials[1].name = "glass".into(),
            "materials[1].name",
            "duplicate: materials[0]",
        );
        rejects(
            t,
            |r| r.materials[0].youngs_modulus = 0.0,
            "materials[0].youngs_modulus",
            "must be > 0 (Pa)",
        );
        for bad in [0.5, -0.1, 0.7] {
            rejects(
                t,
                |r| r.materials[1].poisson_ratio = bad,
                "materials[1].poisson_ratio",
                "0 <= poisson_ratio < 0.5",
            );
        }
        accepts(t, |r| r.materials[1].poisson_ratio = 0.0);
        rejects(
            t,
            |r| r.materials[0].density = -1.0,
            "materials[0].density",
            "must be > 0",
        );
        rejects(
            t,
            |r| r.materials[0].friction = -0.1,
            "materials[0].friction",
            "must be >= 0",
        );
        rejects(
            t,
            |r| r.materials[0].surface_energy = -1e-3,
            "materials[0].surface_energy",
            "must be >= 0 (J/m²)",
        );
        accepts(t, |r| r.materials[0].friction = 0.0);
        // As documented (reference: "≥ 0"): a wall that started moving
        // before t = 0 would start the run displaced.
        rejects(
            t,
            |r| r.walls[1].start_time = -1e-5,
            "walls[1].start_time",
            "must be >= 0 (seconds)",
        );
        accepts(t, |r| r.walls[1].start_time = 0.0);
    }

    #[test]
    fn unknown_material_lists_known_names() {
        rejects(
            TWO_SPHERES,
            |r| r.particles[1].material = "sand".into(),
            "particles[1].material",
            r#"unknown material; known materials: "glass", "steel""#,
        );
        rejects(
            TWO_SPHERES,
            |r| r.walls[1].material = "sand".into(),
            "walls[1].material",
            "known materials",
        );
    }

    // -- particles -------------------------------------------------------------

    #[test]
    fn radius_error_message_has_the_documented_shape() {
        let mut r = raw(TWO_SPHERES);
        r.particles[1].radius = -1e-5;
        let err = validate(&r, file()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "case.toml: particles[1].radius = -1e-5: must be > 0 (metres)"
        );
        rejects(
            TWO_SPHERES,
            |r| r.particles[0].radius = 0.0,
            "particles[0].radius",
            "> 0",
        );
    }

    #[test]
    fn at_least_one_particle() {
        rejects(
            TWO_SPHERES,
            |r| r.particles.clear(),
            "particles",
            "at least one",
        );
    }

    #[test]
    fn particle_ids_are_unique() {
        rejects(
            TWO_SPHERES,
            |r| r.particles[1].id = 0,
            "particles[1].id",
            "duplicate: particles[0]",
        );
    }

    // -- walls -------------------------------------------------------------

    #[test]
    fn plane_normal_must_be_non_zero_and_is_normalised() {
        rejects(
            TWO_SPHERES,
            |r| r.walls[0].normal = Some([0.0; 3]),
            "walls[0].normal",
            "must be non-zero",
        );
        let case = accepts(TWO_SPHERES, |r| r.walls[0].normal = Some([0.0, 3.0, 4.0]));
        let WallShape::Plane { normal, .. } = case.walls[0].shape else {
            panic!()
        };
        assert!((normal - DVec3::new(0.0, 0.6, 0.8)).length() < 1e-15);
    }

    #[test]
    fn normalising_is_idempotent() {
        // So that a written case reads back bit for bit.
        let mut state = 0x1234_5678_u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..10_000 {
            let v = DVec3::new(next(), next(), next()) * 1e3 * next();
            let Some(once) = unit(v) else { continue };
            assert_eq!(unit(once), Some(once), "{v}");
        }
        assert_eq!(unit(DVec3::new(1e-300, 0.0, 0.0)), Some(DVec3::X));
        assert_eq!(unit(DVec3::new(0.0, -1e300, 0.0)), Some(DVec3::NEG_Y));
        assert_eq!(unit(DVec3::ZERO), None);
    }

    #[test]
    fn wall_keys_must_match_the_kind() {
        rejects(
            TWO_SPHERES,
            |r| r.walls[0].corner = Some([0.0; 3]),
            "walls[0].corner",
            "not a key of a plane wall; a plane wall takes point, normal",
        );
        rejects(
            TWO_SPHERES,
            |r| r.walls[1].normal = Some([0.0, 0.0, 1.0]),
            "walls[1].normal",
            "a rectangle wall takes corner, edge_a, edge_b",
        );
        rejects(
            SLICE_2D,
            |r| r.walls[0].point = Some([0.0; 3]),
            "walls[0].point",
            "a segment wall takes start, end",
        );
        rejects(
            TWO_SPHERES,
            |r| r.walls[0].normal = None,
            "walls[0].normal",
            "required for a plane wall",
        );
        rejects(
            TWO_SPHERES,
            |r| r.walls[1].edge_b = None,
            "walls[1].edge_b",
            "required for a rectangle wall",
        );
        rejects(
            SLICE_2D,
            |r| r.walls[1].end = None,
            "walls[1].end",
            "required for a segment wall",
        );
    }

    #[test]
    fn segments_only_in_2d_and_rectangles_only_in_3d() {
        rejects(
            TWO_SPHERES,
            |r| {
                r.walls[1].kind = RawWallKind::Segment;
                r.walls[1].corner = None;
                r.walls[1].edge_a = None;
                r.walls[1].edge_b = None;
                r.walls[1].start = Some([0.0, 1.0, 0.0]);
                r.walls[1].end = Some([1.0, 1.0, 0.0]);
            },
            "walls[1].kind",
            "segment walls exist only in 2d",
        );
        rejects(
            SLICE_2D,
            |r| {
                r.walls[0].kind = RawWallKind::Rectangle;
                r.walls[0].start = None;
                r.walls[0].end = None;
                r.walls[0].corner = Some([0.0; 3]);
                r.walls[0].edge_a = Some([1.0, 0.0, 0.0]);
                r.walls[0].edge_b = Some([0.0, 1.0, 0.0]);
            },
            "walls[0].kind",
            "rectangle walls exist only in 3d",
        );
    }

    #[test]
    fn segment_length_must_be_positive() {
        rejects(
            SLICE_2D,
            |r| r.walls[0].end = r.walls[0].start,
            "walls[0].end",
            "segment length must be > 0",
        );
    }

    #[test]
    fn rectangle_edges_non_zero_and_not_parallel() {
        rejects(
            TWO_SPHERES,
            |r| r.walls[1].edge_a = Some([0.0; 3]),
            "walls[1].edge_a",
            "must be non-zero",
        );
        rejects(
            TWO_SPHERES,
            |r| r.walls[1].edge_b = Some([0.0; 3]),
            "walls[1].edge_b",
            "must be non-zero",
        );
        rejects(
            TWO_SPHERES,
            |r| r.walls[1].edge_b = Some([-1e-3, 0.0, 0.0]),
            "walls[1].edge_b",
            "must not be parallel to edge_a",
        );
    }

    #[test]
    fn wall_times_are_ordered() {
        rejects(
            SLICE_2D,
            |r| r.walls[1].stop_time = 0.5e-4,
            "walls[1].stop_time",
            "must be >= start_time (= 0.0001)",
        );
        accepts(SLICE_2D, |r| r.walls[1].stop_time = 1e-4);
        rejects(
            SLICE_2D,
            |r| r.walls[2].remove_at = -1.0,
            "walls[2].remove_at",
            ">= 0",
        );
    }

    // -- 2-D rules ---------------------------------------------------------------

    #[test]
    fn z_components_must_be_zero_in_2d() {
        let t = SLICE_2D;
        let msg = "the z component must be 0 in a 2d case";
        rejects(t, |r| r.gravity[2] = -1.0, "gravity", msg);
        rejects(
            t,
            |r| r.particles[2].position[2] = 1e-4,
            "particles[2].position",
            msg,
        );
        rejects(
            t,
            |r| r.particles[0].velocity[2] = 0.1,
            "particles[0].velocity",
            msg,
        );
        rejects(
            t,
            |r| r.walls[0].start = Some([0.0, 0.0, 1e-3]),
            "walls[0].start",
            msg,
        );
        rejects(
            t,
            |r| r.walls[0].end = Some([1e-2, 0.0, 1e-3]),
            "walls[0].end",
            msg,
        );
        rejects(
            t,
            |r| r.walls[2].point = Some([0.0, 1e-2, 1.0]),
            "walls[2].point",
            msg,
        );
        rejects(
            t,
            |r| r.walls[2].normal = Some([0.0, -1.0, 0.1]),
            "walls[2].normal",
            msg,
        );
        rejects(
            t,
            |r| r.walls[1].velocity[2] = 1.0,
            "walls[1].velocity",
            msg,
        );
        // 3-D has no such restriction.
        accepts(TWO_SPHERES, |r| r.particles[0].velocity[2] = 0.5);
    }

    #[test]
    fn angular_velocity_has_only_z_in_2d() {
        for axis in 0..2 {
            rejects(
                SLICE_2D,
                |r| r.particles[1].angular_velocity[axis] = 1.0,
                "particles[1].angular_velocity",
                "only the z component",
            );
        }
        accepts(SLICE_2D, |r| r.particles[1].angular_velocity[2] = -5.0);
        accepts(TWO_SPHERES, |r| {
            r.particles[1].angular_velocity = [1.0, 2.0, 3.0]
        });
    }

    #[test]
    fn periodic_axis_may_not_be_z_in_2d() {
        rejects(
            SLICE_2D,
            |r| r.periodic.as_mut().unwrap().axis = RawAxis::Z,
            "periodic.axis",
            "must be \"x\" or \"y\"",
        );
    }

    // -- periodic ----------------------------------------------------------------

    #[test]
    fn periodic_range_is_checked() {
        rejects(
            SLICE_2D,
            |r| r.periodic.as_mut().unwrap().max = 0.0,
            "periodic.max",
            "must be > periodic.min",
        );
        rejects(
            SLICE_2D,
            |r| r.particles[2].position[0] = 1e-2,
            "particles[2].position",
            "x = 0.01 lies outside the periodic range",
        );
        rejects(
            SLICE_2D,
            |r| r.particles[0].position[0] = -1e-9,
            "particles[0].position",
            "outside the periodic range",
        );
        rejects(
            TWO_SPHERES,
            |r| {
                r.periodic = Some(RawPeriodic {
                    axis: RawAxis::Z,
                    min: -2e-4,
                    max: 2e-4,
                })
            },
            "periodic.max",
            "must exceed 4 × the largest radius",
        );
        accepts(TWO_SPHERES, |r| {
            r.periodic = Some(RawPeriodic {
                axis: RawAxis::Z,
                min: -2.1e-4,
                max: 2.1e-4,
            })
        });
    }

    // -- overlaps ----------------------------------------------------------------

    #[test]
    fn overlapping_particles_name_both_ids() {
        rejects(
            TWO_SPHERES,
            |r| r.particles[1].position = [-1.5e-4, 0.0, 0.0],
            "particles[1].position",
            "particle id 1 overlaps particle id 0 (particles[0])",
        );
        // Touching, or overlapping within 1e-3 × the smaller radius, is fine.
        accepts(TWO_SPHERES, |r| r.particles[1].position = [0.0, 0.0, 0.0]);
        accepts(TWO_SPHERES, |r| {
            r.particles[1].position = [-0.5e-7, 0.0, 0.0]
        });
        rejects(
            TWO_SPHERES,
            |r| r.particles[1].position = [-1.5e-7, 0.0, 0.0],
            "particles[1].position",
            "overlaps",
        );
    }

    #[test]
    fn overlap_across_the_periodic_boundary_is_found() {
        // id 12 at x = 9.95e-3 (r = 1.5e-4) and a new particle at x = 5e-5
        // are 1e-4 apart through the boundary, not 9.9e-3.
        rejects(
            SLICE_2D,
            |r| {
                let mut p = r.particles[0].clone();
                p.id = 13;
                p.position = [5e-5, 2e-3, 0.0];
                r.particles.push(p);
            },
            "particles[3].position",
            "particle id 13 overlaps particle id 12",
        );
    }

    /// Deterministic pseudo-random numbers in [0, 1) for the tests.
    fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn brute_force_overlap(
        particles: &[ParticleSpec],
        periodic: Option<&Periodic>,
    ) -> Option<(usize, usize, f64)> {
        for i in 0..particles.len() {
            for j in i + 1..particles.len() {
                if let Some(o) = pair_overlap(&particles[i], &particles[j], periodic) {
                    return Some((i, j, o));
                }
            }
        }
        None
    }

    fn random_particles(
        n: usize,
        seed: u64,
        polydisperse: bool,
        dim: Dimension,
    ) -> Vec<ParticleSpec> {
        let mut rnd = lcg(seed);
        (0..n)
            .map(|i| {
                let radius = if polydisperse && i % 50 == 0 {
                    2e-3 * (1.0 + rnd())
                } else {
                    1e-4 * (1.0 + rnd())
                };
                let z = if dim == Dimension::Three {
                    rnd() * 1e-2
                } else {
                    0.0
                };
                ParticleSpec {
                    id: i as u64,
                    position: DVec3::new(rnd() * 1e-2, rnd() * 1e-2, z),
                    velocity: DVec3::ZERO,
                    angular_velocity: DVec3::ZERO,
                    radius,
                    material: 0,
                    species: 0,
                    band: 0,
                }
            })
            .collect()
    }

    #[test]
    fn grid_overlap_search_agrees_with_brute_force() {
        let periodic = Periodic {
            axis: 1,
            min: 0.0,
            max: 1e-2,
        };
        let mut found = 0;
        for seed in 0..40 {
            for dim in [Dimension::Two, Dimension::Three] {
                for polydisperse in [false, true] {
                    for per in [None, Some(&periodic)] {
                        let n = if dim == Dimension::Two { 60 } else { 300 };
                        let ps = random_particles(n, seed, polydisperse, dim);
                        let expected = brute_force_overlap(&ps, per);
                        assert_eq!(first_overlap(&ps, per, dim), expected, "seed {seed}");
                        found += usize::from(expected.is_some());
                    }
                }
            }
        }
        assert!(found > 10, "the test should see overlapping samples");
        // And cases without any overlap: well separated.
        let mut ps = random_particles(2, 1, false, Dimension::Three);
        ps[1].position = ps[0].position + DVec3::X * 1.0;
        assert_eq!(first_overlap(&ps, None, Dimension::Three), None);
    }

    #[test]
    fn one_huge_particle_among_many_small_ones() {
        // The cell size follows the median, the big one spans many cells.
        let mut ps = random_particles(2000, 3, false, Dimension::Three);
        for p in &mut ps {
            p.radius = 1e-6;
        }
        ps[1000].radius = 5e-3;
        ps[1000].position = DVec3::splat(5e-3);
        let found = first_overlap(&ps, None, Dimension::Three);
        assert_eq!(found, brute_force_overlap(&ps, None));
        assert!(found.is_some());
    }

    /// A simple cubic lattice of touching spheres, periodic along z.
    fn lattice(nx: usize, ny: usize, nz: usize, r: f64) -> RawCase {
        let mut case = raw(TWO_SPHERES);
        case.walls.clear();
        case.output.trace.clear();
        case.particles = (0..nx * ny * nz)
            .map(|n| {
                let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
                RawParticle {
                    id: n as u64,
                    position: [
                        (2 * i + 1) as f64 * r,
                        (2 * j + 1) as f64 * r,
                        (2 * k + 1) as f64 * r,
                    ],
                    velocity: [0.0; 3],
                    angular_velocity: [0.0; 3],
                    radius: r,
                    material: "glass".into(),
                    species: None,
                    band: 0,
                }
            })
            .collect();
        case.periodic = Some(RawPeriodic {
            axis: RawAxis::Z,
            min: 0.0,
            max: (2 * nz) as f64 * r,
        });
        case
    }

    /// A 200,000-particle touching lattice (periodic in z) validates — the
    /// overlap search is a hash grid, not O(N²); its speed is measured by
    /// hand (0.2–0.4 s in release here), never asserted.
    #[test]
    fn large_lattice_validates() {
        let r = 6.5e-5;
        let mut case = lattice(60, 60, 56, r);
        assert!(case.particles.len() >= 200_000);
        let validated = validate(&case, file()).unwrap();
        assert_eq!(validated.particles.len(), case.particles.len());
        // One displaced particle is still found among them.
        case.particles[123_456].position[0] -= 0.01 * r;
        let err = validate(&case, file()).unwrap_err().to_string();
        assert!(err.contains("overlaps"), "{err}");
        assert!(err.contains("123456"), "{err}");
    }

    // -- particles against walls ---------------------------------------------------

    #[test]
    fn particle_behind_a_plane_is_rejected() {
        rejects(
            TWO_SPHERES,
            |r| r.particles[0].position = [-2e-4, -2e-3, 0.0],
            "particles[0].position",
            "particle id 0 lies behind plane walls[0]",
        );
    }

    #[test]
    fn particle_overlapping_a_wall_is_rejected() {
        rejects(
            TWO_SPHERES,
            |r| r.particles[0].position = [-2e-4, -0.95e-3, 0.0],
            "particles[0].position",
            "particle id 0 overlaps walls[0] (a plane)",
        );
        // Touching the plane is fine.
        accepts(TWO_SPHERES, |r| {
            r.particles[0].position = [-2e-4, -0.9e-3, 0.0]
        });
        // Rectangle face (lid at z = 1e-3), from either side.
        rejects(
            TWO_SPHERES,
            |r| r.particles[1].position = [2e-4, 0.0, 0.95e-3],
            "particles[1].position",
            "overlaps walls[1] (a rectangle)",
        );
        rejects(
            TWO_SPHERES,
            |r| r.particles[1].position = [2e-4, 0.0, 1.05e-3],
            "particles[1].position",
            "overlaps walls[1] (a rectangle)",
        );
        // Near the rectangle's edge but beyond it: closest point on the edge.
        rejects(
            TWO_SPHERES,
            |r| r.particles[1].position = [1.05e-3, 0.0, 1.05e-3],
            "particles[1].position",
            "overlaps walls[1]",
        );
        accepts(TWO_SPHERES, |r| {
            r.particles[1].position = [1.08e-3, 0.0, 1.08e-3]
        });
        // Segment interior and rounded end.
        rejects(
            SLICE_2D,
            |r| r.particles[0].position = [1e-3, 0.5e-4, 0.0],
            "particles[0].position",
            "particle id 10 overlaps walls[0] (a segment)",
        );
        rejects(
            SLICE_2D,
            |r| r.particles[2].position = [9.95e-3, -1e-4, 0.0],
            "particles[2].position",
            "overlaps walls[0]",
        );
        accepts(SLICE_2D, |r| {
            r.particles[2].position = [9.95e-3, -1.5e-4, 0.0]
        });
    }

    #[test]
    fn walls_removed_at_the_start_are_ignored() {
        // The shutter plane (walls[2]) at y = 1e-2 with normal -y.
        rejects(
            SLICE_2D,
            |r| r.particles[2].position = [5e-3, 1.1e-2, 0.0],
            "particles[2].position",
            "behind plane walls[2]",
        );
        accepts(SLICE_2D, |r| {
            r.particles[2].position = [5e-3, 1.1e-2, 0.0];
            r.walls[2].remove_at = 0.0;
        });
    }

    #[test]
    fn closest_point_on_parallelogram() {
        let (c, a, b) = (DVec3::ZERO, DVec3::X, DVec3::new(0.5, 1.0, 0.0));
        let p = DVec3::new(0.7, 0.5, 2.0);
        assert!(
            (closest_on_parallelogram(p, c, a, b) - DVec3::new(0.7, 0.5, 0.0)).length() < 1e-15
        );
        let p = DVec3::new(-1.0, -1.0, 0.0);
        assert_eq!(closest_on_parallelogram(p, c, a, b), DVec3::ZERO);
        let p = DVec3::new(0.5, -1.0, 1.0);
        assert!(
            (closest_on_parallelogram(p, c, a, b) - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-15
        );
    }

    // -- output --------------------------------------------------------------------

    #[test]
    fn output_settings_are_checked() {
        let t = TWO_SPHERES;
        rejects(
            t,
            |r| r.output.trace = vec![0, 5],
            "output.trace[1]",
            "no particle has this id",
        );
        rejects(
            t,
            |r| r.output.trace = vec![1, 1],
            "output.trace[1]",
            "already listed",
        );
        rejects(
            t,
            |r| r.output.trace_interval = 0,
            "output.trace_interval",
            ">= 1",
        );
        rejects(
            t,
            |r| r.output.sample_interval = 0.0,
            "output.sample_interval",
            "> 0",
        );
        rejects(
            t,
            |r| r.output.checkpoint_interval = Some(0.0),
            "output.checkpoint_interval",
            "> 0",
        );
        rejects(
            t,
            |r| r.output.snapshot_interval = -1e-3,
            "output.snapshot_interval",
            ">= 0",
        );
        let case = accepts(t, |r| {
            r.output.checkpoint_interval = Some(2e-5);
            r.output.snapshot_interval = 1e-5;
        });
        assert_eq!(case.output.checkpoint_interval, 2e-5);
        assert_eq!(case.output.snapshot_interval, 1e-5);
    }

    // -- gas and die ------------------------------------------------------------------

    #[test]
    fn gas_grid_is_checked() {
        let t = SLICE_2D;
        fn gas(r: &mut RawCase) -> &mut RawGas {
            r.gas.as_mut().unwrap()
        }
        rejects(
            t,
            |r| gas(r).cells = [20, 0, 1],
            "gas.cells",
            "must be >= 1 (y is 0)",
        );
        rejects(
            t,
            |r| gas(r).cells = [20, 10, 2],
            "gas.cells",
            "z count must be 1 in a 2d case",
        );
        rejects(t, |r| gas(r).cell_size = 0.0, "gas.cell_size", "> 0");
        rejects(t, |r| gas(r).origin[0] = f64::NAN, "gas.origin", "finite");
        rejects(
            t,
            |r| gas(r).start_time = f64::NAN,
            "gas.start_time",
            "finite",
        );
        rejects(
            t,
            |r| gas(r).start_time = -1e-4,
            "gas.start_time",
            "must be >= 0 (seconds)",
        );
        rejects(
            t,
            |r| gas(r).x_max = RawGasBoundary::Wall,
            "gas.x_max",
            "must be \"periodic\" because gas.x_min is",
        );
        rejects(
            t,
            |r| gas(r).z_min = RawGasBoundary::Periodic,
            "gas.z_max",
            "periodic faces come in pairs",
        );
        rejects(t, |r| gas(r).viscosity = 0.0, "gas.viscosity", "> 0");
        rejects(t, |r| gas(r).temperature = -1.0, "gas.temperature", "> 0");
        rejects(t, |r| gas(r).pressure = 0.0, "gas.pressure", "> 0");
        rejects(t, |r| gas(r).molar_mass = 0.0, "gas.molar_mass", "> 0");
        rejects(
            t,
            |r| gas(r).blocked[0].max[1] = 0.0,
            "gas.blocked[0].max",
            "y is not",
        );
        accepts(TWO_SPHERES, |r| {
            let mut g = raw(SLICE_2D).gas.unwrap();
            g.cells = [4, 4, 4];
            g.z_min = RawGasBoundary::Outflow;
            r.gas = Some(g);
        });
    }

    #[test]
    fn die_box_is_checked() {
        rejects(
            SLICE_2D,
            |r| r.die.as_mut().unwrap().min[2] = 1.0,
            "die.max",
            "z is not",
        );
        rejects(
            SLICE_2D,
            |r| r.die.as_mut().unwrap().min[0] = f64::NAN,
            "die.min",
            "finite",
        );
    }

    // -- TOML-level errors -----------------------------------------------------------

    #[test]
    fn unknown_key_is_named_with_its_line() {
        let text = TWO_SPHERES.replace("end_time = 1e-4", "end_time = 1e-4\nend_tiem = 2.0");
        let (err, shown) = syntax(&text);
        assert!(
            shown.starts_with("case.toml:5:1: end_tiem: unknown field `end_tiem`"),
            "{shown}"
        );
        assert_eq!(err.field(), Some("end_tiem"));
        // Inside an array of tables the path gives the entry.
        let text = TWO_SPHERES.replace("id = 1\n", "id = 1\ncolour = \"red\"\n");
        let (err, shown) = syntax(&text);
        assert_eq!(err.field(), Some("particles[1].colour"), "{shown}");
        assert!(shown.contains("unknown field `colour`"), "{shown}");
        // Nested tables.
        let text = SLICE_2D.replace("y_max = \"outflow\"", "y_max = \"outflow\"\nfoo = 1");
        let (err, _) = syntax(&text);
        assert_eq!(err.field(), Some("gas.foo"));
    }

    #[test]
    fn wrong_type_and_keyword_errors_name_the_field() {
        let text = TWO_SPHERES.replace(
            "radius = 1e-4\nmaterial = \"glass\"\n\n[output]",
            "radius = \"big\"\nmaterial = \"glass\"\n\n[output]",
        );
        let (err, shown) = syntax(&text);
        assert_eq!(err.field(), Some("particles[1].radius"), "{shown}");
        assert!(shown.contains("invalid type"), "{shown}");
        let text = TWO_SPHERES.replace("kind = \"plane\"", "kind = \"disc\"");
        let (err, shown) = syntax(&text);
        assert_eq!(err.field(), Some("walls[0].kind"), "{shown}");
        assert!(shown.contains("`plane`, `rectangle`"), "{shown}");
        let text = TWO_SPHERES.replace("gravity = [0.0, 0.0, 0.0]", "gravity = [0.0, 0.0]");
        let (err, shown) = syntax(&text);
        assert_eq!(err.field(), Some("gravity"), "{shown}");
        let text = TWO_SPHERES.replace("end_time = 1e-4\n", "");
        let (_, shown) = syntax(&text);
        assert!(shown.contains("missing field `end_time`"), "{shown}");
    }

    #[test]
    fn toml_syntax_errors_name_file_and_line() {
        let text = TWO_SPHERES
            .replace("seed", "")
            .replace("end_time = 1e-4", "end_time = = 1");
        let (err, shown) = syntax(&text);
        assert!(shown.starts_with("case.toml:4:"), "{shown}");
        assert!(matches!(err, CaseError::Syntax { line: Some(4), .. }));
    }

    #[test]
    fn io_errors_name_the_file() {
        let missing = Path::new("/nonexistent/dir/case.toml");
        let err = load_case(missing).unwrap_err();
        assert!(matches!(err, CaseError::Io { .. }));
        assert_eq!(err.file(), missing);
        assert!(
            err.to_string()
                .starts_with("/nonexistent/dir/case.toml: cannot read")
        );
    }

    #[test]
    fn load_case_reads_a_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("case.toml");
        std::fs::write(&path, SLICE_2D).unwrap();
        assert_eq!(
            load_case(&path).unwrap(),
            parse_case(SLICE_2D, file()).unwrap()
        );
    }

    // -- writing -------------------------------------------------------------------

    #[track_caller]
    fn assert_round_trip(case: &Case) {
        let text = case.to_toml();
        let back = parse_case(&text, file()).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(&back, case, "{text}");
        // Writing is a fixed point: the file of the re-read case is the same.
        assert_eq!(back.to_toml(), text);
    }

    #[test]
    fn to_toml_round_trips() {
        assert_round_trip(&parse_case(TWO_SPHERES, file()).unwrap());
        assert_round_trip(&parse_case(SLICE_2D, file()).unwrap());
    }

    #[test]
    fn to_toml_writes_every_default() {
        let text = parse_case(TWO_SPHERES, file()).unwrap().to_toml();
        for key in [
            "time_step_fraction = 0.5",
            "seed = 1",
            "particle_particle = 0.05",
            "particle_wall = 0.1",
            "stop_time = 1e30",
            "remove_at = 1e30",
            "angular_velocity = [0.0, 0.0, 0.0]",
            "trace_interval = 1",
            "sample_interval = 0.0001",
            "checkpoint_interval = 1e-5",
            "snapshot_interval = 0.0",
            "vtk = false",
        ] {
            assert!(text.contains(key), "{key} missing from\n{text}");
        }
        let text = parse_case(SLICE_2D, file()).unwrap().to_toml();
        for key in ["enabled = true", "z_min = \"wall\"", "molar_mass = 0.0288"] {
            assert!(text.contains(key), "{key} missing from\n{text}");
        }
    }

    #[test]
    fn floats_round_trip_bit_for_bit() {
        let mut case = parse_case(TWO_SPHERES, file()).unwrap();
        let awkward = [
            0.1 + 0.2,
            std::f64::consts::PI,
            1e-300,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            -0.0,
            123_456_789.123_456_79,
            1.0 / 3.0,
            2.0f64.powi(60),
            f64::from_bits(0x4340_0000_0000_0001),
        ];
        let mut rnd = lcg(99);
        for (k, &v) in awkward.iter().enumerate() {
            case.gravity = DVec3::new(v, -v, rnd() * v);
            case.particles[0].velocity = DVec3::new(rnd(), -rnd() * 1e-7, rnd() * 1e12);
            case.materials[k % 2].density = v.abs().max(1e-300);
            assert_round_trip(&case);
        }
        let text = case.to_toml();
        let back = parse_case(&text, file()).unwrap();
        assert_eq!(back.gravity.x.to_bits(), case.gravity.x.to_bits());
    }

    #[test]
    fn material_names_are_escaped() {
        let mut case = parse_case(TWO_SPHERES, file()).unwrap();
        case.materials[0].name = "glass \"A\" \\ ünïcode\ttab".into();
        assert_round_trip(&case);
    }

    #[test]
    fn large_case_round_trips() {
        let case = validate(&lattice(10, 10, 10, 1e-4), file()).unwrap();
        assert_round_trip(&case);
    }
}
