//! `elevib params`: every parameter key with its unit, current value and valid range.

use anyhow::Result;

use crate::cli::args::ParamsListArgs;
use elevib::params::keys;

pub fn run(a: ParamsListArgs) -> Result<()> {
    let ParamsListArgs { params } = a;
    let p = params.resolve()?;
    outln!("{:<36} {:>14} {:<8} valid", "key", "value", "unit");
    for s in keys::registry() {
        outln!(
            "{:<36} {:>14} {:<8} {}",
            s.key,
            s.display(&p),
            s.unit,
            s.valid_text()
        );
        outln!("    {}", s.doc);
    }
    Ok(())
}
