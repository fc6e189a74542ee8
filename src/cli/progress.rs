//! The sweep's progress on the terminal: the library's `Reporter` written to stderr, as
//! a progress bar on a terminal and a one-line log every 5 s otherwise.

use std::io::{IsTerminal, Write};
use std::ops::ControlFlow;
use std::time::Instant;

use elevib::sweep::progress::{Progress, Reporter, Started};

/// Reports on stderr without ever panicking (a closed or full stderr is ignored): a
/// progress bar on a terminal, a one-line log every 5 s otherwise; `quiet` keeps only
/// warnings.
pub struct StderrReporter {
    name: String,
    quiet: bool,
    bar: Option<indicatif::ProgressBar>,
    last_log: Instant,
}

impl StderrReporter {
    pub fn new(name: &str, quiet: bool) -> StderrReporter {
        StderrReporter {
            name: name.to_string(),
            quiet,
            bar: None,
            last_log: Instant::now(),
        }
    }

    fn line(&self, text: &str) {
        let mut e = std::io::stderr().lock();
        let _ = writeln!(e, "{text}");
    }
}

impl Reporter for StderrReporter {
    fn started(&mut self, s: &Started) {
        if self.quiet {
            return;
        }
        if let Some(d) = &s.dropped {
            self.line(&format!("resume: dropped {d}"));
        }
        if s.done > 0 {
            self.line(&format!(
                "resume: {} of {} variants already done",
                s.done, s.total
            ));
        }
        self.line(&format!(
            "backend: {}{}, {} CPU threads",
            s.backend, s.why, s.threads
        ));
        if std::io::stderr().is_terminal() && s.total > 0 {
            let b = indicatif::ProgressBar::new(s.total);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:40}] {pos}/{len} variants, {per_sec}, ETA {eta}",
            ) {
                b.set_style(style.progress_chars("=> "));
            }
            b.set_prefix(self.name.clone());
            b.set_position(s.done);
            self.bar = Some(b);
        }
    }

    fn progress(&mut self, p: &Progress) -> ControlFlow<()> {
        if self.quiet {
            return ControlFlow::Continue(());
        }
        if let Some(b) = &self.bar {
            b.set_position(p.done);
        } else if self.last_log.elapsed().as_secs_f64() > 5.0 || p.done == p.total {
            let rate = p.fresh as f64 / p.elapsed_s.max(1e-9);
            let eta = (p.total - p.done) as f64 / rate.max(1e-9);
            self.line(&format!(
                "sweep {}: {}/{} variants ({:.0} %), {:.0} variants/s, ETA {:.0} s",
                self.name,
                p.done,
                p.total,
                100.0 * p.done as f64 / p.total.max(1) as f64,
                rate,
                eta
            ));
            self.last_log = Instant::now();
        }
        ControlFlow::Continue(())
    }

    fn note(&mut self, msg: &str) {
        if !self.quiet {
            self.line(msg);
        }
    }

    fn warning(&mut self, msg: &str) {
        if let Some(b) = &self.bar {
            b.suspend(|| self.line(&format!("warning: {msg}")));
        } else {
            self.line(&format!("warning: {msg}"));
        }
    }

    fn finished(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}
