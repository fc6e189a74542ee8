//! The `elevib` command line: parses arguments, resolves them into a validated plan,
//! calls the library, prints, and maps errors to exit codes (0 ok, 1 failure, 2 bad input).

#[macro_use]
mod cli;

use std::process::ExitCode;

use clap::Parser;

use cli::args::{Cli, Command};

/// Mesa's Vulkan drivers print "error: XDG_RUNTIME_DIR is invalid" when it is unset
/// (headless machines, CI); give them a private one before any thread starts.
fn ensure_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    let dir = std::env::temp_dir().join("elevib-xdg-runtime");
    if std::fs::create_dir_all(&dir).is_ok() {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
        }
        // SAFETY of set_var: called first thing in main, before any other thread exists.
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
    }
}

/// The longest error message printed: every value in it is echoed cut short already, this
/// bounds the rest (a message a module built from a long input).
const MAX_MESSAGE: usize = 4000;

fn capped(text: String) -> String {
    let n = text.chars().count();
    if n <= MAX_MESSAGE {
        return text;
    }
    let head: String = text.chars().take(MAX_MESSAGE).collect();
    format!(
        "{head}... (the message goes on for {} characters)",
        n - MAX_MESSAGE
    )
}

/// Help, version and argument errors from clap: printed where clap prints them, and a
/// help text that cannot be written (`--help > /dev/full`) is a failure, not exit 0.
fn clap_exit(e: clap::Error) -> ExitCode {
    match e.print() {
        Ok(()) => ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2)),
        Err(w) if w.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::from(141),
        Err(w) => {
            errln!("error: cannot write to standard output: {w}");
            ExitCode::from(1)
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_exit(e),
    };
    if matches!(cli.command, Command::Sweep(_) | Command::Bench(_)) {
        ensure_runtime_dir();
    }
    match cli::commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if let Some(closed) = e
                .chain()
                .find_map(|c| c.downcast_ref::<cli::output::StdoutClosed>())
            {
                // A reader that went away (`| head -1`) is no error to report.
                if closed.0.kind() != std::io::ErrorKind::BrokenPipe {
                    errln!("error: {}", capped(format!("{e:#}")));
                }
                return ExitCode::from(closed.exit_code());
            }
            errln!("error: {}", capped(format!("{e:#}")));
            let code = e
                .chain()
                .find_map(|c| c.downcast_ref::<elevib::Error>())
                .map_or(1, |le| le.exit_code());
            ExitCode::from(code)
        }
    }
}
