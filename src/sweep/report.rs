//! `report.html` of a sweep directory: the runs with their parameters, key
//! results and links to each run's own report; replicate means; the
//! critical-velocity fits; the plots; the files; the sweep file. Offline
//! and relative-linked like the run report (same style sheet).

use super::aggregate::{Aggregate, RunResult};
use super::plan::Sweep;
use super::state::run_dir;
use crate::output::report::{CSS, href, html, number, value_text};
use crate::output::summary::Summary;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// Largest sweep whose runs' animations are shown on its page.
pub const ANIMATED_RUNS: usize = 4;

/// The value of a summary key shown in a column.
type Column = fn(&Summary) -> Option<Value>;

/// Results shown per run (the value, the heading); the first five are
/// numbers.
const COLUMNS: [(Column, &str); 6] = [
    (|s| s.mean_mass_flow_kg_s.map(Value::from), "M̄ (kg/s)"),
    (|s| s.fill_time_s.map(Value::from), "T̄ (s)"),
    (|s| s.m_star.map(Value::from), "M*"),
    (|s| s.fill_ratio.map(Value::from), "δ"),
    (|s| s.die_mass_kg.map(Value::from), "die mass (kg)"),
    (|s| s.regime.clone().map(Value::from), "regime"),
];

fn cell(v: Option<Value>) -> String {
    match v {
        Some(v) if v.is_number() => format!("<td class=\"num\">{}</td>", html(&value_text(&v))),
        Some(v) => format!("<td>{}</td>", html(&value_text(&v))),
        None => "<td>–</td>".into(),
    }
}

fn run_row(sweep: &Sweep, out: &Path, r: &RunResult) -> String {
    let mut row = String::from("<tr>");
    let rel = format!("runs/{}/report.html", r.run.name);
    if run_dir(out, &r.run.name).join("report.html").exists() {
        let _ = write!(
            row,
            "<td><a href=\"{}\"><code>{}</code></a></td>",
            href(&rel),
            html(&r.run.name)
        );
    } else {
        let _ = write!(row, "<td><code>{}</code></td>", html(&r.run.name));
    }
    for v in &r.run.values {
        match v {
            Some(v) => {
                let _ = write!(
                    row,
                    "<td class=\"num\">{}</td>",
                    html(&super::path::value_label(v))
                );
            }
            None => row.push_str("<td>base</td>"),
        }
    }
    if sweep.replicates > 1 {
        let _ = write!(row, "<td class=\"num\">{}</td>", r.run.seed);
    }
    match &r.summary {
        Some(s) => {
            for (value, _) in COLUMNS {
                row.push_str(&cell(value(s)));
            }
        }
        None => {
            let _ = write!(row, "<td colspan=\"{}\">not finished</td>", COLUMNS.len());
        }
    }
    row.push_str("</tr>\n");
    row
}

/// The page: a header with the sweep's facts and contents, then its sections.
pub fn html_page(sweep: &Sweep, out: &Path, agg: &Aggregate) -> String {
    let gifs: Vec<&str> = if agg.results.len() <= ANIMATED_RUNS {
        agg.results
            .iter()
            .map(|r| r.run.name.as_str())
            .filter(|n| run_dir(out, n).join("animation.gif").is_file())
            .collect()
    } else {
        vec![]
    };
    let mut h = String::new();
    header(&mut h, sweep, agg, !gifs.is_empty());
    runs_table(&mut h, sweep, out, agg);
    if !gifs.is_empty() {
        animations(&mut h, &gifs);
    }
    if sweep.replicates > 1 {
        replicate_means(&mut h, agg);
    }
    if !agg.fits.is_empty() {
        critical_velocity(&mut h, agg);
    }
    plots(&mut h, out, agg);
    files(&mut h, out);
    sweep_file(&mut h, sweep);
    h
}

