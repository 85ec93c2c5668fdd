//! Runs the cases of a suite and writes, under `OUT/<suite>/`, one CSV (`<suite>.csv`, a
//! row per figure of each run), one report (`report.md`: each case's runs, figures, bounds
//! and detail) and the plots; the same report, its plots beside it, goes to the results
//! folder (`docs/results.md` for the validation suite, `docs/stability.md` for the other).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use toml::Value;

use super::metrics::{self, Input, Outcome};
use super::{Bound, Case, Cases, Run, Suite};
use crate::cache::write_atomic;
use crate::plot;
use crate::progress::Reporter;

/// A bound checked on one run.
#[derive(Debug, Clone)]
pub struct Checked {
    pub figure: String,
    /// The limit in words.
    pub limit: String,
    /// The figure's value; none if the metric gave no such figure.
    pub value: Option<f64>,
    pub holds: bool,
    pub why: String,
}

impl Checked {
    fn of(bound: &Bound, outcome: &Outcome) -> Self {
        let value = outcome.figure(&bound.figure).map(|f| f.value);
        Checked { figure: bound.figure.clone(), limit: bound.describe(), value, holds: value.is_some_and(|v| bound.holds(v)), why: bound.why.clone() }
    }
}

/// One run measured.
#[derive(Debug, Clone)]
pub struct Record {
    pub case: String,
    /// Knob name and value.
    pub setting: Vec<(String, Value)>,
    /// The setting in words, with units.
    pub described: String,
    pub is_default: bool,
    pub is_paper: bool,
    pub outcome: Outcome,
    pub wall_s: f64,
    /// The case's bounds that apply to this run.
    pub checked: Vec<Checked>,
}

/// Measures `run` of `case`; `None` when there was nothing to measure.
pub fn measure(case: &Case, run: &Run, out: &Path) -> Result<Option<Record>> {
    let metric = metrics::find(&case.metric).with_context(|| format!("no metric `{}`", case.metric))?;
    let t0 = Instant::now();
    let Some(outcome) = (metric.measure)(&Input { run, out }).with_context(|| format!("case `{}`, {}", case.name, run.describe(case)))? else {
        return Ok(None);
    };
    let wall_s = t0.elapsed().as_secs_f64();
    let checked = case.bounds.iter().filter(|b| b.applies(&run.setting)).map(|b| Checked::of(b, &outcome)).collect();
    Ok(Some(Record {
        case: case.name.clone(),
        setting: run.setting.clone(),
        described: run.describe(case),
        is_default: run.is_default,
        is_paper: run.is_paper,
        outcome,
        wall_s,
        checked,
    }))
}

/// Where a suite's outputs go.
pub struct Dest<'a> {
    /// The output folder; the suite writes into `OUT/<suite>/`.
    pub out: &'a Path,
    /// The results folder (`docs`); none to write no results file.
    pub results: Option<&'a Path>,
    /// Only some of the cases run: each writes its own results file
    /// (`RESULTS/<suite's stem>/cases/<case>.md`), the suite's is left as it is.
    pub partial: bool,
}

/// Runs every case of `suite` (its quick runs with `quick`) and writes the CSV, the report
/// and the plots; returns a summary and the report.
pub fn run_suite(cases: &Cases, suite: Suite, quick: bool, dest: &Dest, rep: Reporter) -> Result<String> {
    let dir = dest.out.join(suite.name());
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut records = Vec::new();
    let mut missing = Vec::new();
    for case in cases.of(suite) {
        for run in cases.runs(case, quick)? {
            rep.detail(None, &format!("{}: {}, {}", suite.name(), case.name, run.describe(case)));
            match measure(case, &run, dest.out)? {
                Some(r) => records.push(r),
                None => missing.push(format!("{}, {}", case.name, run.describe(case))),
            }
        }
    }
    for m in &missing {
        rep.line(None, &format!("{}: nothing to measure for {m} (its run is not under {})", suite.name(), dest.out.display()));
    }
    write_atomic(&dir.join(format!("{}.csv", suite.name())), csv(&records).as_bytes())?;
    write_curves(&dir, &records)?;
    let plots = draw_plots(cases, suite, &records)?;
    for (name, img) in &plots {
        write_atomic(&dir.join(name), &plot::png_bytes(img, &format!("{} {name}", suite.name()))?)?;
    }
    let header = format!("{} run of {}, {} threads, pipeline {}.", if quick { "Quick (`--quick`)" } else { "Full" }, cases.path.display(), rayon::current_num_threads(), env!("CARGO_PKG_VERSION"));
    let md = report(cases, suite, &records, &missing, &header, "");
    write_atomic(&dir.join("report.md"), md.as_bytes())?;
    let mut written = vec![dir.join(format!("{}.csv", suite.name())), dir.join("report.md")];
    match dest.results {
        Some(results) if dest.partial => written.extend(write_case_results(cases, suite, &records, &missing, &header, results, &plots)?),
        Some(results) => written.push(write_results(cases, suite, &records, &missing, &header, results, &plots)?),
        None => {}
    }
    let failed = records.iter().flat_map(|r| &r.checked).filter(|c| !c.holds).count();
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    Ok(format!("{}: {} runs, {} bounds outside; {}\n{md}", suite.name(), records.len(), failed, names.join(", ")))
}

