//! Study tables: polars DataFrames (one row per run), written as CSV.
//!
//! polars is used without its I/O features: they triple its build time, and a study table
//! needs only this writer. Floats are written in Rust's shortest round-trip form, so a
//! script that reads the CSV gets the exact bits the report was rendered from.

use std::fmt::Write as _;

use polars::prelude::{AnyValue, DataFrame};

use crate::error::Result;

/// One CSV field: empty for null, quoted when it holds a comma, a quote or a line break.
fn field(out: &mut String, v: &AnyValue) {
    match v {
        AnyValue::Null => {}
        AnyValue::Float64(x) => {
            let _ = write!(out, "{x}");
        }
        AnyValue::String(s) => quoted(out, s),
        AnyValue::StringOwned(s) => quoted(out, s.as_str()),
        other => {
            let _ = write!(out, "{other}");
        }
    }
}

fn quoted(out: &mut String, s: &str) {
    if s.contains([',', '"', '\n', '\r']) {
        out.push('"');
        out.push_str(&s.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(s);
    }
}

/// The table as CSV text with a header line.
pub fn to_csv(df: &DataFrame) -> Result<String> {
    let cols = df.columns();
    let mut out = cols
        .iter()
        .map(|c| c.name().to_string())
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for i in 0..df.height() {
        for (k, c) in cols.iter().enumerate() {
            if k > 0 {
                out.push(',');
            }
            field(&mut out, &c.get(i)?);
        }
        out.push('\n');
    }
    Ok(out)
}

/// Writes the table as CSV (atomically).
pub fn write_csv(df: &DataFrame, path: &std::path::Path) -> Result<()> {
    crate::output::write_atomic(path, to_csv(df)?.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use polars::prelude::*;

    #[test]
    fn writes_nulls_quotes_and_exact_floats() {
        let df = DataFrame::new(
            2,
            vec![
                Column::new("name".into(), vec!["a,b", "c"]),
                Column::new("x".into(), vec![Some(0.1 + 0.2), None]),
                Column::new("n".into(), vec![3u64, 4]),
            ],
        )
        .unwrap();
        assert_eq!(
            super::to_csv(&df).unwrap(),
            "name,x,n\n\"a,b\",0.30000000000000004,3\nc,,4\n"
        );
    }
}