/// The document head, the title, the facts line and the contents links;
/// `animated`: the page shows animations.
fn header(h: &mut String, sweep: &Sweep, agg: &Aggregate, animated: bool) {
    let finished = agg.results.iter().filter(|r| r.summary.is_some()).count();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>diefill sweep {n}</title>\n<style>{CSS}</style>\n</head>\n<body>\n\
         <h1>diefill sweep <code>{n}</code></h1>\n\
         <p class=\"meta\">base case {b}; {runs} runs ({finished} finished), {reps} replicate{s} per point; parameters: {p}</p>\n\
         <nav><a href=\"#runs\">Runs</a>{a}{g}{f}<a href=\"#plots\">Plots</a><a href=\"#files\">Files</a><a href=\"#sweep\">Sweep file</a></nav>\n",
        n = html(&sweep.name),
        b = html(&sweep.base),
        runs = sweep.runs.len(),
        reps = sweep.replicates,
        s = if sweep.replicates == 1 { "" } else { "s" },
        p = if sweep.parameters.is_empty() {
            "none".to_string()
        } else {
            sweep
                .parameters
                .iter()
                .map(|p| format!("<code>{}</code>", html(p)))
                .collect::<Vec<_>>()
                .join(", ")
        },
        a = if animated {
            "<a href=\"#animations\">Animations</a>"
        } else {
            ""
        },
        g = if sweep.replicates > 1 {
            "<a href=\"#groups\">Replicate means</a>"
        } else {
            ""
        },
        f = if agg.fits.is_empty() {
            ""
        } else {
            "<a href=\"#vc\">Critical velocity</a>"
        },
    );
}

/// The runs: parameters, seed, key results, each linked to its report.
fn runs_table(h: &mut String, sweep: &Sweep, out: &Path, agg: &Aggregate) {
    h.push_str("<h2 id=\"runs\">Runs</h2>\n<table>\n<tr><th>run</th>");
    for p in &sweep.parameters {
        let _ = write!(h, "<th><code>{}</code></th>", html(p));
    }
    if sweep.replicates > 1 {
        h.push_str("<th>seed</th>");
    }
    for (_, t) in COLUMNS {
        let _ = write!(h, "<th>{}</th>", html(t));
    }
    h.push_str("</tr>\n");
    for r in &agg.results {
        h.push_str(&run_row(sweep, out, r));
    }
    h.push_str("</table>\n");
}

/// Animations of small sweeps (e.g. vacuum and air side by side).
fn animations(h: &mut String, gifs: &[&str]) {
    h.push_str("<h2 id=\"animations\">Animations</h2>\n<div class=\"grid plots\">\n");
    for n in gifs {
        let rel = format!("runs/{n}/animation.gif");
        let _ = writeln!(
            h,
            "<figure><img class=\"anim\" src=\"{}\" alt=\"animation of {}\"><figcaption><code>{}</code></figcaption></figure>",
            href(&rel),
            html(n),
            html(n)
        );
    }
    h.push_str("</div>\n");
}