/// The results file and its plots: `RESULTS/results.md` and `RESULTS/results/` for the
/// validation suite, `RESULTS/stability.md` and `RESULTS/stability/` for the other.
fn write_results(cases: &Cases, suite: Suite, records: &[Record], missing: &[String], header: &str, results: &Path, plots: &[(String, image::RgbImage)]) -> Result<PathBuf> {
    let stem = suite.results_stem();
    let pics = results.join(stem);
    std::fs::create_dir_all(&pics).with_context(|| format!("cannot create {}", pics.display()))?;
    for (name, img) in plots {
        write_atomic(&pics.join(name), &plot::png_bytes(img, &format!("{} {name}", suite.name()))?)?;
    }
    let command = suite.command();
    let note = format!("Generated by `pipeline {command}`; do not edit: run it again.");
    let md = report(cases, suite, records, missing, &format!("{note} {header}"), &format!("{stem}/"));
    let path = results.join(format!("{stem}.md"));
    write_atomic(&path, md.as_bytes())?;
    Ok(path)
}

/// Each case's own results file and plots, for a run of only some cases:
/// `RESULTS/<stem>/cases/<case>.md` and its plots beside it (`<case>.png`).
fn write_case_results(cases: &Cases, suite: Suite, records: &[Record], missing: &[String], header: &str, results: &Path, plots: &[(String, image::RgbImage)]) -> Result<Vec<PathBuf>> {
    let stem = suite.results_stem();
    let dir = results.join(stem).join("cases");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let command = suite.command();
    let mut written = Vec::new();
    for case in cases.of(suite) {
        let of: Vec<Record> = records.iter().filter(|r| r.case == case.name).cloned().collect();
        if of.is_empty() {
            continue;
        }
        for (name, img) in plots.iter().filter(|(n, _)| *n == format!("{}.png", case.name)) {
            write_atomic(&dir.join(name), &plot::png_bytes(img, &format!("{} {name}", suite.name()))?)?;
        }
        let note = format!("Generated by `pipeline {command} --only {}`; do not edit: run it again.", case.name);
        let mut md = report(cases, suite, &of, missing, &format!("{note} {header}"), "");
        // The suite's error plot belongs to the whole suite's file.
        if let Some(i) = md.find("\n![error against wall time]") {
            let end = md[i + 1..].find("\n## ").map_or(md.len(), |j| i + 1 + j);
            md.replace_range(i..end, "");
        }
        let path = dir.join(format!("{}.md", case.name));
        write_atomic(&path, md.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

/// Each measured curve as `OUT/<suite>/curves/<case>_<k>.csv` (`k` the run's number in its
/// case), its setting on the first line, for plots of one's own.
fn write_curves(dir: &Path, records: &[Record]) -> Result<()> {
    let mut k = std::collections::BTreeMap::<&str, usize>::new();
    for r in records {
        let n = k.entry(&r.case).or_insert(0);
        *n += 1;
        let Some(c) = &r.outcome.curve else { continue };
        let curves = dir.join("curves");
        std::fs::create_dir_all(&curves).with_context(|| format!("cannot create {}", curves.display()))?;
        let mut text = format!("# {}: {}\n{},{}\n", r.case, r.described, c.x_label, c.y_label);
        for (x, y) in &c.points {
            let _ = writeln!(text, "{x},{y}");
        }
        write_atomic(&curves.join(format!("{}_{n}.csv", r.case)), text.as_bytes())?;
    }
    Ok(())
}

/// A CSV field, quoted.
fn quoted(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "'"))
}

/// One row per figure of each run.
pub fn csv(records: &[Record]) -> String {
    let mut s = String::from("case,setting,figure,value,unit,bound,within_bound,wall_s,detail\n");
    for r in records {
        for f in &r.outcome.figures {
            let bound = r.checked.iter().find(|c| c.figure == f.name);
            let _ = writeln!(
                s,
                "{},{},{},{:.6e},{},{},{},{:.4},{}",
                r.case,
                quoted(&r.described),
                f.name,
                f.value,
                f.unit,
                quoted(&bound.map(|b| b.limit.clone()).unwrap_or_default()),
                bound.map_or(String::new(), |b| b.holds.to_string()),
                r.wall_s,
                quoted(&r.outcome.detail)
            );
        }
    }
    s
}

/// A figure's column title: its name and unit.
fn title(f: &metrics::Figure) -> String {
    if f.unit.is_empty() {
        f.name.to_string()
    } else {
        format!("{} ({})", f.name, f.unit)
    }
}

/// The report: per case, what it measures, a table of its runs and the verdicts; image
/// links under `pics`.
fn report(cases: &Cases, suite: Suite, records: &[Record], missing: &[String], header: &str, pics: &str) -> String {
    let mut md = match suite {
        Suite::Validation => format!("# Validation: error against run time\n\n{header} Errors are relative (1 = 100%); a bound is what CI asserts on the quick runs (tests/validation.rs).\n"),
        Suite::Stability => format!("# Stability: stiff and extreme cases\n\n{header} A bound is what CI asserts on the quick runs (tests/stability.rs).\n"),
    };
    if suite == Suite::Validation {
        let _ = writeln!(md, "\n![error against wall time]({pics}error_vs_time.png)\n\nLog-log: the relative error of each timed run against its wall time, a line per case, figure and setting of its other knobs (a method) over its first (a resolution); untimed cases (a lattice sum, events read from earlier runs) are in the tables only.");
    }
    for case in cases.of(suite) {
        let rs: Vec<&Record> = records.iter().filter(|r| r.case == case.name).collect();
        if rs.is_empty() {
            continue;
        }
        let _ = writeln!(md, "\n## {}\n\n{}\n", case.name, case.about);
        table(&mut md, &rs);
        if let Some(c) = rs.iter().find_map(|r| r.outcome.curve.as_ref()) {
            let mut refs: Vec<&str> = Vec::new();
            for (l, _) in rs.iter().filter_map(|r| r.outcome.curve.as_ref()).flat_map(|c| &c.references) {
                if !refs.contains(&l.as_str()) {
                    refs.push(l);
                }
            }
            let _ = writeln!(md, "\n![{0}]({pics}{0}.png)\n\n{1} against {2}: a line per run, the references ({3}) dashed.", case.name, c.y_label, c.x_label, refs.join(", "));
        }
        if suite == Suite::Stability {
            verdicts(&mut md, case, &rs);
            if plottable(case, &rs) {
                let _ = writeln!(md, "\n![{0}]({pics}{0}.png)\n\nLog-log: the largest water speed against {1}, a line per setting of the other knobs; a cross marks an unstable run.", case.name, case.knobs[0].label);
            }
        }
    }
    if !missing.is_empty() {
        let _ = writeln!(md, "\nNot measured (no run under the output folder): {}.", missing.join("; "));
    }
    md
}

/// The runs of one case: setting, figures, wall time, bounds and detail.
fn table(md: &mut String, rs: &[&Record]) {
    let figures = &rs[0].outcome.figures;
    let heads: Vec<String> = figures.iter().map(title).collect();
    let _ = writeln!(md, "| setting | {} | wall (s) | bounds | detail |", heads.join(" | "));
    let _ = writeln!(md, "|---|{}---|---|---|", "---|".repeat(heads.len()));
    for r in rs {
        let marks = match (r.is_default, r.is_paper) {
            (true, true) => " (shipped, paper)",
            (true, false) => " (shipped)",
            (false, true) => " (paper)",
            _ => "",
        };
        let values: Vec<String> = r.outcome.figures.iter().map(|f| f.show()).collect();
        let bounds: Vec<String> =
            r.checked.iter().map(|c| format!("{} {}: {}", c.figure, c.limit, if c.holds { "within" } else { "**outside**" })).collect();
        let _ = writeln!(md, "| {}{marks} | {} | {:.2} | {} | {} |", r.described, values.join(" | "), r.wall_s, bounds.join("; "), r.outcome.detail);
    }
}

/// Whether the first knob is numeric, as a stability plot's x axis needs.
fn plottable(case: &Case, rs: &[&Record]) -> bool {
    !case.knobs.is_empty() && rs.iter().all(|r| r.setting.first().and_then(|(_, v)| super::number(v)).is_some())
}

/// The runs grouped by the values of every knob but the first, in order.
fn by_rest<'a>(rs: &[&'a Record]) -> Vec<(String, Vec<&'a Record>)> {
    let mut groups: Vec<(String, Vec<&Record>)> = Vec::new();
    for r in rs {
        let rest: Vec<String> = r.setting.iter().skip(1).map(|(n, v)| format!("{n} = {}", super::show(v))).collect();
        let key = rest.join(", ");
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, g)) => g.push(r),
            None => groups.push((key, vec![r])),
        }
    }
    groups
}

