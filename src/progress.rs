//! Progress bars and log lines that do not break them (the bar is suspended while a line is
//! written, as splashsurf's `ProgressHandler` does).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// How much to print: `-q` hides bars, `-v` adds detail lines.
#[derive(Debug, Clone, Copy)]
pub struct Reporter {
    pub quiet: bool,
    pub verbose: bool,
}

impl Reporter {
    /// A bar of `len` units for `stage`.
    pub fn bar(&self, stage: &str, len: u64, unit: &str) -> ProgressBar {
        let bar = ProgressBar::new(len);
        if self.quiet {
            bar.set_draw_target(ProgressDrawTarget::hidden());
        }
        let template = format!("{{prefix:>7}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{msg}} ETA {{eta}}");
        if let Ok(style) = ProgressStyle::with_template(&template) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_prefix(stage.to_string());
        bar
    }

    /// A line always shown (stage summaries, warnings), on stderr.
    pub fn line(&self, bar: Option<&ProgressBar>, msg: &str) {
        match bar {
            Some(b) if !b.is_hidden() => b.suspend(|| eprintln!("{msg}")),
            _ => eprintln!("{msg}"),
        }
    }

    /// A line shown with `-v` only.
    pub fn detail(&self, bar: Option<&ProgressBar>, msg: &str) {
        if self.verbose {
            self.line(bar, msg);
        }
    }
}