/// Mean ± standard deviation of the key results over each point's
/// replicates.
fn replicate_means(h: &mut String, agg: &Aggregate) {
    h.push_str(
        "<h2 id=\"groups\">Replicate means</h2>\n<table>\n<tr><th>point</th><th>finished</th>",
    );
    for (_, t) in COLUMNS.iter().take(5) {
        let _ = write!(h, "<th>{} mean ± s.d.</th>", html(t));
    }
    h.push_str("</tr>\n");
    let mut seen: Vec<&str> = vec![];
    for r in &agg.results {
        if seen.contains(&r.run.point.as_str()) {
            continue;
        }
        seen.push(&r.run.point);
        let members: Vec<&RunResult> = agg
            .results
            .iter()
            .filter(|q| q.run.point == r.run.point)
            .collect();
        let done: Vec<_> = members.iter().filter_map(|q| q.summary.as_ref()).collect();
        let _ = write!(
            h,
            "<tr><td><code>{}</code></td><td class=\"num\">{}/{}</td>",
            html(&r.run.point),
            done.len(),
            members.len()
        );
        for (value, _) in COLUMNS.iter().take(5) {
            let xs: Vec<f64> = done.iter().filter_map(|s| value(s)?.as_f64()).collect();
            let (m, s) = super::aggregate::mean_std(&xs);
            let text = match (m, s) {
                (Some(m), Some(s)) => format!("{} ± {}", number(m), number(s)),
                (Some(m), None) => number(m),
                _ => "–".into(),
            };
            let _ = write!(h, "<td class=\"num\">{}</td>", html(&text));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

/// The critical-velocity fits, one row per group.
fn critical_velocity(h: &mut String, agg: &Aggregate) {
    h.push_str("<h2 id=\"vc\">Critical velocity</h2>\n<p>Fit of δ = (v<sub>c</sub>/v<sub>s</sub>)<sup>α</sup> to the runs with 0 &lt; δ &lt; 1 (physics.md Eq. 3.26–3.27), per group of runs that differ only in the shoe speed.</p>\n\
         <table>\n<tr><th>group</th><th>v<sub>c</sub> (m/s)</th><th>α</th><th>R²</th><th>points / runs</th></tr>\n");
    for f in &agg.fits {
        match &f.fit {
            Ok(x) => {
                let pm = |v: f64, e: Option<f64>| match e {
                    Some(e) => format!("{} ± {}", number(v), number(e)),
                    None => number(v),
                };
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{} / {}</td></tr>",
                    html(&f.label),
                    html(&pm(x.v_c, x.v_c_stderr)),
                    html(&pm(x.alpha, x.alpha_stderr)),
                    number(x.r_squared),
                    x.points,
                    x.runs
                );
            }
            Err(e) => {
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td colspan=\"4\">no fit: {}</td></tr>",
                    html(&f.label),
                    html(e)
                );
            }
        }
    }
    h.push_str("</table>\n");
}

/// Every plot image in the sweep directory, with a link to its data.
fn plots(h: &mut String, out: &Path, agg: &Aggregate) {
    h.push_str("<h2 id=\"plots\">Plots</h2>\n<div class=\"grid plots\">\n");
    let mut any = false;
    for p in &agg.files {
        let Ok(rel) = p.strip_prefix(out) else {
            continue;
        };
        let rel = rel.to_string_lossy().replace('\\', "/");
        if !rel.ends_with(".png") {
            continue;
        }
        any = true;
        let csv = rel.trim_end_matches(".png").to_string() + ".csv";
        let _ = writeln!(
            h,
            "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{} (<a href=\"{}\">data</a>)</figcaption></figure>",
            href(&rel),
            html(&rel),
            html(&rel),
            href(&csv)
        );
    }
    h.push_str("</div>\n");
    if !any {
        h.push_str("<p>No plots yet: no run has finished.</p>\n");
    }
}

/// Links to the sweep directory's result files that exist.
fn files(h: &mut String, out: &Path) {
    h.push_str("<h2 id=\"files\">Files</h2>\n<ul>\n");
    for name in [
        "results.csv",
        "results.json",
        "groups.csv",
        "critical_velocity.csv",
        "timings.csv",
        "sweep.json",
        "sweep.log",
    ] {
        if out.join(name).exists() {
            let _ = writeln!(h, "<li><a href=\"{}\">{}</a></li>", href(name), html(name));
        }
    }
    h.push_str("</ul>\n");
}

/// The sweep file as given, with a link to the stored copy.
fn sweep_file(h: &mut String, sweep: &Sweep) {
    let _ = write!(
        h,
        "<h2 id=\"sweep\">Sweep file</h2>\n<p><a href=\"sweep.toml\">sweep.toml</a></p>\n<pre>{}</pre>\n</body>\n</html>\n",
        html(&sweep.text)
    );
}
