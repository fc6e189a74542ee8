//! How the results page writes text and numbers into HTML: escaped text, numbers with
//! four significant digits, `-` for what is missing.

use serde_json::Value;

/// Text made safe for HTML element content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A number for a table: 4 significant digits, scientific outside 1e-3..1e5 (the
/// terminal's format, so the page and the summary print the same digits).
pub(super) fn num(x: f64) -> String {
    crate::decisions::text::num(x)
}

pub(super) fn num_of(v: &Value) -> String {
    match v {
        Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), num),
        Value::Null => "-".into(),
        Value::String(s) => escape(s),
        other => escape(&other.to_string()),
    }
}

pub(super) fn text_of(v: Option<&Value>) -> String {
    match v {
        None | Some(Value::Null) => "-".into(),
        Some(Value::String(s)) => escape(s),
        Some(Value::Number(n)) => n.to_string(),
        Some(other) => escape(&other.to_string()),
    }
}

pub(super) fn unit_cell(u: &str) -> String {
    if u.is_empty() {
        "-".into()
    } else {
        escape(u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_four_significant_digits() {
        assert_eq!(num(350.123456), "350.1");
        assert_eq!(num(0.04461), "0.04461");
        assert_eq!(num(5.0), "5.000");
        assert_eq!(num(1.5e-5), "1.500e-5");
        assert_eq!(num(2.5e7), "2.500e7");
        assert_eq!(num(824155.0), "8.242e5");
        assert_eq!(num(25624.0), "25624");
        assert_eq!(num(f64::NAN), "-");
    }
}
