//! Reading variants: TOML files (with the line of every key, so an error can name it),
//! `base` chains, and inline overrides `name+key=value+key=value`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::keys::{self, Kind};
use crate::error::{Error, Result};

/// A key's value as written.
#[derive(Clone, Debug, PartialEq)]
pub enum Val {
    Text(String),
    Num(f64),
}

impl Val {
    /// The canonical text of the value (shortest round-trip digits for numbers).
    pub fn text(&self) -> String {
        match self {
            Val::Text(s) => s.clone(),
            Val::Num(x) => crate::error::short(*x),
        }
    }
}

/// Where a value came from, for errors.
#[derive(Clone, Debug)]
pub enum Origin {
    Line(PathBuf, usize),
    Override(String),
    Default,
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::Line(p, l) => write!(f, "{} line {l}", p.display()),
            Origin::Override(s) => write!(f, "override '{s}'"),
            Origin::Default => write!(f, "default"),
        }
    }
}

/// Every key of a variant as resolved, in key-table order.
pub type Map = BTreeMap<&'static str, (Val, Origin)>;

fn bad(origin: &Origin, key: &str, value: &str, reason: String) -> Error {
    Error::InvalidValue {
        key: format!("{key} ({origin})"),
        value: value.to_string(),
        reason,
    }
}

/// Checks a value against its key's kind and range.
pub fn check(key: &keys::Key, val: &Val, origin: &Origin) -> Result<()> {
    let text = val.text();
    let fail = |r: String| Err(bad(origin, key.name, &text, r));
    match (key.kind, val) {
        (Kind::Component(fam), Val::Text(s)) => crate::registry::lookup(fam, s)
            .map(|_| ())
            .map_err(|e| bad(origin, key.name, s, e.to_string())),
        (Kind::Choice(c), v) => {
            if c.contains(&text.as_str()) {
                Ok(())
            } else {
                let near = crate::registry::nearest(&text, c)
                    .map(|s| format!(" (did you mean '{s}'?)"))
                    .unwrap_or_default();
                let _ = v;
                fail(format!("allowed: {}{near}", c.join(", ")))
            }
        }
        (Kind::Float { lo, hi, open_lo }, Val::Num(x)) => {
            let ok = x.is_finite() && *x <= hi && (if open_lo { *x > lo } else { *x >= lo });
            if ok {
                Ok(())
            } else {
                fail(format!("must be {}", key.kind.allowed()))
            }
        }
        (Kind::Int { lo, hi }, Val::Num(x)) => {
            if x.fract() == 0.0 && *x >= lo as f64 && *x <= hi as f64 {
                Ok(())
            } else {
                fail(format!("must be {}", key.kind.allowed()))
            }
        }
        (Kind::Text, Val::Text(s)) => {
            if key.name == "name" && !valid_name(s) {
                fail(
                    "use letters, digits and . _ - + = only, starting with a letter or digit"
                        .into(),
                )
            } else {
                Ok(())
            }
        }
        _ => fail(format!(
            "wrong type: must be {}",
            match key.kind {
                Kind::Float { .. } | Kind::Int { .. } => key.kind.allowed(),
                _ => format!("a string ({})", key.kind.allowed()),
            }
        )),
    }
}

/// A name that is safe as a file name and in a table.
pub fn valid_name(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_alphanumeric())
        && s.len() <= 200
        && s.chars()
            .all(|ch| ch.is_ascii_alphanumeric() || "._-+=".contains(ch))
        && !s.contains("..")
}

/// Sets a key, checked, in the map (unknown keys are answered with the nearest one).
pub fn set(map: &mut Map, name: &str, val: Val, origin: Origin) -> Result<()> {
    let Some(key) = keys::get(name) else {
        let names: Vec<&str> = keys::KEYS.iter().map(|k| k.name).collect();
        return Err(Error::UnknownComponent {
            family: "variant key",
            name: format!("{name} ({origin})"),
            suggestion: crate::registry::nearest(name, &names),
            allowed: names.join(", "),
        });
    };
    // Bare numbers given for a text key (e.g. a choice "1") count as text.
    let val = match (key.kind, val) {
        (Kind::Choice(_) | Kind::Text | Kind::Component(_), Val::Num(x)) => {
            Val::Text(crate::error::short(x))
        }
        (_, v) => v,
    };
    check(key, &val, &origin)?;
    map.insert(key.name, (val, origin));
    Ok(())
}

/// Line numbers of byte offsets: the newlines found once, then a binary search per
/// offset, so that a file of many keys parses in time linear in its size.
struct Lines(Vec<usize>);

impl Lines {
    fn new(text: &str) -> Self {
        Lines(text.match_indices('\n').map(|(i, _)| i).collect())
    }

    /// Line number (1-based) of a byte offset.
    fn of(&self, offset: usize) -> usize {
        self.0.partition_point(|&nl| nl < offset) + 1
    }
}

