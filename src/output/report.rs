//! `report.html`: one page that shows a run directory — the summary
//! table (summary.json), the animation, a selection of snapshots, the
//! plots with links to their CSV data, the ParaView collections, the data
//! files, the case (case.toml, scenario.toml) and the log.
//!
//! The page is self-contained for offline viewing: inline CSS, no
//! scripts, no external assets, and every link relative to the run
//! directory, so the directory can be moved or archived whole. Call
//! [`write_report`] after the run's files (summary.json, plots, frames)
//! are written; it reads whatever is there and leaves out what is not.

use crate::output::atomic::write_atomic;
use crate::output::summary::{Summary, defined};
use serde_json::Value;
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

/// Largest part of case.toml / log.txt shown inline (bytes).
pub const INLINE_TEXT_LIMIT: usize = 200_000;
/// Snapshots shown on the page (evenly spaced over the run).
pub const SNAPSHOTS_SHOWN: usize = 12;

pub(crate) const CSS: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:0 auto;max-width:1200px;padding:0 1.2em 3em;color:#222;background:#fff}\
h1{font-size:1.5em;margin:1em 0 .2em}h2{font-size:1.2em;border-bottom:1px solid #ddd;padding-bottom:.2em;margin-top:1.8em}\
.meta{color:#555;font-size:.9em}nav a{margin-right:1em}\
table{border-collapse:collapse;font-size:.9em}td,th{border:1px solid #ddd;padding:.25em .6em;text-align:left;vertical-align:top}\
th{background:#f4f4f4}td.num{font-family:ui-monospace,monospace;white-space:nowrap}\
.grid{display:flex;flex-wrap:wrap;gap:.8em}figure{margin:0}figure img{max-width:100%;border:1px solid #ddd}\
.grid figure{width:calc(33% - .6em)}figcaption{font-size:.85em;color:#555}\
.plots figure{width:calc(50% - .5em)}img.anim{max-width:100%;border:1px solid #ddd}\
pre{background:#f7f7f7;border:1px solid #e3e3e3;padding:.6em;overflow:auto;max-height:40em;font-size:.85em}\
@media(max-width:800px){.grid figure,.plots figure{width:100%}}";

/// Escape text for HTML.
pub fn html(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

/// A relative link target: path segments percent-encoded where needed.
pub(crate) fn href(rel: &str) -> String {
    let mut o = String::new();
    for b in rel.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~/=+".contains(&b) {
            o.push(b as char);
        } else {
            let _ = write!(o, "%{b:02X}");
        }
    }
    o
}

/// A summary value as text: numbers with 6 significant digits, arrays as
/// lists, objects as `key: value` lines.
pub(crate) fn value_text(v: &Value) -> String {
    match v {
        Value::Null => "–".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => i.to_string(),
            (None, Some(f)) => number(f),
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        Value::Array(a) => a.iter().map(value_text).collect::<Vec<_>>().join(", "),
        Value::Object(o) => o
            .iter()
            .map(|(k, v)| format!("{k}: {}", value_text(v)))
            .collect::<Vec<_>>()
            .join("\n"),
    }
}

pub(crate) fn number(f: f64) -> String {
    if f == 0.0 {
        "0".into()
    } else if (1e-3..1e6).contains(&f.abs()) {
        let d = (5 - f.abs().log10().floor() as i32).max(0) as usize;
        let s = format!("{f:.d$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').into()
        } else {
            s
        }
    } else {
        let s = format!("{f:.5e}");
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

/// Files in `dir/sub` with extension `ext`, sorted, as paths relative to
/// `dir`.
fn listing(dir: &Path, sub: &str, ext: &str) -> Vec<String> {
    let d = if sub.is_empty() {
        dir.to_path_buf()
    } else {
        dir.join(sub)
    };
    let Ok(rd) = std::fs::read_dir(&d) else {
        return vec![];
    };
    let mut v: Vec<String> = rd
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.ends_with(ext) && !n.ends_with(".tmp"))
        .map(|n| {
            if sub.is_empty() {
                n
            } else {
                format!("{sub}/{n}")
            }
        })
        .collect();
    v.sort();
    v
}

/// Text of `dir/name`, cut at [`INLINE_TEXT_LIMIT`] (on a line end).
fn inline_text(dir: &Path, name: &str) -> Option<String> {
    let t = std::fs::read_to_string(dir.join(name)).ok()?;
    if t.len() <= INLINE_TEXT_LIMIT {
        return Some(t);
    }
    let mut cut = INLINE_TEXT_LIMIT;
    while !t.is_char_boundary(cut) {
        cut -= 1;
    }
    let cut = t[..cut].rfind('\n').map_or(cut, |k| k + 1);
    Some(format!(
        "{}\n… ({} more bytes: see {name})\n",
        &t[..cut],
        t.len() - cut
    ))
}

/// Step number of a frame file `…_<step>.png`.
fn frame_step(name: &str) -> Option<u64> {
    name.rsplit('_').next()?.split('.').next()?.parse().ok()
}

/// Write `dir/report.html` for the run directory `dir`.
pub fn write_report(dir: &Path) -> io::Result<()> {
    let page = report_html(dir)?;
    write_atomic(&dir.join("report.html"), page.as_bytes())
}

/// The page's HTML for the run directory `dir`.
pub fn report_html(dir: &Path) -> io::Result<String> {
    let name = dir
        .canonicalize()
        .unwrap_or_else(|_| PathBuf::from(dir))
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    let summary: Option<Summary> = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let manifest: Value = std::fs::read_to_string(dir.join("manifest.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Value::Null);

    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>diefill run {}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>diefill run <code>{}</code></h1>\n",
        html(&name),
        html(&name)
    );
    meta_line(&mut h, &manifest);
    let frames = listing(dir, "snapshots", ".png");
    let plots = listing(dir, "plots", ".png");
    let has_gif = dir.join("animation.gif").is_file();
    nav(&mut h, has_gif, !frames.is_empty(), !plots.is_empty());
    summary_table(&mut h, summary.as_ref());
    if has_gif {
        h.push_str("<h2 id=\"animation\">Animation</h2>\n<p><img class=\"anim\" src=\"animation.gif\" alt=\"animation of the fill\"></p>\n");
    }
    if !frames.is_empty() {
        snapshots(&mut h, &frames, summary.as_ref());
    }
    if !plots.is_empty() {
        plot_grid(&mut h, dir, &plots);
    }
    file_list(&mut h, dir);
    case_and_log(&mut h, dir);
    h.push_str("</body>\n</html>\n");
    Ok(h)
}

/// The line of who ran what, when, from the manifest.
fn meta_line(h: &mut String, manifest: &Value) {
    if manifest.is_object() {
        let m = |k: &str| value_text(&manifest[k]);
        let _ = writeln!(
            h,
            "<p class=\"meta\">diefill {} ({}), {} model, seed {}, {} threads; started {}, finished {}; {}</p>",
            html(&m("version")),
            html(&m("git_commit")),
            html(&m("dimension")),
            html(&m("seed")),
            html(&m("threads")),
            html(&m("start_time")),
            html(&m("end_time")),
            html(
                &manifest["command_line"]
                    .as_array()
                    .map(|a| a
                        .iter()
                        .filter_map(Value::as_str)
                        .collect::<Vec<_>>()
                        .join(" "))
                    .unwrap_or_default()
            )
        );
    }
}

/// The page's table of contents.
fn nav(h: &mut String, has_gif: bool, has_frames: bool, has_plots: bool) {
    let mut nav = vec![("summary", "Summary")];
    if has_gif {
        nav.push(("animation", "Animation"));
    }
    if has_frames {
        nav.push(("snapshots", "Snapshots"));
    }
    if has_plots {
        nav.push(("plots", "Plots"));
    }
    nav.extend([("files", "Files"), ("case", "Case"), ("log", "Log")]);
    h.push_str("<nav>");
    for (id, t) in &nav {
        let _ = write!(h, "<a href=\"#{id}\">{t}</a>");
    }
    h.push_str("</nav>\n");
}

/// Every key of summary.json and its value.
fn summary_table(h: &mut String, summary: Option<&Summary>) {
    h.push_str("<h2 id=\"summary\">Summary</h2>\n");
    match summary {
        Some(s) => {
            h.push_str("<table>\n<tr><th>key</th><th>value</th></tr>\n");
            for (k, v) in &s.to_value() {
                let text = html(&value_text(v)).replace('\n', "<br>");
                let class = if v.is_number() { " class=\"num\"" } else { "" };
                let _ = writeln!(
                    h,
                    "<tr><td><code>{}</code></td><td{class}>{text}</td></tr>",
                    html(k)
                );
            }
            h.push_str("</table>\n");
        }
        None => h.push_str("<p>No summary.json: the run has not finished (see the log).</p>\n"),
    }
}

/// A few frames spread over the fill, with their steps and times.
fn snapshots(h: &mut String, frames: &[String], summary: Option<&Summary>) {
    let dt = summary.and_then(|s| defined(Some(s.dt_s)));
    let n = frames.len();
    let shown = SNAPSHOTS_SHOWN.min(n);
    let _ = writeln!(
        h,
        "<h2 id=\"snapshots\">Snapshots</h2>\n<p>{shown} of {n} frames; all are in <a href=\"snapshots/\">snapshots/</a>.</p>\n<div class=\"grid\">"
    );
    let mut last = usize::MAX;
    for k in 0..shown {
        let idx = if shown > 1 {
            k * (n - 1) / (shown - 1)
        } else {
            0
        };
        if idx == last {
            continue;
        }
        last = idx;
        let f = &frames[idx];
        let caption = match (frame_step(f), dt) {
            (Some(s), Some(dt)) => format!("step {s}, t = {:.3} ms", s as f64 * dt * 1e3),
            (Some(s), None) => format!("step {s}"),
            _ => f.clone(),
        };
        let _ = writeln!(
            h,
            "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\" loading=\"lazy\"></a><figcaption>{1}</figcaption></figure>",
            href(f),
            html(&caption)
        );
    }
    h.push_str("</div>\n");
}

/// Every plot, with a link to its data.
fn plot_grid(h: &mut String, dir: &Path, plots: &[String]) {
    h.push_str("<h2 id=\"plots\">Plots</h2>\n<div class=\"grid plots\">\n");
    for p in plots {
        let csv = format!("{}.csv", p.trim_end_matches(".png"));
        let stem = p.trim_start_matches("plots/").trim_end_matches(".png");
        let data = if dir.join(&csv).is_file() {
            format!(" (<a href=\"{}\">data</a>)", href(&csv))
        } else {
            String::new()
        };
        let _ = writeln!(
            h,
            "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\" loading=\"lazy\"></a><figcaption>{1}{data}</figcaption></figure>",
            href(p),
            html(stem)
        );
    }
    h.push_str("</div>\n");
}

/// Every file of the run directory worth opening.
fn file_list(h: &mut String, dir: &Path) {
    let pvds = listing(dir, "vtk", ".pvd");
    h.push_str("<h2 id=\"files\">Files</h2>\n<ul>\n");
    let mut files = listing(dir, "", ".csv");
    files.extend(listing(dir, "", ".json"));
    files.extend(listing(dir, "", ".toml"));
    files.extend(listing(dir, "", ".txt"));
    for f in &files {
        let _ = writeln!(h, "<li><a href=\"{}\">{}</a></li>", href(f), html(f));
    }
    for p in &pvds {
        let _ = writeln!(
            h,
            "<li><a href=\"{}\">{}</a> (ParaView time series)</li>",
            href(p),
            html(p)
        );
    }
    if dir.join("checkpoints").is_dir() {
        h.push_str("<li><a href=\"checkpoints/\">checkpoints/</a> (resume, settled bed)</li>\n");
    }
    h.push_str("</ul>\n");
}

/// The case files and the log, inline.
fn case_and_log(h: &mut String, dir: &Path) {
    h.push_str("<h2 id=\"case\">Case</h2>\n");
    let mut any = false;
    for (f, what) in [
        ("scenario.toml", "the scenario the case was built from"),
        ("case.toml", "the fully resolved case"),
    ] {
        if let Some(t) = inline_text(dir, f) {
            any = true;
            let open = if f == "scenario.toml" || t.len() < 20_000 {
                " open"
            } else {
                ""
            };
            let _ = writeln!(
                h,
                "<details{open}><summary><a href=\"{f}\">{f}</a>: {what}</summary>\n<pre>{}</pre></details>",
                html(&t)
            );
        }
    }
    if !any {
        h.push_str("<p>No case file in the run directory.</p>\n");
    }
    h.push_str("<h2 id=\"log\">Log</h2>\n");
    match inline_text(dir, "log.txt") {
        Some(t) => {
            let _ = writeln!(
                h,
                "<details open><summary><a href=\"log.txt\">log.txt</a></summary>\n<pre>{}</pre></details>",
                html(&t)
            );
        }
        None => h.push_str("<p>No log.txt.</p>\n"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run directory with a summary, frames, plots, a GIF and the case
    /// files: the page shows the table, links everything relatively,
    /// embeds no external asset, and escapes the case text.
    #[test]
    fn report_links_everything_relatively() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path();
        std::fs::create_dir_all(dir.join("snapshots")).unwrap();
        std::fs::create_dir_all(dir.join("plots")).unwrap();
        std::fs::create_dir_all(dir.join("vtk")).unwrap();
        for s in [0u64, 100, 200] {
            std::fs::write(dir.join(format!("snapshots/frame_{s:010}.png")), b"png").unwrap();
        }
        std::fs::write(dir.join("plots/die_mass.png"), b"png").unwrap();
        std::fs::write(dir.join("plots/die_mass.csv"), b"series,x,y\n").unwrap();
        std::fs::write(dir.join("vtk/particles.pvd"), b"<x/>").unwrap();
        std::fs::write(dir.join("animation.gif"), b"gif").unwrap();
        std::fs::write(dir.join("die_mass.csv"), b"time_s,mass_kg\n").unwrap();
        std::fs::write(dir.join("case.toml"), "dimension = \"2d\" # <b>&\n").unwrap();
        std::fs::write(dir.join("scenario.toml"), "scenario = \"A\"\n").unwrap();
        std::fs::write(dir.join("log.txt"), "started\n").unwrap();
        let s = Summary {
            particles: 504,
            dt_s: 1e-6,
            die_mass_by_species_kg: Some([("mcc".to_string(), 1.5e-6)].into()),
            concentration_columns: Some(vec![0.5, 0.25]),
            regime: Some("air-inert".into()),
            ..Summary::default()
        };
        std::fs::write(dir.join("summary.json"), s.to_json()).unwrap();
        write_report(dir).unwrap();
        let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
        assert!(page.starts_with("<!DOCTYPE html>"));
        assert!(page.contains("<style>"));
        for needle in [
            "src=\"animation.gif\"",
            "src=\"snapshots/frame_0000000100.png\"",
            "step 200, t = 0.200 ms",
            "src=\"plots/die_mass.png\"",
            "href=\"plots/die_mass.csv\"",
            "href=\"vtk/particles.pvd\"",
            "href=\"die_mass.csv\"",
            "<code>particles</code></td><td class=\"num\">504</td>",
            "mcc: 1.5e-6",
            "0.5, 0.25",
            "# &lt;b&gt;&amp;",
            "scenario = &quot;A&quot;",
        ] {
            assert!(page.contains(needle), "missing {needle:?}");
        }
        // Offline: no absolute URLs, no scripts.
        assert!(!page.contains("http://") && !page.contains("https://"));
        assert!(!page.contains("<script") && !page.contains("src=\"/"));
    }

    #[test]
    fn unfinished_run_and_numbers() {
        let d = tempfile::tempdir().unwrap();
        let page = report_html(d.path()).unwrap();
        assert!(page.contains("has not finished"));
        assert_eq!(number(0.012345678), "0.0123457");
        assert_eq!(number(2.5e-9), "2.5e-9");
        assert_eq!(href("plots/a b.png"), "plots/a%20b.png");
    }
}
