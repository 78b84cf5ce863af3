//! The pages: each chapter's `report.html` and `summary.json`, and the index.

use super::density_mixtures::ch5;
use super::models::ch7;
use super::shoe_speed::{ch4, ch6};
use super::size_mixtures::ch8;
use super::stationary::ch3;
use super::{Page, Res, table};
use crate::output::atomic::write_atomic;
use crate::output::report::{CSS, href, html};
use crate::reproduce::analysis;
use crate::reproduce::{Fidelity, PlannedChapter};
use crate::sweep::io;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Analyse a chapter, write its plots, `summary.json` and `report.html`;
/// the report's path.
pub fn write_chapter(c: &PlannedChapter, fidelity: Fidelity, out: &Path) -> Res<PathBuf> {
    let ch = c.chapter;
    let dir = out.join(ch.id);
    let plots = dir.join("plots");
    io(&plots, std::fs::create_dir_all(&plots))?;
    let rows = analysis::rows(c)?;
    let mut p = Page::default();
    match ch.id {
        "ch3" => ch3(&rows, &plots, &mut p)?,
        "ch4" => ch4(&rows, &plots, &mut p)?,
        "ch5" => ch5(&rows, &plots, &mut p)?,
        "ch6" => ch6(&rows, &plots, &mut p)?,
        "ch7" => ch7(&rows, &plots, &mut p)?,
        "ch8" => ch8(&rows, &plots, &mut p)?,
        _ => {}
    }
    let total: usize = c.sweeps.iter().map(|(s, _)| s.runs.len()).sum();
    let summary = json!({
        "chapter": ch.id,
        "family": ch.family,
        "fidelity": fidelity.name(),
        "runs_finished": rows.len(),
        "runs_planned": total,
        "reductions": if fidelity == Fidelity::Quick { ch.reductions.to_vec() } else { vec![] },
        "measured": p.measured,
        "findings": p.findings.iter().map(|f| json!({
            "what": f.what, "measured": f.measured, "expected": f.expected, "agrees": f.agrees,
        })).collect::<Vec<_>>(),
    });
    let sp = dir.join("summary.json");
    io(
        &sp,
        write_atomic(
            &sp,
            serde_json::to_string_pretty(&summary).unwrap().as_bytes(),
        ),
    )?;
    let page = chapter_html(c, fidelity, &p, rows.len(), total);
    let rp = dir.join("report.html");
    io(&rp, write_atomic(&rp, page.as_bytes()))?;
    Ok(rp)
}

fn verdict(a: Option<bool>) -> &'static str {
    match a {
        Some(true) => "agrees",
        Some(false) => "differs",
        None => "too few runs",
    }
}

fn chapter_html(
    c: &PlannedChapter,
    fidelity: Fidelity,
    p: &Page,
    done: usize,
    total: usize,
) -> String {
    let ch = c.chapter;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{id}: {t}</title><style>{CSS}</style></head><body>\n\
         <p><a href=\"../report.html\">all chapters</a></p>\n<h1>{id} ({fam}): {t}</h1>\n\
         <p>Fidelity <b>{f}</b>; {done} of {total} runs finished.</p>\n",
        id = ch.id,
        t = html(ch.title),
        fam = ch.family,
        f = fidelity.name(),
    );
    h.push_str("<h2>Regenerated curves</h2>\n<ul>");
    for x in ch.curves {
        let _ = write!(h, "<li>{}</li>", html(x));
    }
    h.push_str("</ul>\n");
    if fidelity == Fidelity::Quick {
        h.push_str("<h2>Reductions against the study (quick fidelity)</h2>\n<ul>");
        for x in ch.reductions {
            let _ = write!(h, "<li>{}</li>", html(x));
        }
        h.push_str("</ul>\n<p>Run <code>diefill reproduce ");
        h.push_str(ch.id);
        h.push_str(" --fidelity full</code> for the study's own sets.</p>\n");
    }
    h.push_str("<h2>Measured against the expected behaviour</h2>\n");
    let rows: Vec<Vec<String>> = p
        .findings
        .iter()
        .map(|f| {
            vec![
                f.what.clone(),
                f.measured.clone(),
                f.expected.clone(),
                verdict(f.agrees).into(),
            ]
        })
        .collect();
    if rows.is_empty() {
        h.push_str("<p>No runs have finished yet.</p>\n");
    } else {
        h.push_str(&table(
            &["quantity", "measured", "expected (scenarios.md)", ""],
            &rows,
        ));
    }
    for (file, caption) in &p.figures {
        let _ = writeln!(
            h,
            "<figure><img src=\"{}\" alt=\"{c}\"><figcaption>{c} (<a href=\"{}\">data</a>)</figcaption></figure>",
            href(file),
            href(&file.replace(".png", ".csv")),
            c = html(caption)
        );
    }
    for (title, t) in &p.tables {
        let _ = write!(h, "<h2>{}</h2>\n{t}", html(title));
    }
    h.push_str("<h2>Sweeps</h2>\n<ul>");
    for (s, _) in &c.sweeps {
        let _ = write!(
            h,
            "<li><a href=\"{}\">{}</a>: {} runs (<a href=\"{}\">sweep file</a>, <a href=\"{}\">results.csv</a>)</li>",
            href(&format!("{}/report.html", s.name)),
            html(&s.name),
            s.runs.len(),
            href(&format!("{}/sweep.toml", s.name)),
            href(&format!("{}/results.csv", s.name)),
        );
    }
    h.push_str("</ul>\n<p><a href=\"summary.json\">summary.json</a>: the same findings and values for scripts.</p>\n</body></html>\n");
    h
}

/// The index page: one section per chapter with its findings.
pub fn write_index(planned: &[PlannedChapter], fidelity: Fidelity, out: &Path) -> Res<PathBuf> {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>diefill reproduce ({f})</title><style>{CSS}</style></head><body>\n\
         <h1>The reference study, reproduced ({f} fidelity)</h1>\n",
        f = fidelity.name()
    );
    for c in planned {
        let s = c.chapter;
        let _ = write!(
            h,
            "<h2><a href=\"{}\">{} ({}): {}</a></h2>\n<ul>",
            href(&format!("{}/report.html", s.id)),
            s.id,
            s.family,
            html(s.title)
        );
        for x in s.curves {
            let _ = write!(h, "<li>{}</li>", html(x));
        }
        h.push_str("</ul>\n");
        let sp = out.join(s.id).join("summary.json");
        if let Ok(text) = std::fs::read_to_string(&sp)
            && let Ok(v) = serde_json::from_str::<Value>(&text)
        {
            let rows: Vec<Vec<String>> = v["findings"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .map(|f| {
                            vec![
                                f["what"].as_str().unwrap_or("").to_string(),
                                f["measured"].as_str().unwrap_or("").to_string(),
                                verdict(f["agrees"].as_bool()).to_string(),
                            ]
                        })
                        .collect()
                })
                .unwrap_or_default();
            if !rows.is_empty() {
                h.push_str(&table(&["quantity", "measured", ""], &rows));
            }
        }
    }
    h.push_str("</body></html>\n");
    let p = out.join("report.html");
    io(&p, write_atomic(&p, h.as_bytes()))?;
    Ok(p)
}
