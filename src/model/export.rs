//! `elevib modes --export DIR`: the assembled matrices as Matrix Market files and the DOF
//! names as `dofs.csv` (index,name).

use std::path::Path;

use super::Model;
use crate::error::Error;
use crate::io::{mtx::to_matrix_market, write_atomic};

pub fn write_matrices(model: &Model, dir: &Path) -> Result<(), Error> {
    let note = format!(
        "elevib {} model, {} DOFs, n = {} segments; DOF order in dofs.csv (0-based index)",
        env!("CARGO_PKG_VERSION"),
        model.n(),
        model.dofs.segments()
    );
    for (name, m) in [
        ("M.mtx", &model.m),
        ("K.mtx", &model.k),
        ("C.mtx", &model.c),
    ] {
        write_atomic(&dir.join(name), to_matrix_market(m, &note).as_bytes())?;
    }
    let mut csv = String::from("index,name\n");
    for (i, n) in model.dofs.names().iter().enumerate() {
        csv.push_str(&format!("{i},{n}\n"));
    }
    write_atomic(&dir.join("dofs.csv"), csv.as_bytes())
}
