//! Logs as CSV through serde records: the header is the record's field names, so the
//! header and the rows cannot drift apart.
//!
//! Numbers are written as Rust's `Display` writes them (the shortest text that reads back
//! to the same bits), not in csv's own float format (`1.0` for `1`), so the bytes of every
//! log stay those gairl has always written. Use the `serialize_with` functions here on a
//! record's float fields.

use anyhow::Result;
use serde::{Serialize, Serializer};
use std::sync::Mutex;

/// The CSV text of `rows`, header first; with no rows, the header of `blank` alone.
pub(crate) fn to_csv<R: Serialize>(rows: &[R], blank: &R) -> Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    if rows.is_empty() {
        // csv writes the header with the first row: keep only the header line.
        w.serialize(blank)?;
        let text = String::from_utf8(w.into_inner()?)?;
        let header_end = text.find('\n').map_or(text.len(), |i| i + 1);
        return Ok(text[..header_end].to_string());
    }
    for r in rows {
        w.serialize(r)?;
    }
    Ok(String::from_utf8(w.into_inner()?)?)
}

/// A float as `Display` writes it.
pub(crate) fn display<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

/// A float as `Display` writes it, or an empty field.
pub(crate) fn display_or_empty<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(v) => s.collect_str(v),
        None => s.serialize_none(),
    }
}

/// Seconds to the millisecond (`{:.3}`): wall times, which no two runs share anyway.
pub(crate) fn millis<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{v:.3}"))
}

/// Columns `{prefix}_0`, `{prefix}_1`, ... of one value each, as many as the slice has:
/// a record's variable tail (one gate load per reward option).
pub(crate) struct Numbered<'a> {
    /// The columns' name before `_k`.
    pub prefix: &'static str,
    /// One value per column.
    pub values: &'a [f64],
}

impl Serialize for Numbered<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("Numbered", self.values.len())?;
        for (k, v) in self.values.iter().enumerate() {
            st.serialize_field(column_name(self.prefix, k), &Shown(*v))?;
        }
        st.end()
    }
}

/// A float serialised as `Display` writes it.
struct Shown(f64);

impl Serialize for Shown {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        display(&self.0, s)
    }
}

/// `{prefix}_{k}` as the `'static` name serde's fields need: each name is made once per
/// process and kept (there are as many as a log's widest tail, at most 64 reward options).
fn column_name(prefix: &'static str, k: usize) -> &'static str {
    static NAMES: Mutex<Vec<(&'static str, usize, &'static str)>> = Mutex::new(Vec::new());
    let mut names = NAMES
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(&(_, _, name)) = names.iter().find(|(p, i, _)| *p == prefix && *i == k) {
        return name;
    }
    let name: &'static str = Box::leak(format!("{prefix}_{k}").into_boxed_str());
    names.push((prefix, k, name));
    name
}

/// Checks that `csv` and the JSON Lines `jsonl` hold the same records: every column
/// names a field of the JSON record and holds its value (`{prefix}_k` entry k of the
/// array `prefix_array`, an empty field a null, `wall_time_s` to the millisecond), and
/// every JSON field but `skip` has its column.
#[cfg(test)]
pub(crate) fn assert_same_records(csv: &str, jsonl: &str, numbered: Option<(&str, &str)>) {
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    let json: Vec<serde_json::Value> = jsonl
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), json.len());
    for (row, obj) in rows.iter().zip(&json) {
        let obj = obj.as_object().unwrap();
        let mut seen = 0;
        for (name, cell) in header.iter().zip(row.iter()) {
            let want = match numbered.and_then(|(p, a)| Some((name.strip_prefix(p)?, a))) {
                Some((k, array)) => obj[array][k.parse::<usize>().unwrap()].clone(),
                None => {
                    seen += 1;
                    obj[name.as_str()].clone()
                }
            };
            let got = match (cell, &want) {
                ("", _) => serde_json::Value::Null,
                (c, serde_json::Value::Bool(_)) => serde_json::Value::Bool(c.parse().unwrap()),
                (c, _) => serde_json::json!(c.parse::<f64>().unwrap()),
            };
            if name == "wall_time_s" {
                let t = want.as_f64().unwrap();
                assert_eq!(cell, format!("{t:.3}"));
            } else {
                assert_eq!(
                    got.as_f64().or(got.as_bool().map(f64::from)),
                    want.as_f64().or(want.as_bool().map(f64::from)),
                    "{name}"
                );
                assert_eq!(got.is_null(), want.is_null(), "{name}");
            }
        }
        // The per-part wall times (`time`) are in the JSON log and the summary only.
        let skipped = usize::from(numbered.is_some()) + usize::from(obj.contains_key("time"));
        assert_eq!(seen + skipped, obj.len(), "columns {header:?} for {obj:?}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Row {
        n: u64,
        #[serde(serialize_with = "display")]
        x: f64,
        #[serde(serialize_with = "display_or_empty")]
        y: Option<f64>,
        flag: bool,
        #[serde(serialize_with = "millis")]
        t: f64,
    }

    #[derive(Serialize)]
    struct Head {
        n: u8,
    }

    /// Floats come out as `format!("{}")` writes them, options as empty fields, the
    /// header from the field names, a tail as numbered columns.
    #[test]
    fn fields_are_written_as_display_writes_them() {
        let xs = [1.0, 0.1 + 0.2, -2.5e-10, f64::NAN, 1e300];
        let rows: Vec<_> = xs
            .iter()
            .map(|&x| Row {
                n: u64::MAX,
                x,
                y: (x > 0.0).then_some(x),
                flag: x > 0.0,
                t: x,
            })
            .collect();
        let text = to_csv(&rows, &rows[0]).unwrap();
        let mut want = String::from("n,x,y,flag,t\n");
        for &x in &xs {
            let y = if x > 0.0 {
                x.to_string()
            } else {
                String::new()
            };
            want.push_str(&format!("{},{x},{y},{},{x:.3}\n", u64::MAX, x > 0.0));
        }
        assert_eq!(text, want);
        assert_eq!(to_csv(&rows[..0], &rows[0]).unwrap(), "n,x,y,flag,t\n");
        let tail = [(
            Head { n: 1 },
            Numbered {
                prefix: "g",
                values: &[0.5, 2.0],
            },
        )];
        assert_eq!(to_csv(&tail, &tail[0]).unwrap(), "n,g_0,g_1\n1,0.5,2\n");
    }
}