/// For each setting of the other knobs, where along the first knob the runs turn unstable.
fn verdicts(md: &mut String, case: &Case, rs: &[&Record]) {
    if !plottable(case, rs) {
        return;
    }
    let knob = &case.knobs[0];
    let _ = writeln!(md);
    for (rest, mut of) in by_rest(rs) {
        let x = |r: &Record| r.setting.first().and_then(|(_, v)| super::number(v)).unwrap_or(0.0);
        of.sort_by(|a, b| if knob.harsher_smaller() { x(b).total_cmp(&x(a)) } else { x(a).total_cmp(&x(b)) });
        let stable = |r: &Record| r.outcome.figure("stable").is_some_and(|f| f.value != 0.0);
        let verdict = match of.iter().position(|r| !stable(r)) {
            None => format!("stable at every {} tried ({} to {})", knob.name, x(of[0]), x(of[of.len() - 1])),
            Some(0) => format!("unstable from the mildest {} tried, {}", knob.name, x(of[0])),
            Some(k) => {
                let again: Vec<String> = of[k + 1..].iter().filter(|r| stable(r)).map(|r| x(r).to_string()).collect();
                format!(
                    "the limit lies between {} = {} (stable) and {} (unstable){}",
                    knob.name,
                    x(of[k - 1]),
                    x(of[k]),
                    if again.is_empty() { String::new() } else { format!("; stable again at {} (not to be trusted: the runs are short)", again.join(", ")) }
                )
            }
        };
        let _ = writeln!(md, "- **{}**: {verdict}.", if rest.is_empty() { case.name.as_str() } else { rest.as_str() });
    }
}

