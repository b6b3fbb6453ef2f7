//! `f64` fields in stored JSON with every value kept: serde_json writes NaN and ±∞ as
//! `null`, which reads back as an error (or as `None` in an `Option`). Finite values stay
//! numbers (exact with `float_roundtrip`); the others are the strings `NaN`, `inf`, `-inf`.
//! Use with `#[serde(with = "…::exact_f64")]`, `…::exact_f64::option` or `…::exact_f64::rows5`.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum F {
    Number(f64),
    Text(String),
}

impl F {
    fn of(x: f64) -> F {
        if x.is_finite() {
            F::Number(x)
        } else {
            F::Text(format!("{x}"))
        }
    }

    fn value<E: serde::de::Error>(self) -> Result<f64, E> {
        match self {
            F::Number(x) => Ok(x),
            F::Text(s) => match s.as_str() {
                "NaN" => Ok(f64::NAN),
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                _ => Err(E::custom(format!("{s:?} is not a number"))),
            },
        }
    }
}

pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    F::of(*x).serialize(s)
}

pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    F::deserialize(d)?.value()
}

pub mod option {
    use super::*;

    pub fn serialize<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        x.map(F::of).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Option::<F>::deserialize(d)?.map(F::value).transpose()
    }
}

/// Rows of five values (a sampled series).
pub mod rows5 {
    use super::*;

    pub fn serialize<S: Serializer>(x: &[[f64; 5]], s: S) -> Result<S::Ok, S::Error> {
        let rows: Vec<[F; 5]> = x.iter().map(|r| r.map(F::of)).collect();
        rows.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 5]>, D::Error> {
        Vec::<[F; 5]>::deserialize(d)?
            .into_iter()
            .map(|r| {
                let [a, b, c, e, f] = r;
                Ok([a.value()?, b.value()?, c.value()?, e.value()?, f.value()?])
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    #[derive(serde::Serialize, serde::Deserialize, Debug)]
    struct T {
        #[serde(with = "super")]
        a: f64,
        #[serde(with = "super::option")]
        b: Option<f64>,
        #[serde(with = "super::option")]
        c: Option<f64>,
        #[serde(with = "super::rows5")]
        d: Vec<[f64; 5]>,
    }

    #[test]
    fn every_value_reads_back_bit_for_bit() {
        let t = T {
            a: f64::NAN,
            b: Some(f64::NEG_INFINITY),
            c: None,
            d: vec![[0.1 + 0.2, f64::INFINITY, -0.0, 1e-300, f64::MAX]],
        };
        let back: T = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
        assert!(back.a.is_nan());
        assert_eq!(back.b, Some(f64::NEG_INFINITY));
        assert_eq!(back.c, None);
        let bits = |r: &[f64; 5]| r.map(f64::to_bits);
        assert_eq!(bits(&back.d[0]), bits(&t.d[0]));
        assert!(serde_json::from_str::<T>(r#"{"a":"x","b":null,"c":null,"d":[]}"#).is_err());
    }
}
