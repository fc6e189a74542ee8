//! Loading parameters from TOML (same `section.key` names, as TOML sections) and from
//! repeatable `--set key=value` overrides, applied in that order over a preset.

use std::path::Path;

use super::keys::{lookup, Value};
use super::Params;
use crate::error::ParamError;

/// Flattens a TOML table into `(dotted.key, value)` pairs in document order.
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => flatten(&key, t, out),
            other => out.push((key, other.clone())),
        }
    }
}

fn from_toml(key: &str, v: &toml::Value) -> Result<Value, ParamError> {
    Ok(match v {
        toml::Value::Float(x) => Value::Real(*x),
        toml::Value::Integer(i) => Value::Int(*i),
        toml::Value::Boolean(b) => Value::Bool(*b),
        toml::Value::String(s) => Value::Text(s.clone()),
        other => {
            return Err(ParamError::Invalid {
                key: key.to_string(),
                value: other.to_string(),
                valid: lookup(key)?.valid_text(),
            })
        }
    })
}

/// Parses TOML text, reporting syntax errors with line and column.
pub fn parse_toml(text: &str, origin: &str) -> Result<toml::Table, ParamError> {
    text.parse::<toml::Table>().map_err(|e| ParamError::Toml {
        origin: origin.to_string(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// Applies every key of a parsed TOML table to `p`. `skip` names top-level entries that
/// belong to the caller (a sweep file's own sections).
pub fn apply_table(p: &mut Params, table: &toml::Table, skip: &[&str]) -> Result<(), ParamError> {
    let mut pairs = Vec::new();
    flatten("", table, &mut pairs);
    for (key, v) in pairs {
        if skip
            .iter()
            .any(|s| key == *s || key.starts_with(&format!("{s}.")))
        {
            continue;
        }
        let value = from_toml(&key, &v)?;
        p.set(&key, &value)?;
    }
    Ok(())
}

/// Applies a TOML config text (see [`apply_table`]); a bad key or value is reported with
/// `origin` (the file) in front.
pub fn apply_toml_str(p: &mut Params, text: &str, origin: &str) -> Result<(), ParamError> {
    let table = parse_toml(text, origin)?;
    // A sweep file given as a config: say so rather than suggest a parameter for `axis`.
    if let Some(k) = ["axis", "design", "scenarios"]
        .into_iter()
        .find(|k| table.contains_key(*k))
    {
        return Err(ParamError::SweepFileAsConfig {
            origin: origin.to_string(),
            key: k.to_string(),
        });
    }
    apply_table(p, &table, &[]).map_err(|e| ParamError::InFile {
        origin: origin.to_string(),
        inner: Box::new(e),
    })
}

/// Reads an input file into a string, naming the path on failure (bounded: see
/// [`crate::io::read_input`]).
pub fn read_text(path: &Path) -> Result<String, ParamError> {
    let bytes = crate::io::read_input(path, "an input file")?;
    String::from_utf8(bytes).map_err(|e| ParamError::Io {
        path: path.display().to_string(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidData, e),
    })
}

/// Applies one `key=value` override.
pub fn apply_set(p: &mut Params, text: &str) -> Result<(), ParamError> {
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| ParamError::MalformedSet {
            text: text.to_string(),
        })?;
    let key = key.trim();
    if key.is_empty() {
        return Err(ParamError::MalformedSet {
            text: text.to_string(),
        });
    }
    p.set(key, &Value::parse_cli(value))
}

/// Preset, then the config file, then each `--set` in order; validated.
pub fn resolve(config: Option<&Path>, sets: &[String]) -> Result<Params, ParamError> {
    let mut p = Params::paper();
    if let Some(path) = config {
        let text = read_text(path)?;
        apply_toml_str(&mut p, &text, &path.display().to_string())?;
    }
    for s in sets {
        apply_set(&mut p, s)?;
    }
    p.validate()?;
    Ok(p)
}
