//! Reading a `serde_json::Value` with field paths in every error, plus the pre-pass that turns
//! Python's `NaN`/`Infinity` tokens (and overflowing numbers) into values the reader can name.

use super::ImportError;
use serde_json::Value;

pub(super) type Map = serde_json::Map<String, Value>;
pub(super) type Result<T> = std::result::Result<T, ImportError>;

/// Prefix of the string a non-finite number token is rewritten to before parsing. The leading
/// NUL keeps it apart from any name a real file would use.
const NON_FINITE_TAG: &str = "\u{0}searoom-non-finite:";

/// Rewrites every token outside strings that parses to a non-finite `f64` (`NaN`, `Infinity`,
/// `-Infinity`, `1e999`, ...) into a tagged string, so the reader can report its field path
/// instead of a bare syntax error. `None` when there is nothing to rewrite.
pub(super) fn tag_non_finite(text: &str) -> Option<String> {
    let b = text.as_bytes();
    let mut out: Option<String> = None;
    let (mut i, mut copied) = (0, 0);
    while i < b.len() {
        match b[i] {
            b'"' => {
                i += 1;
                while i < b.len() {
                    match b[i] {
                        b'\\' => i += 2,
                        b'"' => {
                            i += 1;
                            break;
                        }
                        _ => i += 1,
                    }
                }
            }
            c if c == b'-' || c.is_ascii_alphanumeric() => {
                let start = i;
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b"+-.".contains(&b[i])) {
                    i += 1;
                }
                // Token bytes are ASCII, so both ends are char boundaries.
                let token = &text[start..i];
                if token.parse::<f64>().is_ok_and(|x| !x.is_finite()) {
                    let o = out.get_or_insert_with(|| String::with_capacity(text.len() + 64));
                    o.push_str(&text[copied..start]);
                    o.push_str("\"\\u0000searoom-non-finite:");
                    o.push_str(token);
                    o.push('"');
                    copied = i;
                }
            }
            _ => i += 1,
        }
    }
    out.map(|mut o| {
        o.push_str(&text[copied..]);
        o
    })
}

/// The non-finite token a tagged string stands for, if it is one.
fn non_finite_token(v: &Value) -> Option<&str> {
    v.as_str().and_then(|s| s.strip_prefix(NON_FINITE_TAG))
}

/// Deepest nesting accepted; a situation needs about 7 levels. Bounds the recursion below for
/// values built in code (text is already limited to 128 levels by serde_json).
const MAX_DEPTH: usize = 64;

/// Rejects a tagged non-finite number anywhere in the document, even in fields searoom ignores,
/// and nesting deeper than [`MAX_DEPTH`].
pub(super) fn reject_non_finite(v: &Value, path: &str) -> Result<()> {
    walk(v, path, 0)
}

fn walk(v: &Value, path: &str, depth: usize) -> Result<()> {
    if depth > MAX_DEPTH {
        return Err(invalid(
            path,
            format!("nested deeper than {MAX_DEPTH} levels"),
        ));
    }
    match v {
        Value::Array(items) => items
            .iter()
            .enumerate()
            .try_for_each(|(i, x)| walk(x, &index(path, i), depth + 1)),
        Value::Object(map) => map
            .iter()
            .try_for_each(|(k, x)| walk(x, &key(path, k), depth + 1)),
        _ => match non_finite_token(v) {
            Some(token) => Err(invalid(
                path,
                format!("must be a finite number, found {token}"),
            )),
            None => Ok(()),
        },
    }
}

/// `path.key` (or `key` at the root).
pub(super) fn key(path: &str, k: &str) -> String {
    if path.is_empty() {
        k.to_owned()
    } else {
        format!("{path}.{k}")
    }
}

/// `path[i]`.
pub(super) fn index(path: &str, i: usize) -> String {
    format!("{path}[{i}]")
}

