//! Lexer and parser of the original program's command decks: one command
//! per line, a keyword followed by numbers, words and `name(args)` groups
//! (`dwall fp(x1 y1 z1 x2 y2 z2) vel(vx vy vz) mat(M)`). Every command and
//! option is mapped explicitly here; anything else is an
//! [`ImportError::Line`] naming the file, the line and the command.
//!
//! Keywords are matched without regard to case; numbers may use a Fortran
//! `d` exponent (`1.0d-3`). Blank lines are skipped; reading ends at
//! `stop`, as in the original program (later lines are never read).

use super::ImportError;
use std::path::{Path, PathBuf};

/// A property command of a material/particle type (`dia D T`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Property {
    /// `dia`: diameter, m.
    Diameter,
    /// `ymd`: Young's modulus, Pa.
    Youngs,
    /// `prat`: Poisson's ratio.
    Poisson,
    /// `dens`: density, kg/m³.
    Density,
    /// `fric`: friction coefficient.
    Friction,
    /// `yie`: yield stress, Pa (huge = purely elastic).
    Yield,
}

impl Property {
    pub fn keyword(self) -> &'static str {
        match self {
            Property::Diameter => "dia",
            Property::Youngs => "ymd",
            Property::Poisson => "prat",
            Property::Density => "dens",
            Property::Friction => "fric",
            Property::Yield => "yie",
        }
    }
}

/// End points, velocity and material of a wall (`dwall`, `awall`); the
/// groups a command leaves out are `None`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WallGroups {
    /// `fp(x1 y1 z1 x2 y2 z2)`.
    pub fp: Option<[[f64; 3]; 2]>,
    /// `vel(vx vy vz)`.
    pub vel: Option<[f64; 3]>,
    /// `mat(M)`.
    pub mat: Option<u32>,
}

/// One deck command.
#[derive(Debug, Clone, PartialEq)]
pub enum Cmd {
    /// `start X Y Z n1 n2 n3 [log]`.
    Start { extents: [f64; 3], log: bool },
    /// `2-D`.
    TwoD,
    /// `dia|ymd|prat|dens|fric|yie VALUE TYPE`.
    Property {
        property: Property,
        value: f64,
        kind: u32,
    },
    /// `damp β 0.5 1 0 f`: `particle_particle` when f = 1.
    Damp { beta: f64, particle_particle: bool },
    /// `grav gx gy gz`.
    Grav([f64; 3]),
    /// `dwall fp(..) vel(..) mat(..)`.
    Dwall(WallGroups),
    /// `awall N fp(..) vel(..) mat(..)`.
    Awall { number: usize, groups: WallGroups },
    /// `agglom cub K x0 x1 y0 y1 z0 z1`.
    Agglom {
        region: u32,
        min: [f64; 3],
        max: [f64; 3],
    },
    /// `rgenerate N T K s`.
    Rgenerate {
        count: usize,
        kind: u32,
        region: u32,
        seed: u64,
    },
    /// `frac f`.
    Frac(f64),
    /// `anim on N` (Some(N)) or `anim off` (None).
    Anim(Option<u64>),
    /// `layers N`.
    Layers(u64),
    /// `plot WORD...`.
    Plot(Vec<String>),
    /// `cyc N`.
    Cyc(u64),
    /// `pri WORD...`.
    Pri(Vec<String>),
    /// `save NAME`.
    Save(String),
    /// `restart NAME`.
    Restart(String),
    /// `gas`.
    Gas,
}

/// A command with where it was written.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// 1-based line number.
    pub line: usize,
    /// The line as written (trimmed), for messages.
    pub text: String,
    pub cmd: Cmd,
}

/// A parsed deck.
#[derive(Debug, Clone, PartialEq)]
pub struct Deck {
    pub file: PathBuf,
    pub commands: Vec<Command>,
}

impl Deck {
    /// An error at `c`.
    pub fn error(&self, c: &Command, message: impl Into<String>) -> ImportError {
        line_error(&self.file, c.line, &c.text, message)
    }
}