/// A point of a record at (x, y).
fn point(r: &Record, x: f64, y: f64) -> plot::Point {
    let failed = r.outcome.figure("stable").is_some_and(|f| f.value == 0.0);
    plot::Point { x, y, default: r.is_default, paper: r.is_paper, failed }
}

/// The suite's plots: the validation suite's error against wall time; a stability case's
/// largest water speed against its first knob.
fn draw_plots(cases: &Cases, suite: Suite, records: &[Record]) -> Result<Vec<(String, image::RgbImage)>> {
    let mut out = Vec::new();
    match suite {
        Suite::Validation => {
            let mut series = Vec::new();
            for case in cases.of(suite) {
                let rs: Vec<&Record> = records.iter().filter(|r| r.case == case.name && r.outcome.timed).collect();
                let Some(first) = rs.first() else { continue };
                // A line per setting of the knobs after the first (a method), over the first
                // (a resolution).
                let over = case.knobs.first().map(|k| format!(", over {}", k.label)).unwrap_or_default();
                for (rest, of) in by_rest(&rs) {
                    for (n, f) in first.outcome.figures.iter().filter(|f| f.is_error).enumerate() {
                        let points = of.iter().filter_map(|r| r.outcome.figure(f.name).map(|g| point(r, r.wall_s, g.value.max(1e-6)))).collect();
                        let rest = if rest.is_empty() { String::new() } else { format!(" ({rest})") };
                        let label = format!("{}: {}{rest}{over}", case.name, f.name);
                        series.push(plot::Series { label, points, secondary: n > 0, dense: false });
                    }
                }
            }
            let chart = plot::Chart {
                title: "Validation: relative error against run time".into(),
                x_label: "wall time (s)".into(),
                y_label: "relative error".into(),
                log_x: true,
                log_y: true,
                series,
                failed_label: String::new(),
            };
            out.push(("error_vs_time.png".to_string(), plot::draw(&chart, 900, 520)?));
            for case in cases.of(suite) {
                let rs: Vec<&Record> = records.iter().filter(|r| r.case == case.name && r.outcome.curve.is_some()).collect();
                if let Some(chart) = curve_chart(case, &rs) {
                    out.push((format!("{}.png", case.name), plot::draw(&chart, 900, 520)?));
                }
            }
        }
        Suite::Stability => {
            for case in cases.of(suite) {
                let rs: Vec<&Record> = records.iter().filter(|r| r.case == case.name).collect();
                if rs.is_empty() || !plottable(case, &rs) {
                    continue;
                }
                out.push((format!("{}.png", case.name), plot::draw(&speed_chart(case, &rs), 760, 440)?));
            }
        }
    }
    Ok(out)
}