/// An [`ImportError::Invalid`] at `path`.
pub(super) fn invalid(path: &str, reason: impl Into<String>) -> ImportError {
    ImportError::Invalid {
        field: path.to_owned(),
        reason: reason.into(),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn expected(path: &str, what: &str, v: &Value) -> ImportError {
    invalid(path, format!("expected {what}, found {}", kind(v)))
}

pub(super) fn object<'a>(v: &'a Value, path: &str) -> Result<&'a Map> {
    v.as_object().ok_or_else(|| expected(path, "an object", v))
}

pub(super) fn array<'a>(v: &'a Value, path: &str) -> Result<&'a [Value]> {
    v.as_array()
        .map(Vec::as_slice)
        .ok_or_else(|| expected(path, "an array", v))
}

pub(super) fn string<'a>(v: &'a Value, path: &str) -> Result<&'a str> {
    v.as_str().ok_or_else(|| expected(path, "a string", v))
}

pub(super) fn number(v: &Value, path: &str) -> Result<f64> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(expected(path, "a number", v)),
    }
}

/// Rejects keys outside `allowed` (a closed object), naming the first unknown one.
pub(super) fn closed(map: &Map, path: &str, allowed: &[&str]) -> Result<()> {
    match map.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(k) => Err(invalid(
            &key(path, k),
            format!("unknown field (expected one of: {})", allowed.join(", ")),
        )),
        None => Ok(()),
    }
}

/// An optional field; JSON `null` counts as absent, as trafficgen's pydantic models read it.
pub(super) fn optional<'a>(map: &'a Map, k: &str) -> Option<&'a Value> {
    map.get(k).filter(|v| !v.is_null())
}

pub(super) fn required<'a>(map: &'a Map, path: &str, k: &str) -> Result<&'a Value> {
    optional(map, k).ok_or_else(|| invalid(&key(path, k), "missing required field"))
}

/// An optional number within `[lo, hi]`; `unit` goes into the message.
pub(super) fn number_in(
    map: &Map,
    path: &str,
    k: &str,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<Option<f64>> {
    let Some(v) = optional(map, k) else {
        return Ok(None);
    };
    let p = key(path, k);
    let x = number(v, &p)?;
    if x < lo || x > hi {
        return Err(invalid(
            &p,
            format!("must be in [{lo}, {hi}] {unit}, found {x}"),
        ));
    }
    Ok(Some(x))
}

/// An optional number `>= 0`.
pub(super) fn non_negative(map: &Map, path: &str, k: &str) -> Result<Option<f64>> {
    let Some(v) = optional(map, k) else {
        return Ok(None);
    };
    let p = key(path, k);
    let x = number(v, &p)?;
    if x < 0.0 {
        return Err(invalid(&p, format!("must be >= 0, found {x}")));
    }
    Ok(Some(x))
}

/// An optional number `> 0` and at most `max`.
pub(super) fn positive(map: &Map, path: &str, k: &str, max: f64) -> Result<Option<f64>> {
    let Some(v) = optional(map, k) else {
        return Ok(None);
    };
    let p = key(path, k);
    let x = number(v, &p)?;
    if x <= 0.0 {
        return Err(invalid(&p, format!("must be > 0, found {x}")));
    }
    if x > max {
        return Err(invalid(&p, format!("must be at most {max}, found {x}")));
    }
    Ok(Some(x))
}

/// An optional string, or an integer in `[0, max_int]` rendered in decimal (AIS codes, ids).
pub(super) fn string_or_code(
    map: &Map,
    path: &str,
    k: &str,
    max_int: u64,
) -> Result<Option<String>> {
    let Some(v) = optional(map, k) else {
        return Ok(None);
    };
    let p = key(path, k);
    match v {
        Value::String(s) => Ok(Some(s.clone())),
        Value::Number(n) => match n.as_u64() {
            Some(i) if i <= max_int => Ok(Some(i.to_string())),
            _ => Err(invalid(
                &p,
                format!("must be a string or an integer in [0, {max_int}], found {n}"),
            )),
        },
        _ => Err(expected(&p, "a string or an integer", v)),
    }
}
