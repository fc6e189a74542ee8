//! `elevib query`: a sweep folder's rows filtered, sorted or reduced to a pareto front,
//! printed as they are selected; what was read and kept goes to stderr.

use std::cell::RefCell;
use std::io::Write;

use anyhow::Result;

use crate::cli::args::QueryArgs;
use crate::cli::output::StdoutClosed;
use elevib::query::{Format, Printer, Query};

/// The context of the printer's write errors (stdout failed, not the file).
const WRITING: &str = elevib::query::format::WRITING;

pub fn run(a: QueryArgs) -> Result<()> {
    let QueryArgs {
        dir,
        conditions,
        sort,
        top,
        pareto,
        columns,
        format,
        failed,
    } = a;
    let format = Format::parse(&format)?;
    // Columns the query names come first in a table, after the keys.
    let named: Vec<String> = conditions
        .iter()
        .filter_map(|c| c.split(['<', '>', '=', '!']).next())
        .chain(sort.iter().map(String::as_str))
        .chain(pareto.iter().flat_map(|p| p.split(',')))
        .map(|n| n.split(':').next().unwrap_or(n).trim().to_string())
        .collect();
    let q = Query {
        conditions,
        sort,
        top,
        pareto,
        failed,
    };
    // A results folder's rows are verified against its manifest before any is printed, so
    // an edited row is refused, never shown; a bare CSV is read as it is, and said to be.
    if dir.join("manifest.json").exists() {
        let m = elevib::sweep::results::Manifest::read(&dir)?;
        elevib::sweep::results::for_each_row(&dir, &m, None, |_, _| Ok(()))?;
    } else {
        errln!(
            "warning: {} has no manifest.json: its rows are read unverified",
            dir.display()
        );
    }
    let stdout = std::io::BufWriter::new(std::io::stdout().lock());
    // The header callback makes the printer, the row callback uses it.
    let printer: RefCell<Option<Printer<_>>> = RefCell::new(None);
    let mut out = Some(stdout);
    let counts = elevib::query::run(
        &dir,
        &q,
        &mut |layout| {
            let cols = elevib::query::columns(layout, format, columns.as_deref(), &named)?;
            let Some(w) = out.take() else {
                return Ok(());
            };
            let mut p = Printer::new(w, format, layout, cols);
            p.header()?;
            *printer.borrow_mut() = Some(p);
            Ok(())
        },
        &mut |record| match printer.borrow_mut().as_mut() {
            Some(p) => p.row(record),
            None => Ok(()),
        },
    );
    let counts = match counts {
        Ok(c) => c,
        Err(elevib::Error::Io { context, source }) if context == WRITING => {
            return Err(StdoutClosed(source).into())
        }
        Err(e) => return Err(e.into()),
    };
    if let Some(p) = printer.into_inner() {
        match p.finish() {
            Ok(mut w) => w.flush().map_err(StdoutClosed)?,
            Err(elevib::Error::Io { context, source }) if context == WRITING => {
                return Err(StdoutClosed(source).into())
            }
            Err(e) => return Err(e.into()),
        }
    }
    let gap = if counts.no_value > 0 {
        format!(" ({} without a value to order by)", counts.no_value)
    } else {
        String::new()
    };
    errln!(
        "query {}: {} rows read, {} match{gap}, {} shown",
        dir.display(),
        counts.read,
        counts.matched,
        counts.shown
    );
    Ok(())
}