/// An [`ImportError::Line`].
pub fn line_error(
    file: &Path,
    line: usize,
    command: &str,
    message: impl Into<String>,
) -> ImportError {
    ImportError::Line {
        file: file.to_path_buf(),
        line,
        command: command.to_string(),
        message: message.into(),
    }
}

/// The `pri` words and what they print.
pub const PRINT_WORDS: [(&str, &str); 4] = [
    ("mas", "mass in the die"),
    ("zda", "zone data"),
    ("cel", "cell data"),
    ("bal", "ball data"),
];

/// Split a line into tokens: plain words, and `name(args)` groups kept
/// whole (spaces inside the parentheses allowed).
fn tokens(text: &str) -> Result<Vec<String>, String> {
    let mut out = vec![];
    let mut cur = String::new();
    let mut depth = 0usize;
    for ch in text.chars() {
        match ch {
            '(' => {
                if depth > 0 {
                    return Err("nested parentheses".into());
                }
                depth = 1;
                cur.push(ch);
            }
            ')' => {
                if depth == 0 {
                    return Err("')' without '('".into());
                }
                depth = 0;
                cur.push(ch);
                out.push(std::mem::take(&mut cur));
            }
            c if c.is_whitespace() && depth == 0 => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
            c if c.is_whitespace() => {
                if !cur.ends_with(' ') && !cur.ends_with('(') {
                    cur.push(' ');
                }
            }
            c => {
                if depth == 0 && cur.ends_with(')') {
                    out.push(std::mem::take(&mut cur));
                }
                cur.push(c);
            }
        }
    }
    if depth > 0 {
        return Err("'(' without ')'".into());
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    Ok(out)
}

/// A real number; a Fortran `d` exponent is read as `e`.
pub fn number(s: &str) -> Option<f64> {
    let t = s.replace(['d', 'D'], "e");
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

fn whole(s: &str) -> Option<u64> {
    s.parse::<u64>().ok()
}

/// Parse deck text (`file` is used in messages only).
pub fn parse(text: &str, file: &Path) -> Result<Deck, ImportError> {
    let mut commands = vec![];
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() {
            continue;
        }
        let err = |m: String| line_error(file, line, trimmed, m);
        let toks = tokens(trimmed).map_err(|m| err(format!("cannot read the line: {m}")))?;
        let keyword = toks[0].to_ascii_lowercase();
        let args = &toks[1..];
        if keyword == "stop" {
            if !args.is_empty() {
                return Err(err("`stop` takes no options".into()));
            }
            break;
        }
        let cmd = parse_command(&keyword, args).map_err(err)?;
        commands.push(Command {
            line,
            text: trimmed.to_string(),
            cmd,
        });
    }
    Ok(Deck {
        file: file.to_path_buf(),
        commands,
    })
}

fn count(args: &[String], n: usize, usage: &str) -> Result<(), String> {
    if args.len() == n {
        Ok(())
    } else {
        Err(format!(
            "expected {n} values, found {}; usage: {usage}",
            args.len()
        ))
    }
}

fn nums<const N: usize>(args: &[String], usage: &str) -> Result<[f64; N], String> {
    let mut out = [0.0; N];
    for (o, a) in out.iter_mut().zip(args) {
        *o = number(a).ok_or_else(|| format!("'{a}' is not a number; usage: {usage}"))?;
    }
    Ok(out)
}

fn int(a: &str, what: &str, usage: &str) -> Result<u64, String> {
    whole(a).ok_or_else(|| format!("{what} '{a}' is not a whole number >= 0; usage: {usage}"))
}

fn parse_command(keyword: &str, args: &[String]) -> Result<Cmd, String> {
    let property = match keyword {
        "dia" => Some(Property::Diameter),
        "ymd" => Some(Property::Youngs),
        "prat" => Some(Property::Poisson),
        "dens" => Some(Property::Density),
        "fric" => Some(Property::Friction),
        "yie" => Some(Property::Yield),
        _ => None,
    };
    if let Some(property) = property {
        let usage = format!("{} VALUE TYPE", property.keyword());
        count(args, 2, &usage)?;
        let [value] = nums::<1>(args, &usage)?;
        let kind = int(&args[1], "type", &usage)? as u32;
        return Ok(Cmd::Property {
            property,
            value,
            kind,
        });
    }
    match keyword {
        "start" => parse_start(args),
        "2-d" => {
            count(args, 0, "2-D")?;
            Ok(Cmd::TwoD)
        }
        "damp" => parse_damp(args),
        "grav" => {
            let usage = "grav GX GY GZ";
            count(args, 3, usage)?;
            Ok(Cmd::Grav(nums::<3>(args, usage)?))
        }
        "dwall" => {
            let groups = wall_groups(args)?;
            if groups.fp.is_none() || groups.mat.is_none() {
                return Err(
                    "dwall needs fp(x1 y1 z1 x2 y2 z2) and mat(M) (vel(vx vy vz) is optional)"
                        .into(),
                );
            }
            Ok(Cmd::Dwall(groups))
        }
        "awall" => parse_awall(args),
        "agglom" => parse_agglom(args),
        "rgenerate" => {
            let usage = "rgenerate N TYPE REGION SEED";
            count(args, 4, usage)?;
            Ok(Cmd::Rgenerate {
                count: int(&args[0], "count", usage)? as usize,
                kind: int(&args[1], "type", usage)? as u32,
                region: int(&args[2], "region", usage)? as u32,
                seed: int(&args[3], "seed", usage)?,
            })
        }
        "frac" => {
            count(args, 1, "frac F")?;
            Ok(Cmd::Frac(nums::<1>(args, "frac F")?[0]))
        }
        "anim" => parse_anim(args),
        "layers" => {
            count(args, 1, "layers N")?;
            Ok(Cmd::Layers(int(&args[0], "layers", "layers N")?))
        }
        // Purely visual: every word is accepted.
        "plot" => Ok(Cmd::Plot(args.to_vec())),
        "cyc" => {
            count(args, 1, "cyc N")?;
            Ok(Cmd::Cyc(int(&args[0], "cycles", "cyc N")?))
        }
        "pri" => parse_pri(args),
        "save" => {
            count(args, 1, "save NAME")?;
            Ok(Cmd::Save(args[0].clone()))
        }
        "restart" => {
            count(args, 1, "restart NAME")?;
            Ok(Cmd::Restart(args[0].clone()))
        }
        "gas" => {
            count(args, 0, "gas")?;
            Ok(Cmd::Gas)
        }
        _ => Err(format!(
            "unknown command '{keyword}' (the importer knows: start 2-D dia ymd prat dens fric \
             yie damp grav dwall awall agglom rgenerate frac anim layers plot cyc pri save \
             restart gas stop)"
        )),
    }
}

/// `start X Y Z n1 n2 n3 [log]`.
fn parse_start(args: &[String]) -> Result<Cmd, String> {
    let usage = "start X Y Z n1 n2 n3 [log]";
    let log = args.len() == 7 && args[6].eq_ignore_ascii_case("log");
    if !(args.len() == 6 || log) {
        if args.len() == 7 {
            return Err(format!(
                "unknown option '{}' (only `log` is known); usage: {usage}",
                args[6]
            ));
        }
        count(args, 6, usage)?;
    }
    let extents = nums::<3>(args, usage)?;
    for a in &args[3..6] {
        int(a, "array limit", usage)?;
    }
    Ok(Cmd::Start { extents, log })
}

/// `damp BETA 0.5 1 0 F`.
fn parse_damp(args: &[String]) -> Result<Cmd, String> {
    let usage = "damp BETA 0.5 1 0 F (F = 1 particle-particle, 0 particle-wall)";
    count(args, 5, usage)?;
    let [beta, a, b, c, f] = nums::<5>(args, usage)?;
    if (a, b, c) != (0.5, 1.0, 0.0) {
        return Err(format!(
            "options a b c = {a} {b} {c}: only 0.5 1 0 (the values of the reference \
             decks) have a known meaning"
        ));
    }
    let particle_particle = match f {
        1.0 => true,
        0.0 => false,
        _ => {
            return Err(format!(
                "last flag {f}: must be 1 (particle-particle) or 0 (particle-wall)"
            ));
        }
    };
    Ok(Cmd::Damp {
        beta,
        particle_particle,
    })
}

/// `awall N fp(..) vel(..) mat(..)`, at least one group.
fn parse_awall(args: &[String]) -> Result<Cmd, String> {
    let usage = "awall N fp(x1 y1 z1 x2 y2 z2) vel(vx vy vz) mat(M)";
    let Some(first) = args.first() else {
        return Err(format!("missing wall number; usage: {usage}"));
    };
    let number = int(first, "wall number", usage)? as usize;
    let groups = wall_groups(&args[1..])?;
    if groups == WallGroups::default() {
        return Err(format!("nothing to alter; usage: {usage}"));
    }
    Ok(Cmd::Awall { number, groups })
}

/// `agglom cub K x0 x1 y0 y1 z0 z1`.
fn parse_agglom(args: &[String]) -> Result<Cmd, String> {
    let usage = "agglom cub K x0 x1 y0 y1 z0 z1";
    count(args, 8, usage)?;
    if !args[0].eq_ignore_ascii_case("cub") {
        return Err(format!(
            "region shape '{}': only `cub` (a box) is known",
            args[0]
        ));
    }
    let region = int(&args[1], "region", usage)? as u32;
    let [x0, x1, y0, y1, z0, z1] = nums::<6>(&args[2..], usage)?;
    Ok(Cmd::Agglom {
        region,
        min: [x0, y0, z0],
        max: [x1, y1, z1],
    })
}

/// `anim on N` or `anim off`.
fn parse_anim(args: &[String]) -> Result<Cmd, String> {
    let usage = "anim on N | anim off";
    match args.first().map(|a| a.to_ascii_lowercase()).as_deref() {
        Some("on") => {
            count(args, 2, usage)?;
            Ok(Cmd::Anim(Some(int(&args[1], "frame interval", usage)?)))
        }
        Some("off") => {
            count(args, 1, usage)?;
            Ok(Cmd::Anim(None))
        }
        _ => Err(format!("usage: {usage}")),
    }
}

/// `pri WORD..`, each a known print option.
fn parse_pri(args: &[String]) -> Result<Cmd, String> {
    for a in args {
        if !PRINT_WORDS.iter().any(|(w, _)| a.eq_ignore_ascii_case(w)) {
            return Err(format!(
                "unknown option '{a}'; known: {}",
                PRINT_WORDS
                    .iter()
                    .map(|(w, m)| format!("{w} ({m})"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
    }
    Ok(Cmd::Pri(args.to_vec()))
}

/// The `fp(..)`, `vel(..)`, `mat(..)` groups of a wall command.
fn wall_groups(args: &[String]) -> Result<WallGroups, String> {
    let mut g = WallGroups::default();
    for a in args {
        let Some(open) = a.find('(') else {
            return Err(format!(
                "'{a}': expected fp(x1 y1 z1 x2 y2 z2), vel(vx vy vz) or mat(M)"
            ));
        };
        let name = a[..open].to_ascii_lowercase();
        let inner = &a[open + 1..a.len() - 1];
        let vals: Vec<&str> = inner.split_whitespace().collect();
        let reals = || -> Option<Vec<f64>> { vals.iter().map(|v| number(v)).collect() };
        match name.as_str() {
            "fp" if g.fp.is_none() => match reals() {
                Some(v) if v.len() == 6 => g.fp = Some([[v[0], v[1], v[2]], [v[3], v[4], v[5]]]),
                _ => {
                    return Err(format!(
                        "bad {a}: fp(...) needs six numbers x1 y1 z1 x2 y2 z2"
                    ));
                }
            },
            "vel" if g.vel.is_none() => match reals() {
                Some(v) if v.len() == 3 => g.vel = Some([v[0], v[1], v[2]]),
                _ => return Err(format!("bad {a}: vel(...) needs three numbers vx vy vz")),
            },
            "mat" if g.mat.is_none() => match vals.as_slice() {
                [m] if whole(m).is_some() => g.mat = Some(whole(m).unwrap() as u32),
                _ => return Err(format!("bad {a}: mat(...) needs one type number")),
            },
            "fp" | "vel" | "mat" => return Err(format!("{name}(...) given twice")),
            _ => {
                return Err(format!(
                    "unknown option '{name}(...)' (known: fp, vel, mat)"
                ));
            }
        }
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(line: &str) -> Result<Cmd, ImportError> {
        parse(line, Path::new("t.deck")).map(|d| d.commands[0].cmd.clone())
    }

    #[test]
    fn wall_groups_are_read_with_spaces_inside_parentheses() {
        let c = one("dwall fp(0.02 0.002 0.000325 0.02 0.009 0.000325) vel(0.0 -0.15 0) mat(3)")
            .unwrap();
        assert_eq!(
            c,
            Cmd::Dwall(WallGroups {
                fp: Some([[0.02, 0.002, 0.000325], [0.02, 0.009, 0.000325]]),
                vel: Some([0.0, -0.15, 0.0]),
                mat: Some(3),
            })
        );
        let c = one("awall 9 vel(-0.07 0 0)").unwrap();
        assert!(matches!(c, Cmd::Awall { number: 9, .. }));
    }

    #[test]
    fn fortran_exponents_and_case_are_accepted() {
        assert_eq!(
            one("YMD 2.1d11 3").unwrap(),
            Cmd::Property {
                property: Property::Youngs,
                value: 2.1e11,
                kind: 3
            }
        );
    }

    /// Every error names file, line and the command as written.
    #[test]
    fn errors_name_file_line_and_command() {
        let text = "2-D\n\ndwall fp(0.1 0.2 0.3) mat(3)\n";
        let e = parse(text, Path::new("p.deck")).unwrap_err();
        let shown = e.to_string();
        assert!(
            shown.starts_with("p.deck:3: `dwall fp(0.1 0.2 0.3) mat(3)`"),
            "{shown}"
        );
        assert!(shown.contains("six numbers"), "{shown}");
        for (bad, needle) in [
            ("hello 1 2", "unknown command 'hello'"),
            ("dwall fp(1 2 3 4 5 6 mat(3)", "nested"),
            (
                "dwall fp(1 2 3 4 5 6) col(1) mat(3)",
                "unknown option 'col(...)'",
            ),
            ("damp 0.05 0.4 1 0 1", "only 0.5 1 0"),
            ("pri mas xyz", "unknown option 'xyz'"),
            ("start 1 1 1 1 1 1 verbose", "unknown option 'verbose'"),
            ("agglom sph 1 0 1 0 1 0 1", "only `cub`"),
        ] {
            let shown = parse(bad, Path::new("p.deck")).unwrap_err().to_string();
            assert!(shown.starts_with(&format!("p.deck:1: `{bad}`")), "{shown}");
            assert!(shown.contains(needle), "{bad}: {shown}");
        }
    }

    #[test]
    fn reading_ends_at_stop() {
        let d = parse("cyc 10\nstop\nwhatever follows", Path::new("f.deck")).unwrap();
        assert_eq!(d.commands.len(), 1);
    }

    #[test]
    fn visual_commands_accept_any_words() {
        assert_eq!(
            one("plot axes wal cir fvel something").unwrap(),
            Cmd::Plot(vec![
                "axes".into(),
                "wal".into(),
                "cir".into(),
                "fvel".into(),
                "something".into()
            ])
        );
        assert_eq!(one("anim on 1000").unwrap(), Cmd::Anim(Some(1000)));
        assert_eq!(one("layers 500").unwrap(), Cmd::Layers(500));
    }
}