/// The keys of a variant file with their lines: top-level scalars, and the
/// `[lennard_jones]` table as `lennard_jones.*`.
pub fn parse_file(text: &str, path: &Path) -> Result<Vec<(String, Val, Origin)>> {
    use toml::de::{DeTable, DeValue};
    let lines = Lines::new(text);
    let line_of = |_: &str, offset: usize| lines.of(offset);
    let malformed = |line: usize, m: String| Error::VariantParse {
        path: path.to_path_buf(),
        message: format!("line {line}: {m}"),
    };
    let table = DeTable::parse(text).map_err(|e| {
        let line = e.span().map_or(0, |s| line_of(text, s.start));
        let mut m = e.message().trim().to_string();
        // toml names neither the key nor its first line; the span holds the key.
        if let Some(key) = e
            .span()
            .and_then(|s| text.get(s))
            .filter(|_| m.contains("duplicate"))
        {
            m = format!("{m} '{}' (a key may appear once)", key.trim());
        }
        malformed(line, m)
    })?;
    let mut out = Vec::new();
    let mut scalar = |key: String, v: &toml::Spanned<DeValue>| -> Result<()> {
        let line = line_of(text, v.span().start);
        let val = match v.get_ref() {
            DeValue::String(s) => Val::Text(s.to_string()),
            DeValue::Integer(i) => Val::Num(
                i64::from_str_radix(&i.as_str().replace('_', ""), i.radix())
                    .map_err(|e| malformed(line, format!("{key}: {e}")))? as f64,
            ),
            DeValue::Float(x) => Val::Num(
                x.as_str()
                    .replace('_', "")
                    .parse::<f64>()
                    .map_err(|e| malformed(line, format!("{key}: {e}")))?,
            ),
            other => {
                return Err(malformed(
                    line,
                    format!(
                        "{key}: a {} is not a value here (strings and numbers only)",
                        other.type_str()
                    ),
                ))
            }
        };
        out.push((key, val, Origin::Line(path.to_path_buf(), line)));
        Ok(())
    };
    for (k, v) in table.get_ref() {
        let name = k.get_ref().to_string();
        match v.get_ref() {
            DeValue::Table(inner) if name == "lennard_jones" => {
                for (ik, iv) in inner {
                    scalar(format!("lennard_jones.{}", ik.get_ref()), iv)?;
                }
            }
            _ => scalar(name, v)?,
        }
    }
    Ok(out)
}

/// Splits `name+key=value+key=value` into the base and the overrides. A `+` inside a
/// number (1e+5) stays with its value.
pub fn split_spec(spec: &str) -> Result<(String, Vec<(String, Val)>)> {
    // A file's name may hold a '+': the base is then the longest prefix ending in ".toml"
    // that is a file, and only what follows it is read as overrides.
    let file_end = spec
        .match_indices(".toml")
        .map(|(i, _)| i + ".toml".len())
        .filter(|&e| spec[e..].is_empty() || spec[e..].starts_with('+'))
        .filter(|&e| std::path::Path::new(&spec[..e]).is_file())
        .last();
    if let Some(e) = file_end.filter(|&e| spec[..e].contains('+')) {
        let (_, overrides) = split_spec(&format!("file{}", &spec[e..]))?;
        return Ok((spec[..e].to_string(), overrides));
    }
    let mut parts: Vec<String> = Vec::new();
    for p in spec.split('+') {
        match parts.last_mut() {
            Some(last) if !p.contains('=') && last.contains('=') => {
                last.push('+');
                last.push_str(p);
            }
            _ => parts.push(p.to_string()),
        }
    }
    let mut it = parts.into_iter();
    let base = it.next().unwrap_or_default();
    let overrides = it
        .map(|p| {
            let (k, v) = p.split_once('=').ok_or_else(|| Error::InvalidValue {
                key: "variant override".into(),
                value: p.clone(),
                reason: "write key=value, e.g. recommended+viscosity=monaghan".into(),
            })?;
            // A number when it parses as one and starts like one ("inf" stays a word).
            let numeric = v.starts_with(|c: char| c.is_ascii_digit() || "-+.".contains(c));
            let val = match v.parse::<f64>() {
                Ok(x) if numeric => Val::Num(x),
                _ => Val::Text(v.to_string()),
            };
            Ok((k.to_string(), val))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((base, overrides))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_overrides_and_keeps_exponents() {
        let (b, o) =
            split_spec("recommended+viscosity=monaghan+h_over_dx=1.6+c_over_u=1e+1").unwrap();
        assert_eq!(b, "recommended");
        assert_eq!(
            o,
            vec![
                ("viscosity".into(), Val::Text("monaghan".into())),
                ("h_over_dx".into(), Val::Num(1.6)),
                ("c_over_u".into(), Val::Num(10.0)),
            ]
        );
        assert!(split_spec("recommended+viscosity").is_err());
        assert!(!valid_name("../x") && !valid_name("a/b") && valid_name("recommended+cfl=0.3"));
    }

    #[test]
    fn file_errors_name_the_key_and_the_line() {
        let p = Path::new("v.toml");
        let e = parse_file(
            "name = \"x\"\nkernel = \"cubic\"\nkernel = \"quintic\"\n",
            p,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 3") && e.contains("duplicate"), "{e}");
        let entries = parse_file("name = \"x\"\n\n[lennard_jones]\nn1 = 12\n", p).unwrap();
        let n1 = entries
            .iter()
            .find(|e| e.0 == "lennard_jones.n1")
            .expect("n1 entry");
        assert!(matches!(n1.2, Origin::Line(_, 4)));
        let mut m = Map::new();
        let e = set(
            &mut m,
            "h_over_dx",
            Val::Text("big".into()),
            Origin::Line(p.into(), 7),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("h_over_dx (v.toml line 7)") && e.contains("wrong type"),
            "{e}"
        );
        let e = set(&mut m, "h_over_dx", Val::Num(100.0), Origin::Default)
            .unwrap_err()
            .to_string();
        assert!(e.contains("[0.8, 3]"), "{e}");
        let e = set(&mut m, "h_ovr_dx", Val::Num(1.0), Origin::Default)
            .unwrap_err()
            .to_string();
        assert!(e.contains("did you mean 'h_over_dx'"), "{e}");
    }
}