/// A case's measured curves, a line per run, beside the references of its runs (dashed),
/// each label once: runs against the same reference name it alike, runs against their
/// own (a standing wave's modes) name theirs apart; `None` without curves.
fn curve_chart(case: &Case, rs: &[&Record]) -> Option<plot::Chart> {
    let first = rs.first()?.outcome.curve.as_ref()?;
    let line = |points: &[(f64, f64)]| points.iter().filter(|p| p.1.is_finite()).map(|&(x, y)| plot::Point { x, y, default: false, paper: false, failed: false }).collect();
    let mut series: Vec<plot::Series> = rs
        .iter()
        .filter_map(|r| r.outcome.curve.as_ref().map(|c| plot::Series { label: r.described.clone(), points: line(&c.points), secondary: false, dense: true }))
        .collect();
    let mut seen = std::collections::BTreeSet::new();
    for c in rs.iter().filter_map(|r| r.outcome.curve.as_ref()) {
        for (label, points) in &c.references {
            if seen.insert(label.clone()) {
                series.push(plot::Series { label: label.clone(), points: line(points), secondary: true, dense: true });
            }
        }
    }
    Some(plot::Chart {
        title: format!("{}: {}", case.name, first.y_label),
        x_label: first.x_label.clone(),
        y_label: first.y_label.clone(),
        log_x: false,
        log_y: false,
        series,
        failed_label: String::new(),
    })
}

/// A stability case's largest water speed against its first knob, a line per setting of
/// the others.
fn speed_chart(case: &Case, rs: &[&Record]) -> plot::Chart {
    let knob = &case.knobs[0];
    let series = by_rest(rs)
        .into_iter()
        .map(|(rest, of)| {
            let points = of
                .iter()
                .map(|r| {
                    let x = r.setting.first().and_then(|(_, v)| super::number(v)).unwrap_or(0.0);
                    point(r, x, r.outcome.figure("max_speed").map_or(1e-6, |f| f.value.max(1e-6)))
                })
                .collect();
            plot::Series { label: if rest.is_empty() { case.name.clone() } else { format!("{}: {rest}", case.name) }, points, secondary: false, dense: false }
        })
        .collect();
    plot::Chart {
        title: format!("Stability: {}", case.name),
        x_label: if knob.unit.is_empty() { knob.label.clone() } else { format!("{} ({})", knob.label, knob.unit) },
        y_label: "largest water speed (m/s)".into(),
        log_x: true,
        log_y: true,
        series,
        failed_label: "unstable".into(),
    }
}

/// The quick runs of `suite` that a bound applies to, measured in parallel: how many bounds
/// were checked, and each that does not hold, in words.
pub fn check_quick_bounds(cases: &Cases, suite: Suite, out: &Path) -> Result<(usize, Vec<String>)> {
    use rayon::prelude::*;
    let mut jobs = Vec::new();
    for case in cases.of(suite) {
        for run in cases.runs(case, true)? {
            if case.bounds.iter().any(|b| b.applies(&run.setting)) {
                jobs.push((case, run));
            }
        }
    }
    let records: Vec<Result<Option<Record>>> = jobs.par_iter().map(|(case, run)| measure(case, run, out)).collect();
    let (mut checked, mut failed) = (0, Vec::new());
    for (r, (case, run)) in records.into_iter().zip(&jobs) {
        let Some(r) = r? else {
            failed.push(format!("{}, {}: nothing measured", case.name, run.describe(case)));
            continue;
        };
        for c in &r.checked {
            checked += 1;
            if !c.holds {
                let got = c.value.map_or("no such figure".to_string(), |v| format!("{v:.4e}"));
                failed.push(format!("{}, {}: {} = {got}, wanted {} ({}); {}", r.case, r.described, c.figure, c.limit, c.why, r.outcome.detail));
            }
        }
    }
    Ok((checked, failed))
}
